"""Linear model of the Empact CVT on the test rig, thesis App. B.4 (eq. B.8–B.11, Table B.1).

M q̈ + D q̇ + K q = F_ext on the generalized coordinates of eq. B.9 (see :mod:`empact_plant.actuation`).

* M: the constant mass matrix of the epicyclic kinematics (eq. 3.29–3.36).
* K: worm, chain, TC, driveshaft and both thrust-bearing springs, plus the pushbelt as one linear
  spring k_bt on the belt elongation ΔL (eq. 3.10) linearized at the operating point,
  K_belt = k_bt ∇ΔL ∇ΔLᵀ. k_bt is the clamping model's axial stiffness (∂F/∂x of eq. 3.22–3.23,
  :func:`empact_plant.clamping.axial_stiffness`) projected on ∇ΔL, so the actuation keeps its rigid-body
  mode (App. B.4: three rigid-body modes at c_br = 0).
* D: stiffness-proportional Rayleigh damping β K of the actuation springs, the viscous part σ₂ of
  the LuGre friction of the six actuation elements (as in the nonlinear kernel), the TC and driveshaft
  dampers, the Shafai damper b_s on x_p (eq. 3.26) and the belt damper c_br between the shafts
  (eq. B.8). c_br is the exact slope −∂T_s,i/∂ω_s of eq. 3.24; the printed B.8 has R_p0/r_g0 where
  the derivative gives R_s0/r_g0 (= R_p0/r_g0²); the two agree at r_g = 1.

Table B.1's modes 1, 3, 4, 5 are reproduced at LOW = 0.5, MED = 1.0, OD = 2.0 (mode 2, the worm, is not:
see :func:`worm_stiffness_bound`): the ratios of the §3.5 validation run
(0.5 ↔ 2.0), between which the thesis' rig experiments shift (LOW 0.4 and OD 2.26 are the end
stops, which the controllers never command).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt
import scipy.linalg as sla
from scipy import optimize

from empact_plant import actuation as act
from empact_plant.clamping import CL_F_S, CL_N, axial_stiffness, clamping_fast, clamping_kernel, pack_clamping_params
from empact_plant.errors import ParameterError
from empact_plant.geometry import belt_elongation, positions_from_ratio, radii, ratio
from empact_plant.params import PlantParams
from empact_plant.traction import slip_for_traction, traction_slope

__all__ = [
    "INPUTS",
    "MODE_SHARE_MIN",
    "MODE_SPRINGS",
    "OUTPUTS",
    "RATIOS",
    "SHEAVE_ERROR_BOUND",
    "STIFFNESS_FITS",
    "VARIATOR_INPUTS",
    "VARIATOR_OUTPUTS",
    "LinearModel",
    "OperatingPoint",
    "StateSpace",
    "belt_gradient",
    "calibrate_stiffnesses",
    "eigenfrequencies",
    "identified_modes",
    "linearize",
    "mode_energies",
    "modes",
    "sheave_positions",
    "variator_model",
    "worm_stiffness_bound",
]

RATIOS = {"LOW": 0.5, "MED": 1.0, "OD": 2.0}
"""Ratios of Table B.1 (see the module docstring for the choice)."""
INPUTS = ("T_mp", "T_ms", "T_S1", "T_S2")
OUTPUTS = ("theta_mp", "omega_ms", "nu", "omega_p", "omega_s", "x_p", "theta_ms", "r_g")
VARIATOR_INPUTS = ("F_p_act", "F_s_act")
VARIATOR_OUTPUTS = ("x_p", "nu")

Array = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class OperatingPoint:
    """A steady operating point of the rig (or vehicle).

    ``T_load`` is the load-motor torque T_S2 [N·m] on the driveline (negative = braking, the sign
    convention of :mod:`empact_msgs_py.types`); ``nu`` is the slip, or ``None`` for the slip that the
    clamping force F_s = T_ms r_s and the load torque imply (traction curve, stable branch).
    """

    r_g: float
    omega_p: float
    T_ms: float
    T_load: float = 0.0
    tc_locked: bool = True
    nu: float | None = None

    def __post_init__(self) -> None:
        for name in ("r_g", "omega_p", "T_ms", "T_load"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ParameterError(f"operating_point.{name}", value, "must be finite")
        if self.r_g <= 0.0:
            raise ParameterError("operating_point.r_g", self.r_g, "must be > 0")
        if self.T_ms <= 0.0:
            raise ParameterError("operating_point.T_ms", self.T_ms, "must be > 0 (the belt must be clamped)")
        if self.nu is not None and not (math.isfinite(self.nu) and abs(self.nu) < 0.2):
            raise ParameterError("operating_point.nu", self.nu, "must be finite and |nu| < 0.2")


@dataclass(frozen=True, slots=True)
class StateSpace:
    """ẋ = A x + B u, y = C x + D u, with names of the inputs, outputs and states."""

    A: Array
    B: Array
    C: Array
    D: Array
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    states: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class LinearModel:
    """M q̈ + D q̇ + K q = B_u u (eq. B.11) at an operating point, and its state space."""

    M: Array
    D: Array
    K: Array
    coordinates: tuple[str, ...]
    ss: StateSpace
    k_bt: float
    """Belt spring per metre of elongation at the operating point [N/m]."""
    c_br: float
    """Belt damper between the shafts (eq. B.8) [N·m·s/rad]."""
    F_s: float
    """Secondary clamping force at the operating point [N]."""
    nu: float
    """Slip at the operating point [-]."""


def belt_gradient(p: PlantParams, x_p: float, x_s: float, h: float = 1e-7, *,
                  length_neutral_shift: bool = False) -> tuple[float, float]:
    """(∂ΔL/∂x_p, ∂ΔL/∂x_s) [-] of eq. 3.10 (central differences).

    ``length_neutral_shift``: the thesis' simplification in App. B.4 ("the inverse response behavior is
    neglected in this model, because Δ_x = 0"): both components get their mean magnitude, so an equal
    translation of both sheaves (the primary servo shifting alone, App. B.3) leaves the belt length, and
    with it the clamping force, unchanged. The true gradients differ away from r_g = 1 (e.g. 6.96 / −9.20
    at r_g 0.5), which couples the primary servo into the slip (:func:`empact_control.ident.rig.rga_study`).
    """
    g = p.geometry
    d_p = (belt_elongation(g, x_p + h, x_s) - belt_elongation(g, x_p - h, x_s)) / (2 * h)
    d_s = (belt_elongation(g, x_p, x_s + h) - belt_elongation(g, x_p, x_s - h)) / (2 * h)
    if length_neutral_shift:
        m = 0.5 * (abs(float(d_p)) + abs(float(d_s)))
        return math.copysign(m, float(d_p)), math.copysign(m, float(d_s))
    return float(d_p), float(d_s)


def sheave_positions(p: PlantParams, r_g: float, F_s: float, T_p_i: float, omega_p: float) -> tuple[float, float]:
    """(x_p, x_s) [m] at ratio r_g where the clamping model gives F_s at belt torque T_p_i (eq. 3.9–3.23)."""
    g = p.geometry
    if not g.r_g_min <= r_g <= g.r_g_max:
        raise ParameterError("r_g", r_g, f"must lie within the end stops [{g.r_g_min}, {g.r_g_max}]")
    cp = pack_clamping_params(g, p.belt)
    out = np.zeros(CL_N)
    _x_p0, x_s0 = positions_from_ratio(g, r_g)

    def f_s(dx: float) -> float:
        # Move both sheaves along the constant-ratio direction: R_p = r_g R_s with ΔR_s = −dx / 2 tan β.
        x_s = float(x_s0) + dx
        R_s = -x_s / (2 * g.tan_beta) + g.R0
        x_p = (r_g * R_s - g.R0) * 2 * g.tan_beta
        clamping_kernel(cp, x_p, x_s, T_p_i, omega_p, out)
        return float(out[CL_F_S]) - F_s

    lo = -5e-3
    if f_s(lo) < 0.0 or f_s(0.0) > 0.0:
        raise ParameterError("F_s", F_s, f"cannot be reached at r_g = {r_g} with this belt")
    dx = optimize.brentq(f_s, lo, 0.0, xtol=1e-15)
    x_s = x_s0 + dx
    R_s = -x_s / (2 * g.tan_beta) + g.R0
    return float((r_g * R_s - g.R0) * 2 * g.tan_beta), float(x_s)


def _operating_state(p: PlantParams, op: OperatingPoint) -> tuple[float, float, float, float, float]:
    """(x_p, x_s, F_s, ν, T_s,i) at the operating point (friction-free statics, B.1–B.3)."""
    F_s = op.T_ms * p.actuation.r_s
    # Torque the belt carries at the secondary: the load motor torque reflected through GB and FDR.
    T_s_i = -op.T_load * p.driveline.r_GB * p.driveline.i_FDR
    x_p0, x_s0 = positions_from_ratio(p.geometry, op.r_g)
    _R_p, R_s = radii(p.geometry, x_p0, x_s0)
    if op.nu is None:
        mu = T_s_i * math.cos(p.geometry.beta) / (2.0 * F_s * float(R_s))
        nu = float(slip_for_traction(p.traction, mu, op.r_g))
    else:
        nu = op.nu
    x_p, x_s = sheave_positions(p, op.r_g, F_s, op.r_g * T_s_i, op.omega_p)
    return x_p, x_s, F_s, nu, T_s_i


def _matrices(p: PlantParams, x_p: float, x_s: float, T_p_i: float, omega_p: float,
              length_neutral_shift: bool = False) -> tuple[Array, Array, float, tuple[float, float]]:
    M = act.mass_matrix(p)
    K_act = np.zeros_like(M)
    for spring in act.springs(p):
        K_act += spring.k * np.outer(spring.row, spring.row)
    grad = belt_gradient(p, x_p, x_s, length_neutral_shift=length_neutral_shift)
    jac = axial_stiffness(p.geometry, p.belt, x_p, x_s, T_p_i, omega_p)
    # Generalized belt forces: −F_p on x_p, +F_s on x_s; project the stiffness on ∇ΔL.
    K_b = np.array([[jac[0, 0], jac[0, 1]], [-jac[1, 0], -jac[1, 1]]])
    gv = np.array(grad)
    k_bt = float(gv @ K_b @ gv) / float(gv @ gv) ** 2
    row = np.zeros(act.N_Q)
    row[act.I_XP], row[act.I_XS] = grad
    K = K_act + k_bt * np.outer(row, row)
    return M, K, k_bt, grad


def eigenfrequencies(p: PlantParams, r_g: float, *, T_ms: float = 0.2, omega_p: float = 150.0) -> Array:
    """All undamped eigenfrequencies [Hz] (ascending, rigid-body modes ≈ 0) at c_br = 0.

    The belt spring is taken at F_s = T_ms r_s with no belt torque and ω_p (the §3.5 conditions).
    """
    w2, _, _ = _undamped(p, r_g, T_ms=T_ms, omega_p=omega_p)
    return np.sqrt(np.clip(w2, 0.0, None)) / (2.0 * math.pi)


def _undamped(p: PlantParams, r_g: float, *, T_ms: float = 0.2, omega_p: float = 150.0) -> tuple[Array, Array, Array]:
    """(ω² ascending, mode shapes as columns, K) of the undamped model at c_br = 0 (the belt spring at
    F_s = T_ms r_s with no belt torque, the §3.5 conditions): what :func:`eigenfrequencies` and
    :func:`mode_energies` read."""
    x_p, x_s = sheave_positions(p, r_g, T_ms * p.actuation.r_s, 0.0, omega_p)
    M, K, _, _ = _matrices(p, x_p, x_s, 0.0, omega_p)
    w2, V = sla.eigh(K, M)
    return w2, V, K


def modes(p: PlantParams, r_g: float, *, f_max: float = 100.0, f_rigid: float = 0.05) -> list[float]:
    """Undamped elastic eigenfrequencies below ``f_max`` [Hz], ascending (Table B.1's #1, #3, #4, #5 below
    100 Hz with the shipped stiffnesses)."""
    f = eigenfrequencies(p, r_g)
    return [float(v) for v in f if f_rigid < v < f_max]


def _damping(p: PlantParams, M: Array, c_br: float, r_g: float, r_s: float, x_p_dot: float) -> Array:
    beta = p.compliance.beta
    D = np.zeros_like(M)
    for spring in act.springs(p):
        if spring.name == "TC":
            c = p.driveline.c_tc
        elif spring.name == "driveshaft":
            c = p.driveline.c_d
        else:
            c = beta * spring.k
        D += c * np.outer(spring.row, spring.row)
    b_s = p.belt.b_s_close if x_p_dot > 0.0 else (p.belt.b_s_open if x_p_dot < 0.0
                                                  else 0.5 * (p.belt.b_s_close + p.belt.b_s_open))
    D[act.I_XP, act.I_XP] += b_s
    # Belt coupling (B.8): T̃_s,i = c_br (r_s ω̃_p − ω̃_s) on θ_s, −r_g T̃_s,i on θ_p.
    D[act.I_S, act.I_P] -= c_br * r_s
    D[act.I_S, act.I_S] += c_br
    D[act.I_P, act.I_P] += r_g * c_br * r_s
    D[act.I_P, act.I_S] -= r_g * c_br
    D[act.I_P, act.I_P] += p.driveline.b_p
    D[act.I_S, act.I_S] += p.driveline.b_s
    D += p.friction.b_visc * _viscous_friction_pattern(p)
    return D


def _viscous_friction_pattern(p: PlantParams) -> Array:
    """Σ rᵢ rᵢᵀ over the six LuGre elements (eq. 3.39–3.47) [-]: D gains σ₂ times this.

    The linear model keeps only the viscous part σ₂ (``friction.b_visc``) of the LuGre friction, as the
    thesis' linear identification does (§5.4.1, Figure 5.7d: "only the linear viscous part of the
    friction model"). The relative speeds are those of the nonlinear kernel: worm r_w θ̇_arp, primary
    screw z θ̇_arp, secondary screw z (θ̇_arp + θ̇_ars), chain θ̇_ars, both servo bearings θ̇_mp, θ̇_ms.
    """
    z, r_w = p.actuation.z, p.actuation.r_w
    rows = np.zeros((6, act.N_Q))
    rows[0, act.I_ARP] = r_w
    rows[1, act.I_ARP] = z
    rows[2, act.I_ARP] = rows[2, act.I_ARS] = z
    rows[3, act.I_ARS] = 1.0
    rows[4, act.I_MP] = 1.0
    rows[5, act.I_MS] = 1.0
    return rows.T @ rows


def _belt_damper(p: PlantParams, nu: float, r_g: float, F: float, R_s: float, omega_p: float) -> float:
    """c_br = −∂T_s,i/∂ω_s [N·m·s/rad] of eq. 3.24 at the operating point (eq. B.8)."""
    mu_slope = float(traction_slope(p.traction, nu, r_g))
    return 2.0 * mu_slope * F * R_s / (math.cos(p.geometry.beta) * omega_p * r_g)


def linearize(p: PlantParams, op: OperatingPoint, *, x_p_dot: float = 0.0,
              length_neutral_shift: bool = False) -> LinearModel:
    """Linear model at an operating point (eq. B.8–B.11) and its state space.

    State x = [q, q̇] (20), inputs ``INPUTS`` = [T_mp, T_ms, T_S1, T_S2] [N·m] (F_ext of eq. B.10 with
    the load torque signed as on the driveline), outputs ``OUTPUTS`` = [θ_mp, ω_ms, ν, ω_p, ω_s, x_p,
    θ_ms, r_g] as perturbations from the operating point. ν is linearized from ν = 1 − ω_s/(ω_p r_g) with
    r_g(x_p, x_s) of eq. 3.2/3.9. The Shafai damper takes b_s of the sign of ``x_p_dot`` (the mean of the
    two values at 0). ``length_neutral_shift``: the thesis' B.4 simplification Δ_x = 0
    (:func:`belt_gradient`).
    """
    x_p, x_s, F_s, nu, T_s_i = _operating_state(p, op)
    g = p.geometry
    R_p, R_s = (float(v) for v in radii(g, x_p, x_s))
    r_g = R_p / R_s
    r_s = r_g * (1.0 - nu)
    M, K, k_bt, _ = _matrices(p, x_p, x_s, r_g * T_s_i, op.omega_p, length_neutral_shift)
    F = F_s if (r_g <= 1.0 and nu >= 0.0) else min(F_s, F_s * _kappa(p, x_p, x_s, r_g * T_s_i, op.omega_p))
    c_br = _belt_damper(p, nu, r_g, F, R_s, op.omega_p)
    D = _damping(p, M, c_br, r_g, r_s, x_p_dot)
    n = act.N_Q
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ D]])
    Bq = np.zeros((n, len(INPUTS)))
    Bq[act.I_MP, 0] = 1.0
    Bq[act.I_MS, 1] = 1.0
    Bq[act.I_D, 2] = 1.0
    Bq[act.I_L, 3] = 1.0
    B = np.vstack([np.zeros((n, len(INPUTS))), Minv @ Bq])
    C = np.zeros((len(OUTPUTS), 2 * n))
    C[0, act.I_MP] = 1.0
    C[1, n + act.I_MS] = 1.0
    h = 1e-8
    drg_dxp = (float(ratio(g, x_p + h, x_s)) - float(ratio(g, x_p - h, x_s))) / (2 * h)
    drg_dxs = (float(ratio(g, x_p, x_s + h)) - float(ratio(g, x_p, x_s - h))) / (2 * h)
    omega_s = r_s * op.omega_p
    C[2, n + act.I_S] = -1.0 / (op.omega_p * r_g)
    C[2, n + act.I_P] = omega_s / (op.omega_p**2 * r_g)
    C[2, act.I_XP] = omega_s / (op.omega_p * r_g**2) * drg_dxp
    C[2, act.I_XS] = omega_s / (op.omega_p * r_g**2) * drg_dxs
    C[3, n + act.I_P] = 1.0
    C[4, n + act.I_S] = 1.0
    C[5, act.I_XP] = 1.0
    C[6, act.I_MS] = 1.0
    C[7, act.I_XP] = drg_dxp
    C[7, act.I_XS] = drg_dxs
    states = tuple(act.COORDINATES) + tuple(f"d_{c}" for c in act.COORDINATES)
    ss = StateSpace(A=A, B=B, C=C, D=np.zeros((len(OUTPUTS), len(INPUTS))), inputs=INPUTS, outputs=OUTPUTS,
                    states=states)
    return LinearModel(M=M, D=D, K=K, coordinates=act.COORDINATES, ss=ss, k_bt=k_bt, c_br=c_br, F_s=F_s, nu=nu)


def _kappa(p: PlantParams, x_p: float, x_s: float, T_p_i: float, omega_p: float) -> float:
    return clamping_fast(p.geometry, p.belt, x_p, x_s, T_p_i, omega_p).kappa


def variator_model(p: PlantParams, op: OperatingPoint, *, x_p_dot: float = 0.0,
                   length_neutral_shift: bool = False) -> StateSpace:
    """The variator on the rig without the Empact mechanism: forces applied directly at the sheaves.

    Coordinates [θ_p, x_p, θ_s, x_s, θ_d, θ_l] (the rig shafts as in :func:`linearize`, the sheaves
    held only by the belt spring, Shafai damping on x_p and the belt damper c_br). Inputs
    ``VARIATOR_INPUTS`` = [F_p,act, F_s,act] [N] (closing forces, Figure 2.5: +x_p and −x_s),
    outputs ``VARIATOR_OUTPUTS`` = [x_p, ν]. Used for the variator-only identification (Figure 5.22).
    ``length_neutral_shift``: the thesis' B.4 simplification Δ_x = 0 (:func:`belt_gradient`).
    """
    lm = linearize(p, op, x_p_dot=x_p_dot, length_neutral_shift=length_neutral_shift)
    keep = [act.I_P, act.I_XP, act.I_S, act.I_XS, act.I_D, act.I_L]
    # Remove the actuation: drop its bodies and springs (rebuild M, K, D on the kept coordinates).
    actuation_springs = {"worm", "chain", "primary thrust bearing", "secondary thrust bearing"}
    n_full = act.N_Q
    M = np.zeros((n_full, n_full))
    for b in act.bodies(p):
        if np.count_nonzero(b.row[[i for i in range(n_full) if i not in keep]]) == 0:
            M += b.inertia * np.outer(b.row, b.row)
    K = lm.K.copy()
    D = lm.D.copy()
    for spring in act.springs(p):
        if spring.name in actuation_springs:
            K -= spring.k * np.outer(spring.row, spring.row)
            D -= p.compliance.beta * spring.k * np.outer(spring.row, spring.row)
    idx = np.ix_(keep, keep)
    Mk, Kk, Dk = M[idx], K[idx], D[idx]
    n = len(keep)
    Minv = np.linalg.inv(Mk)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Kk, -Minv @ Dk]])
    Bq = np.zeros((n, 2))
    Bq[1, 0] = 1.0
    Bq[3, 1] = -1.0
    B = np.vstack([np.zeros((n, 2)), Minv @ Bq])
    C = np.zeros((2, 2 * n))
    C[0, 1] = 1.0
    full = lm.ss.C[2]
    for j, i in enumerate(keep):
        C[1, j] = full[i]
        C[1, n + j] = full[n_full + i]
    states = tuple(act.COORDINATES[i] for i in keep) + tuple(f"d_{act.COORDINATES[i]}" for i in keep)
    return StateSpace(A=A, B=B, C=C, D=np.zeros((2, 2)), inputs=VARIATOR_INPUTS, outputs=VARIATOR_OUTPUTS,
                      states=states)


TABLE_B1 = {"LOW": (8.7, 21.1, 25.0, 48.9, 77.5), "MED": (7.7, 21.0, 24.9, 49.0, 76.8),
            "OD": (7.3, 21.1, 24.9, 49.1, 76.0)}
"""Table B.1: undamped eigenfrequencies [Hz] at LOW, MED and OD."""


MODE_SPRINGS: tuple[tuple[str, ...], ...] = (
    ("primary thrust bearing", "secondary thrust bearing", "belt"), ("worm",), ("TC",), ("driveshaft",), ("chain",))
"""The spring(s) each mode of Table B.1 lives in (App. B.4 and Figure B.1): #1 chain + thrust bearings + belt
(the chain's share is below the bearings' and the belt's), #2 the primary worm, #3 the TC (drive motor, TC,
primary shaft), #4 the driveshaft (secondary shaft, driveshaft, load motor), #5 the secondary chain."""


