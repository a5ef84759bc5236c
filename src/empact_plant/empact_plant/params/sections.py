"""Parameter sections of the dynamic plant: masses, compliances, friction, driveline, sensors, vehicle.

Each section is a frozen dataclass validated in ``__post_init__`` (raising :class:`ParameterError`);
the YAML files beside this module hold the values with one line of provenance each.
Symbols follow Figure 3.1 / 3.8 and App. B.4 of the thesis.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields

from empact_plant.errors import ParameterError

__all__ = [
    "ComplianceParams",
    "DrivelineParams",
    "FrictionParams",
    "InertiaParams",
    "SensorParams",
    "VehicleParams",
]


def _positive(obj: object, section: str, *, allow_zero: tuple[str, ...] = ()) -> None:
    for f in fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        if isinstance(value, (tuple, bool)):
            continue
        if not math.isfinite(value):
            raise ParameterError(f"{section}.{f.name}", value, "must be finite")
        if f.name in allow_zero:
            if value < 0.0:
                raise ParameterError(f"{section}.{f.name}", value, "must be >= 0")
        elif not value > 0.0:
            raise ParameterError(f"{section}.{f.name}", value, "must be > 0")


def _table(section: str, name_x: str, xs: tuple[float, ...], name_y: str, ys: tuple[float, ...]) -> None:
    if len(xs) < 2 or len(xs) != len(ys):
        raise ParameterError(f"{section}.{name_y}", ys, f"needs >= 2 values, as many as {name_x} ({len(xs)})")
    if any(b <= a for a, b in itertools.pairwise(xs)):
        raise ParameterError(f"{section}.{name_x}", xs, "must be strictly increasing")


@dataclass(frozen=True, slots=True)
class InertiaParams:
    """Masses and inertias of the Empact actuation system (Figure 3.8, kinematics eq. 3.29–3.36).

    Epicyclic inertias are about each body's own axis; a planet entry is the sum over the planets
    of one set. The servo rotor inertias themselves are in ``servo_p.J`` / ``servo_s.J``.
    """

    J_sun_p: float
    """Primary moveable sun gear + spindle nut θ_srp [kg·m²] (eq. 3.30)."""
    J_pl_p: float
    """Planets of one primary set [kg·m²] (eq. 3.31–3.32)."""
    J_c_p: float
    """Primary common carrier θ_clp [kg·m²] (eq. 3.29)."""
    J_ar_p: float
    """Primary adjustment ring + worm wheel + meshing secondary left annulus θ_arp [kg·m²]."""
    J_worm: float
    """Worm shaft and coupling, at primary servo speed [kg·m²]."""
    m_p: float
    """Primary moveable sheave + spindle bush m_p [kg] (eq. 3.26)."""
    J_sun_s: float
    """Secondary moveable sun gear + spindle nut θ_sls [kg·m²] (eq. 3.34)."""
    J_pl_s: float
    """Planets of one secondary set [kg·m²] (eq. 3.35–3.36)."""
    J_c_s: float
    """Secondary common carrier θ_cls [kg·m²] (eq. 3.33)."""
    J_ar_s: float
    """Secondary adjustment ring + chain wheel θ_ars [kg·m²]."""
    J_red: float
    """Planetary reduction input + chain sprocket, at secondary servo speed [kg·m²]."""
    m_s: float
    """Secondary moveable sheave + spindle bush m_s [kg]."""

    def __post_init__(self) -> None:
        _positive(self, "inertia")


@dataclass(frozen=True, slots=True)
class ComplianceParams:
    """Springs and dampers of Figure 3.8 and App. B.4.

    Viscous friction in the springs is the stiffness-proportional Rayleigh term of App. B.4,
    D = β K with β = 2ζ / (2π · 50 Hz): every spring k gets a parallel damper β k.
    """

    k_w: float
    """Worm torsion spring, servo side: T_worm = k_w (θ_mp − r_w θ_arp) [N·m/rad]."""
    k_c: float
    """Chain spring at the secondary ring: T_chain = k_c (θ_ms/(r_r r_c) − θ_ars) [N·m/rad]."""
    k_bp: float
    """Primary thrust bearing (and sheave bending) F_act,p = k_bp (s z θ_arp − x_p) [N/m]."""
    k_bs: float
    """Secondary thrust bearing (and sheave bending) F_act,s = k_bs (x_s − s z (θ_arp + θ_ars)) [N/m]."""
    zeta: float
    """Damping ratio at 50 Hz of the stiffness-proportional Rayleigh damping [-]."""

    @property
    def beta(self) -> float:
        """Rayleigh stiffness factor β = 2ζ / (2π · 50 Hz) [s]."""
        return 2.0 * self.zeta / (2.0 * math.pi * 50.0)

    def __post_init__(self) -> None:
        _positive(self, "compliance")
        if self.zeta >= 1.0:
            raise ParameterError("compliance.zeta", self.zeta, "must be < 1")


@dataclass(frozen=True, slots=True)
class FrictionParams:
    """Friction of §3.4: LuGre (eq. 3.39–3.41) with load-dependent levels (eq. 3.42–3.47)."""

    eta_worm: float
    """Worm efficiency η_w (eq. 3.47) [-]."""
    T_worm_c: float
    """Load-independent worm Coulomb torque, servo side [N·m]."""
    eta_screw: float
    """Spindle (screw) efficiency η (eq. 3.47), both shafts [-]."""
    f1_thrust: float
    """Palmgren load factor f_1 of the thrust bearings (eq. 3.44) [-]."""
    d_m_thrust: float
    """Mean diameter d_m of the thrust bearings [m] (eq. 3.44)."""
    f0_thrust: float
    """Palmgren viscous factor f_0 (eq. 3.45–3.46) [-]."""
    nu_oil: float
    """Lubricant kinematic viscosity ν_l [mm²/s = cSt] (eq. 3.45)."""
    eta_chain: float
    """Chain + planetary reduction efficiency, secondary actuation (eq. 3.47) [-]."""
    T_chain_c: float
    """Load-independent chain/reduction Coulomb torque, at the secondary ring [N·m]."""
    T_servo_p_c: float
    """Primary servo (brushed DC) Coulomb torque [N·m]."""
    T_servo_s_c: float
    """Secondary servo (brushless) Coulomb torque [N·m]."""
    z_slip: float
    """LuGre bristle deflection z_ss = g/σ_0 at the element's nominal friction level [rad] (sets σ_0)."""
    sigma1_tau: float
    """Bristle damping time constant σ_1 / σ_0 [s] (eq. 3.39)."""
    b_visc: float
    """Viscous friction σ_2 of the actuation elements, at the element [N·m·s/rad]."""

    def __post_init__(self) -> None:
        _positive(self, "friction", allow_zero=("T_worm_c", "T_chain_c", "T_servo_p_c", "T_servo_s_c",
                                                "b_visc"))
        for name in ("eta_worm", "eta_screw", "eta_chain"):
            if not getattr(self, name) <= 1.0:
                raise ParameterError(f"friction.{name}", getattr(self, name), "must lie in (0, 1]")


