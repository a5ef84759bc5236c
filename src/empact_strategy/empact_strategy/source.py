"""DriveCycleSource: strategy + driver of a drive cycle as a :class:`empact_ws.protocols.Source`.

Each update (100 Hz by default) reads only the :class:`Measurement` (ground truth is not used) and
answers References, MotorCommand, TcCommand and DriverSignals stamped with the measurement's stamp:

* engine speed ω_e and load-motor speed ω_l from their encoder *angles* differenced over the strategy
  period (10 ms: ten times finer than a 1 ms count of a 1024-line encoder); vehicle speed
  v = ω_l r_wheel / r_GB (or v = ω_s i_FDR r_wheel from the secondary Hall speed with
  ``speed_signal: secondary``), low-pass filtered at 10 Hz; the variogram uses the secondary speed
  filtered at 1 Hz (quasi-stationary, §4.3);
* TC: the lock-up strategy (:mod:`empact_strategy.tc`), or the pedal script's schedule;
* driver (:mod:`empact_strategy.driver`) → engine torque T_S1, brake torque, throttle;
* variogram → r_g target → pulley-speed reference (rate limit per shift mode, 5 Hz Butterworth) →
  r_g,ref, ẋ_p,ref, θ_mp,ref; T_p estimate = α_tc(ω_p/ω_e)·T_e (TC torque amplification from the
  plant's ``driveline.tc_alpha`` table when open, 1 when locked); ν_ref from the slip strategy;
* load motor T_S2 (negative = braking). On the rig (no ``vehicle`` section in the plant set) it
  emulates the vehicle as a chassis dyno does: a vehicle model m r² ω̇_m = T̂_d − T_road(v_m) − T_b,
  driven by the measured driveshaft torque (low-passed at 20 Hz), gives the wheel speed the rig must
  have, and the load motor applies T_L = T̂_d − J_load ω̇_m + K_w (ω_wheel − ω_m), K_w = ½ J_load / Δt
  (an ≈ 8 Hz speed loop on the rig's light load side, stable at the strategy rate), so the driver sees
  the 1360 kg vehicle at every frequency it acts on. In the vehicle set the plant itself carries road
  load and mass and T_S2 is the brake alone. The brake is a friction torque: sliding,
  T_b tanh(v / 0.1 m/s); sticking (v < 0.3 m/s and T_b ≥ |T̂_d − T_road|), exactly the torque that
  holds the wheels (the model's speed decays to rest in 0.2 s; in the vehicle set, plus a damping
  c ω_wheel with c = ½ J_load / Δt).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from empact_msgs_py.types import (
    DriverSignals,
    GroundTruth,
    Measurement,
    MotorCommand,
    References,
    TcCommand,
)
from empact_strategy.cycles import PedalScript, SpeedTrace, audi_a3_script, load_ftp72
from empact_strategy.driver import Driver, DriverOutput, DriverParams
from empact_strategy.engine import EngineModel, EngineParams
from empact_strategy.errors import ParameterError
from empact_strategy.reference import (
    PulleySpeedReference,
    ReferenceParams,
    ShiftModeDetector,
    ShiftModeParams,
)
from empact_strategy.slipref import PlantTraction, SlipParams, SlipReference
from empact_strategy.tc import TcParams, TcStrategy
from empact_strategy.variogram import Variogram, VariogramParams
from empact_strategy.vehicle import Driveline, RoadLoad

if TYPE_CHECKING:  # the workspace package owns the protocol types; imported lazily (no package cycle)
    from empact_ws.protocols import SourceOutput

__all__ = ["CYCLES", "DriveCycleSource"]

CYCLES = ("ftp72", "audi-a3")
"""Cycles the source knows: the FTP72 speed trace (§7.3) and the Audi chassis-dyno pedal script (§7.4)."""

_SECTIONS: dict[str, type] = {
    "engine": EngineParams, "variogram": VariogramParams, "reference": ReferenceParams,
    "shift_mode": ShiftModeParams, "slip": SlipParams, "tc": TcParams, "driver": DriverParams,
    "road_load": RoadLoad,
}
_TOP_KEYS = ("kind", "cycle", "rate_hz", "od_limit", "speed_signal", "duration_s", *_SECTIONS)

V_BRAKE = 0.1
"""Speed scale of the sliding brake's regularization tanh(v / V_BRAKE) [m/s] — assumed."""
V_STICK = 0.3
"""Below this speed a brake strong enough to hold the wheels sticks [m/s] — assumed."""
K_TRACK = 1.0
"""Rate at which the rig's vehicle model is pulled towards the measured wheel speed [1/s] — assumed:
slow against the ≈ 8 Hz load-speed loop; it only stops the model drifting away when the load motor
saturates."""
F_V_HZ = 10.0
"""Cut-off of the vehicle-speed filter [Hz] — assumed (encoder quantization; 10× the speed loop)."""
F_WS_HZ = 1.0
"""Cut-off of the secondary-speed filter for the variogram [Hz] — assumed (quasi-stationary, §4.3)."""
F_TD_HZ = 20.0
"""Cut-off of the driveshaft-torque filter of the vehicle emulation [Hz] — assumed: little lag at the
≈ 3 Hz shuffle mode of rig + emulated vehicle (a 5 Hz filter's lag there let the driver excite it, 60 s
FTP72 slice on rig P2), while removing most of the strain-gauge noise."""