def mode_energies(p: PlantParams, r_g: float, *, f_max: float = 100.0,
                  f_rigid: float = 0.05) -> list[tuple[float, dict[str, float]]]:
    """Elastic undamped modes below ``f_max`` [Hz] with the share of potential energy in each spring.

    Per mode (frequency, {spring name: E_spring / E_total}), the belt spring named ``belt``: what Figure B.1
    shows at r_g = 1. Conditions as :func:`eigenfrequencies`.
    """
    w2, V, K = _undamped(p, r_g)
    out = []
    for i, lam in enumerate(w2):
        f = math.sqrt(max(float(lam), 0.0)) / (2.0 * math.pi)
        if not f_rigid < f < f_max:
            continue
        v = V[:, i]
        total = float(v @ K @ v)
        share = {s.name: s.k * float(s.row @ v) ** 2 / total for s in act.springs(p)}
        share["belt"] = max(0.0, 1.0 - sum(share.values()))
        out.append((f, share))
    return out


MODE_SHARE_MIN = 0.5
"""Least share of a mode's potential energy its spring(s) must hold for :func:`identified_modes` to name it
that Table B.1 mode [-] (assumed: a majority; Figure B.1's modes are each dominated by their springs)."""

SHEAVE_ERROR_BOUND = (10.0, 2e-5)
"""§4.1: with T_mp = 10 N·m at the primary servo (and 1 N·m at the secondary) the static reconstruction of
the sheave positions (eq. 4.1–4.2, rigid springs) is off by less than 2e-5 m: (T_mp [N·m], Δx_p [m])."""