@dataclass(frozen=True, slots=True)
class DrivelineParams:
    """Rig (or vehicle) driveline of Figure 3.1: S1/engine – TC – DNR – variator – FDR – driveshaft – GB – S2."""

    J_d: float
    """Drive motor S1 (or engine) + TC impeller θ_d [kg·m²]."""
    J_p: float
    """Primary side: TC turbine, DNR, primary pulley and fixed sun θ_p [kg·m²]."""
    J_s: float
    """Secondary side: secondary pulley, fixed sun, FDR/differential reflected to θ_s [kg·m²]."""
    J_l: float
    """Load side θ_l: load motor S2 + GB output (or wheels + vehicle mass) [kg·m²]."""
    k_tc: float
    """TC isolator spring k_tc (lock-up) [N·m/rad] (§3.1.1)."""
    c_tc: float
    """TC lock-up damper c_tc [N·m·s/rad] (§3.1.1)."""
    i_FDR: float
    """Final drive speed ratio ω_ds/ω_s [-] (eq. 2.7: P_out = T_d ω_s i_FDR)."""
    k_d: float
    """Driveshaft stiffness k_d [N·m/rad] (§3.1.4), T_d = k_d (i_FDR θ_s − θ_l / r_GB)."""
    c_d: float
    """Driveshaft damping [N·m·s/rad]."""
    r_GB: float
    """Fixed gearbox speed ratio ω_l/ω_ds [-] (§A.2: 5.36 or 3.15; 1 in the vehicle)."""
    S1_speed: tuple[float, ...]
    """Speeds of the drive-motor (or engine full-load) torque table [rad/s]."""
    S1_torque: tuple[float, ...]
    """Maximum drive torque at ``S1_speed`` [N·m]."""
    S2_T_max: float
    """Load motor (or dyno brake) torque limit |T_S2| [N·m]."""
    tc_r: tuple[float, ...]
    """TC speed ratio r_tc grid of the open-converter curves (eq. 3.1) [-]."""
    tc_alpha: tuple[float, ...]
    """Torque amplification α_tc(r_tc) [-] (eq. 3.1)."""
    tc_b: tuple[float, ...]
    """Capacity factor b_tc(r_tc) [N·m·s²/rad²] (eq. 3.1)."""
    b_p: float
    """Primary shaft bearing drag [N·m·s/rad]."""
    b_s: float
    """Secondary shaft bearing drag [N·m·s/rad]."""

    def __post_init__(self) -> None:
        _positive(self, "driveline")
        _table("driveline", "S1_speed", self.S1_speed, "S1_torque", self.S1_torque)
        _table("driveline", "tc_r", self.tc_r, "tc_alpha", self.tc_alpha)
        _table("driveline", "tc_r", self.tc_r, "tc_b", self.tc_b)