def _section(name: str, cls: type, overrides: Any, base: Any = None) -> Any:
    if overrides is None:
        return base if base is not None else cls()
    if not isinstance(overrides, dict):
        raise ParameterError(f"source.{name}", overrides, "must be a mapping of field overrides")
    known = [f.name for f in dataclasses.fields(cls)]
    for key in overrides:
        if key not in known:
            raise ParameterError(f"source.{name}.{key}", overrides[key], f"unknown key; known: {known}")
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in overrides.items()}
    try:
        return dataclasses.replace(base if base is not None else cls(), **values)
    except TypeError as exc:
        raise ParameterError(f"source.{name}", overrides, str(exc)) from None


def _lowpass_alpha(f_c: float, dt: float) -> float:
    """Discrete first-order low-pass coefficient (exact for a step-invariant ZOH design)."""
    return 1.0 - math.exp(-2.0 * math.pi * f_c * dt)


class DriveCycleSource:
    """Strategy and driver of a drive cycle (see the module docstring)."""

    def __init__(self, params: Any, *, cycle: str = "ftp72", rate_hz: float = 100.0, od_limit: float | None = None,
                 speed_signal: str = "load", duration_s: float | None = None,
                 sections: dict[str, Any] | None = None) -> None:
        """``params`` is the plant's :class:`empact_plant.params.PlantParams`."""
        if cycle not in CYCLES:
            raise ParameterError("source.cycle", cycle, f"unknown cycle; known: {list(CYCLES)}")
        if not rate_hz > 0.0:
            raise ParameterError("source.rate_hz", rate_hz, "must be > 0")
        if speed_signal not in ("load", "secondary"):
            raise ParameterError("source.speed_signal", speed_signal, "must be 'load' or 'secondary'")
        from empact_ws.protocols import SourceOutput  # the workspace owns the protocol types

        self._output = SourceOutput
        sec = sections or {}
        self.params = params
        self.cycle = cycle
        self.rate_hz = float(rate_hz)
        self.dt = 1.0 / self.rate_hz
        self._period_ns = round(1e9 / self.rate_hz)
        if abs(self._period_ns * 1e-9 * self.rate_hz - 1.0) > 1e-9:
            raise ParameterError("source.rate_hz", rate_hz, "must give a whole number of nanoseconds per period")
        self.speed_signal = speed_signal
        geometry = params.geometry
        self.road: RoadLoad = _section("road_load", RoadLoad, sec.get("road_load"), RoadLoad.from_params(params))
        self.driveline = Driveline.from_params(params, self.road)
        self.engine = EngineModel(_section("engine", EngineParams, sec.get("engine")))
        default_od = 1.95 if cycle == "audi-a3" else geometry.r_g_max  # §7.4: OD limited to 1.95 in the Audi
        vg = _section("variogram", VariogramParams, sec.get("variogram"),
                      VariogramParams(r_g_od_limit=od_limit if od_limit is not None else default_od,
                                      r_g_low=geometry.r_g_min))
        self.variogram = Variogram(self.engine, self.driveline, vg)
        self.reference = PulleySpeedReference(geometry, params.actuation.r_p, self.rate_hz,
                                              _section("reference", ReferenceParams, sec.get("reference")))
        self.shift_mode = ShiftModeDetector(_section("shift_mode", ShiftModeParams, sec.get("shift_mode")))
        traction = getattr(params, "traction", None)
        self.slip = SlipReference(geometry, params.actuation.r_s, _section("slip", SlipParams, sec.get("slip")),
                                  PlantTraction(traction) if traction is not None else None)
        self.tc = TcStrategy(_section("tc", TcParams, sec.get("tc")))
        self.driver = Driver(self.engine, self.road, self.driveline,
                             _section("driver", DriverParams, sec.get("driver")))
        self.trace: SpeedTrace | None = load_ftp72() if cycle == "ftp72" else None
        self.script: PedalScript | None = audi_a3_script() if cycle == "audi-a3" else None
        if duration_s is not None:
            self.duration = float(duration_s)
        elif self.trace is not None:
            self.duration = self.trace.duration
        else:
            assert self.script is not None
            self.duration = float(self.script.duration or 0.0)
        dl = getattr(params, "driveline", None)
        self._tc_table = (np.asarray(dl.tc_r), np.asarray(dl.tc_alpha)) if dl is not None else None
        self.reset()

    @classmethod
    def from_config(cls, params: Any, cfg: dict[str, Any]) -> DriveCycleSource:
        """Build from a scenario's ``source:`` mapping ({kind: drive-cycle, cycle: ftp72|audi-a3, ...})."""
        if not isinstance(cfg, dict):
            raise ParameterError("source", cfg, "must be a mapping")
        for key, value in cfg.items():
            if key not in _TOP_KEYS:
                raise ParameterError(f"source.{key}", value, f"unknown key; known: {list(_TOP_KEYS)}")
        if cfg.get("kind", "drive-cycle") != "drive-cycle":
            raise ParameterError("source.kind", cfg.get("kind"), "must be 'drive-cycle'")
        return cls(params, cycle=str(cfg.get("cycle", "ftp72")), rate_hz=float(cfg.get("rate_hz", 100.0)),
                   od_limit=None if cfg.get("od_limit") is None else float(cfg["od_limit"]),
                   speed_signal=str(cfg.get("speed_signal", "load")),
                   duration_s=None if cfg.get("duration_s") is None else float(cfg["duration_s"]),
                   sections={k: cfg[k] for k in _SECTIONS if k in cfg})

    def reset(self) -> None:
        """Back to t = 0 (the first update initializes the filters from its measurement)."""
        self._started = False
        self._next_due_ns = 0
        self.driver.reset()
        self.shift_mode.reset()
        self.tc.reset(False)
        if self.script is not None:
            self.script.reset()
        self._v = 0.0
        self._w_s = 0.0
        self._T_lp = 0.0
        self._w_m = 0.0
        self._r_g = 1.0
        self._last: tuple[int, float, float] | None = None

    def done(self, stamp_ns: int) -> bool:
        """The cycle is over at ``stamp_ns``."""
        return stamp_ns * 1e-9 >= self.duration

    # ---------------------------------------------------------------------------------------------

    def _speeds(self, m: Measurement) -> tuple[float, float, float]:
        """(v, ω_s, ω_e): angle-differenced ω_l and ω_e over the last period (the measured speeds at start)."""
        dl = self.driveline
        if self._last is None:
            w_l, w_e = m.omega_l, m.omega_d
        else:
            stamp, theta_d, theta_l = self._last
            span = (m.stamp_ns - stamp) * 1e-9
            w_l = (m.theta_l - theta_l) / span
            w_e = (m.theta_d - theta_d) / span
        self._last = (m.stamp_ns, m.theta_d, m.theta_l)
        v = w_l * dl.r_wheel / dl.r_GB if self.speed_signal == "load" else float(dl.vehicle_speed(m.omega_s))
        return v, m.omega_s, w_e

    def _start(self, m: Measurement) -> None:
        self._v = m.omega_l * self.driveline.r_wheel / self.driveline.r_GB
        self._w_s, self._T_lp = m.omega_s, m.T_d
        self._w_m = max(0.0, self._v / self.driveline.r_wheel)
        r_g = self.reference.map.r_g_of(m.theta_mp / self.params.actuation.r_p)
        self.reference.reset(r_g)
        self._r_g = r_g
        self.tc.reset(m.omega_d >= self.tc.params.close_above_rpm * 2.0 * math.pi / 60.0
                      and abs(m.omega_d - m.omega_p) < 0.02 * max(m.omega_d, 1.0))
        self._started = True

    def _drive(self, t: float, v: float, omega_e: float, tc_locked: bool) -> tuple[DriverOutput, float]:
        if self.trace is not None:
            v_ref = self.trace.speed(t)
            out = self.driver.update(self.dt, v_ref, self.trace.acceleration(t), v, omega_e, self._r_g, tc_locked)
            return out, v_ref
        assert self.script is not None
        cmd = self.script.update(t, v)
        if cmd.v_hold is not None:
            return self.driver.update(self.dt, cmd.v_hold, 0.0, v, omega_e, self._r_g, tc_locked), cmd.v_hold
        self.driver.integral = 0.0
        return self.driver.pedals(self.dt, cmd.throttle, cmd.brake, omega_e), v

    def _tc_state(self, t: float, w_e: float, m: Measurement) -> bool:
        # turbine speed for closing: the lower of the measured ω_p and the kinematic ω_s / r_g, so that a
        # slipping belt (ω_p up, ω_s not) does not close the clutch
        w_turbine = min(m.omega_p, self._w_s / self._r_g)
        locked = self.tc.update(self.dt, w_e, w_turbine)
        if self.script is not None and self.script.tc_locked_between is not None:
            lo, hi = self.script.tc_locked_between
            return lo <= t < hi
        return locked

    def _T_p_estimate(self, T_e: float, m: Measurement, tc_locked: bool) -> float:
        if tc_locked or self._tc_table is None:
            return T_e
        r_tc = m.omega_p / m.omega_d if m.omega_d > 1.0 else 0.0
        return T_e * float(np.interp(r_tc, *self._tc_table))

    def _brake(self, v: float, T_brake: float, T_drive: float) -> tuple[float, bool]:
        """(brake torque at the wheels, sticking) for speed v, pedal torque T_brake and the net drive
        torque T_drive the brake must resist at rest (sliding: T_b tanh(v / V_BRAKE))."""
        if v < V_STICK and T_brake > 0.0 and T_brake >= abs(T_drive):
            return T_drive, True
        return T_brake * math.tanh(v / V_BRAKE), False

    def _load_motor(self, v: float, w_wheel: float, T_brake: float) -> tuple[float, float]:
        """(T_S2, effective brake torque at the wheels)."""
        dl = self.driveline
        if not dl.emulate_vehicle:
            # the plant carries the vehicle: T_S2 is the brake; sticking = hold plus a damping that
            # brings the wheels to rest, c = ½ J_load / Δt (stable at the strategy rate)
            T_road = float(self.road.wheel_torque(v))
            T_b, stick = self._brake(v, T_brake, self._T_lp - T_road)
            if stick:
                c = 0.5 * dl.J_load_side / self.dt
                T_b = min(max(T_b + c * w_wheel, -T_brake), T_brake)
            return -float(dl.load_motor_torque(T_b)), T_b
        # rig: a 1360 kg vehicle model driven by the measured driveshaft torque; the load motor makes the
        # rig's load side follow the model's wheel speed (dyno-style inertia emulation)
        J_v = self.road.wheel_inertia
        v_m = self._w_m * dl.r_wheel
        T_road = float(self.road.wheel_torque(v_m))
        T_b, stick = self._brake(v_m, T_brake, self._T_lp - T_road)
        alpha_m = -self._w_m / 0.2 if stick else (self._T_lp - T_road - T_b) / J_v
        self._w_m = max(0.0, self._w_m + self.dt * (alpha_m + K_TRACK * (w_wheel - self._w_m)))
        K_w = 0.5 * dl.J_load_side / self.dt
        T_L = self._T_lp - dl.J_load_side * alpha_m + K_w * (w_wheel - self._w_m)
        return -float(dl.load_motor_torque(T_L)), T_b

    def update(self, measurement: Measurement, truth: GroundTruth | None) -> SourceOutput:
        """Answer the measurement stamped t_k (``truth`` is not used).

        Due every 1/rate_hz from the first measurement on; called in between (e.g. by a 1 kHz loop) it
        answers an empty :class:`SourceOutput`, i.e. "keep the last values".
        """
        m = measurement
        if not self._started:
            self._start(m)
            self._next_due_ns = m.stamp_ns
        if m.stamp_ns < self._next_due_ns:
            return self._output()  # not due: the last answer holds (protocols.py timing rule)
        self._next_due_ns += self._period_ns
        t = m.stamp_s
        v_raw, w_s_raw, w_e = self._speeds(m)
        self._v += _lowpass_alpha(F_V_HZ, self.dt) * (v_raw - self._v)
        self._w_s += _lowpass_alpha(F_WS_HZ, self.dt) * (w_s_raw - self._w_s)
        v = max(self._v, 0.0)
        tc_locked = self._tc_state(t, w_e, m)
        out, v_ref = self._drive(t, v, w_e, tc_locked)
        self._T_lp += _lowpass_alpha(F_TD_HZ, self.dt) * (m.T_d - self._T_lp)
        T_S2, T_b = self._load_motor(v, v_raw / self.driveline.r_wheel, out.T_brake)
        # emergency detection on the brake that actually decelerates (a standstill hold does not)
        decel = max(T_b, 0.0) / (self.road.mass * self.road.r_wheel) if out.brake_decel > 0.0 else 0.0
        mode = self.shift_mode.update(self.dt, out.throttle, decel)
        r_target = float(self.variogram.ratio_reference(out.throttle, self._w_s))
        ref = self.reference.update(self.dt, r_target, mode)
        self._r_g = ref.r_g_ref
        T_p = self._T_p_estimate(out.T_e, m, tc_locked)
        nu_ref = self.slip.reference(ref.r_g_ref, T_p)
        stamp = m.stamp_ns
        references = References(stamp_ns=stamp, r_g_ref=ref.r_g_ref, x_p_dot_ref=ref.x_p_dot_ref,
                                theta_mp_ref=ref.theta_mp_ref, nu_ref=nu_ref, T_p_est=T_p, T_ice=out.T_e,
                                tc_locked=tc_locked, shift_mode=ref.mode)
        motor = MotorCommand(stamp_ns=stamp, T_S1=out.T_e, T_S2=T_S2)
        driver = DriverSignals(stamp_ns=stamp, v_ref=v_ref, v=v, throttle=out.throttle,
                               T_e_demand=out.T_e_demand, T_brake=out.T_brake)
        return self._output(references=references, motor=motor, tc=TcCommand(stamp_ns=stamp, lock=tc_locked),
                            driver=driver)