def identified_modes(p: PlantParams, r_g: float) -> list[float]:
    """The model's frequencies [Hz] of the five modes of Table B.1, each the mode below 100 Hz with the
    largest energy share in that mode's spring(s) (:data:`MODE_SPRINGS`) when that share is at least
    :data:`MODE_SHARE_MIN`; NaN where no mode qualifies (with the shipped stiff worm, mode 2: the worm's
    mode lies above 100 Hz)."""
    modes_ = mode_energies(p, r_g)
    taken: set[int] = set()
    out = []
    for springs_ in MODE_SPRINGS:
        free = [(sum(sh.get(n, 0.0) for n in springs_), j) for j, (_, sh) in enumerate(modes_) if j not in taken]
        share, j = max(free, default=(0.0, -1))
        if share < MODE_SHARE_MIN:
            out.append(math.nan)
            continue
        taken.add(j)
        out.append(modes_[j][0])
    return out


def worm_stiffness_bound(p: PlantParams) -> float:
    """The least servo-side worm stiffness [N·m/rad] that §4.1's bound allows (:data:`SHEAVE_ERROR_BOUND`).

    The worm twist T_mp / k_w at the servo moves the primary sheave by (T_mp / k_w) s z / r_w that eq. 4.2
    does not see, so k_w ≥ T_mp s z / (r_w Δx_p): the stiffness at which the twist alone uses the whole
    2e-5 m (rig-p2: 25.0 N·m/rad). It is a lower bound: the thrust bearing adds its deflection to the error,
    so at this k_w the model's total error at 10 N·m is above §4.1's. A worm mode at Table B.1's 21 Hz needs
    k_w ≤ (2π 21 Hz)² (J_servo + J_worm) = 1.58 N·m/rad: the thesis' two statements cannot both hold for a
    spring between the servo and the worm gear, and this model keeps §4.1's (:func:`calibrate_stiffnesses`).
    """
    T_mp, dx = SHEAVE_ERROR_BOUND
    a = p.actuation
    return T_mp * a.s * a.z / (a.r_w * dx)