@dataclass(frozen=True, slots=True)
class SensorParams:
    """Sensors of §A.1–A.2 (quantization and noise; the noise generator is seeded)."""

    encoder_lines: float
    """Servo encoder lines per revolution (×4 quadrature counts) [-]."""
    hall_teeth_p: float
    """Teeth seen by the primary Hall pick-up [-]."""
    hall_teeth_s: float
    """Teeth seen by the secondary Hall pick-up [-]."""
    hall_jitter: float
    """Timing jitter of one Hall edge (1 σ) [s]."""
    torque_noise: float
    """Torque sensor noise T_p, T_S1, T_S2 (1 σ) [N·m]."""
    driveshaft_noise: float
    """Driveshaft telemetry noise T_d (1 σ) [N·m]."""
    current_noise: float
    """Servo current monitor noise (1 σ) [A]."""
    motor_encoder_lines: float
    """Drive / load motor encoder lines per revolution [-]."""

    def __post_init__(self) -> None:
        _positive(self, "sensors")


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """The Audi A3 on the chassis dyno (§A.3, §7.4): road load on the load-side coordinate θ_l."""

    mass: float
    """Simulated vehicle mass [kg] (chassis dyno)."""
    r_wheel: float
    """Wheel rolling radius [m]."""
    f_roll: float
    """Rolling resistance coefficient [-]."""
    cdA: float
    """Drag area C_d·A [m²]."""
    rho_air: float
    """Air density [kg/m³]."""
    omega_idle: float
    """Engine idle speed [rad/s]."""
    tc_lock_speed: float
    """Engine speed below which the TC is open [rad/s] (§7.4: 1300 rpm)."""

    def __post_init__(self) -> None:
        _positive(self, "vehicle")