STIFFNESS_FITS = ("bound", "identity")
"""The fits :func:`calibrate_stiffnesses` knows; the parameter files hold ``bound``."""


def calibrate_stiffnesses(p: PlantParams, *, fit: str = "bound") -> dict[str, float]:
    """Least-squares fit of the stiffnesses to Table B.1 over LOW / MED / OD (log frequencies).

    ``bound`` (the parameter files): k_w = :func:`worm_stiffness_bound` (§4.1), and k_c, k_b (= k_bp = k_bs),
    k_tc, k_d fitted to modes 1, 3, 4, 5, each matched to the model's mode of the same spring
    (:func:`identified_modes`): chain + thrust bearings + belt, TC, driveshaft, chain, as App. B.4 names them.
    Mode 2 (the worm) is not reproduced: the §4.1 worm puts its mode far above Table B.1's 21 Hz.
    ``identity``: all five stiffnesses, every mode by spring; its soft worm twists under the up-shift's worm
    torque by a sheave error eq. 4.2 does not see, and ``shift`` runs away with it (docs/tuning-log.md).
    Returns {"k_w", "k_c", "k_b", "k_tc", "k_d"}.
    """
    if fit not in STIFFNESS_FITS:
        raise ParameterError("fit", fit, f"must be one of {', '.join(STIFFNESS_FITS)}")
    c, d = p.compliance, p.driveline
    slots = (0, 2, 3, 4) if fit == "bound" else (0, 1, 2, 3, 4)  # the Table B.1 modes fitted

    def with_k(x: Array) -> PlantParams:
        k = [float(v) for v in np.exp(x)]
        k_w = k.pop(0) if fit == "identity" else worm_stiffness_bound(p)
        k_c, k_b, k_tc, k_d = k
        return replace(p, compliance=replace(c, k_w=k_w, k_c=k_c, k_bp=k_b, k_bs=k_b),
                       driveline=replace(d, k_tc=k_tc, k_d=k_d))

    def residual(x: Array) -> Array:
        q = with_k(x)
        out: list[float] = []
        for name, table in TABLE_B1.items():
            f = identified_modes(q, RATIOS[name])
            out.extend(math.log((f[i] if math.isfinite(f[i]) else 1e3) / table[i]) for i in slots)
        return np.array(out)

    x0 = np.log([c.k_c, c.k_bp, d.k_tc, d.k_d])
    if fit == "identity":  # start in its basin: the worm softened by (Table B.1's worm frequency / its own)²
        f_w, _ = max(mode_energies(p, 1.0, f_max=1e3), key=lambda m: m[1].get("worm", 0.0))
        x0 = np.concatenate([[math.log(c.k_w * (TABLE_B1["MED"][1] / f_w) ** 2)], x0])
    sol = optimize.least_squares(residual, x0, x_scale=1.0)
    q = with_k(sol.x)
    return {"k_w": q.compliance.k_w, "k_c": q.compliance.k_c, "k_b": q.compliance.k_bp, "k_tc": q.driveline.k_tc,
            "k_d": q.driveline.k_d}
