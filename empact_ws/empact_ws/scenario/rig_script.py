"""Scripted rig experiments (thesis §6.3–6.4): the ``rig-script`` source of the batch and graph runners.

The TU/e rig of §A.2: the drive motor S1 holds the primary speed ω_p with a PI controller (≈ 1 Hz
closed-loop bandwidth, §6.3), the load motor S2 applies a constant torque T_S2 (braking: negative), and
a script adds load pulses/steps (``Disturbance.T_load``) and ratio changes. A ratio change moves the
primary sheave reference x_p,ref at a constant ẋ_p,ref towards a target ratio; ẋ_p,ref passes the
3rd-order 5 Hz Butterworth of §7.1, and θ_mp,ref = r_p x_p,ref, r_g,ref follow by the static
reconstruction (eq. 3.9 + 4.2). The slip reference is a table over r_g (linear interpolation, §6.3), or
``slip_ref: strategy``: the drive cycles' ratio- and load-dependent reference of §7.2
(``empact_strategy.slipref.SlipReference`` with its default tables and the plant's traction curves), lowered
at light load so that carrying T_p,est needs T_ms ≥ 0.1 N·m — the reference of the rig experiments of §6.4.2.
T_p is estimated as the drive-motor torque command (the rig's "engine torque", §4.3); T_ICE likewise.

Source mapping (scenario ``source:``), every key optional except where noted::

    kind: rig-script
    omega_p: 200.0                 # ω_p,ref [rad/s]
    T_S2: -50.0                    # load motor torque [N·m]
    pi_bandwidth_hz: 1.0           # drive-motor speed loop
    duration_s: 10.0               # done() after this
    slip_ref: {r_g: [0.5, 1.0, 2.0], nu: [0.018, 0.008, 0.008]}   # or: strategy (§7.2)
    ratio:  [{t: 1.0, r_g: 2.0, x_p_dot: 0.004}, ...]     # start time, target ratio, |ẋ_p,ref| [m/s]
    load:   [{t: 1.0, duration: 0.1, T: -50.0, label: pulse-50}, ...]   # added to T_S2 via T_load
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import signal

from empact_control.config import SLIP_TABLE_6_3
from empact_control.drive_motor import driveline_inertia, speed_pi_gains
from empact_control.errors import ConfigError
from empact_control.estimator import Estimator
from empact_msgs_py.protocols import SourceOutput
from empact_msgs_py.types import (
    Disturbance,
    GroundTruth,
    Measurement,
    MotorCommand,
    References,
    ShiftMode,
    TcCommand,
)
from empact_plant import geometry
from empact_plant.params import PlantParams
from empact_strategy.slipref import PlantTraction, SlipReference

__all__ = ["LoadEvent", "RatioMove", "RigScriptSource", "driveline_inertia", "speed_pi_gains"]

_KEYS = ("kind", "omega_p", "T_S2", "pi_bandwidth_hz", "duration_s", "slip_ref", "ratio", "load", "J_eq")


@dataclass(frozen=True, slots=True)
class RatioMove:
    """From time ``t`` [s], move x_p,ref at |ẋ_p,ref| = ``x_p_dot`` [m/s] until r_g,ref = ``r_g``."""

    t: float
    r_g: float
    x_p_dot: float


@dataclass(frozen=True, slots=True)
class LoadEvent:
    """Extra load torque ``T`` [N·m] (negative brakes) from ``t`` for ``duration`` [s]."""

    t: float
    duration: float
    T: float
    label: str


def _strategy_slip_reference(params: PlantParams) -> Callable[[float, float], float]:
    """The drive cycles' §7.2 slip reference ν_ref(r_g, T_p) on this plant (``slip_ref: strategy``)."""
    ref = SlipReference(params.geometry, params.actuation.r_s, None, PlantTraction(params.traction))
    return ref.reference


def _num(cfg: Mapping[str, Any], key: str, default: float | None = None) -> float:
    value = cfg.get(key, default)
    if value is None:
        raise ConfigError(f"source.{key}", value, "missing")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"source.{key}", value, "must be a finite number")
    return float(value)


class RigScriptSource:
    """Scripted rig experiment: drive-motor speed PI, constant load, load events and ratio moves.

    Reads: Measurement.omega_p, theta_mp, theta_ms (initial ratio), the plant's stamp. Writes:
    References, MotorCommand, TcCommand (locked), Disturbance, every 1 ms.
    """

    rate_hz = 1000.0

    def __init__(self, params: PlantParams, *, omega_p: float, T_S2: float, duration_s: float,
                 slip_r_g: tuple[float, ...], slip_nu: tuple[float, ...], moves: tuple[RatioMove, ...],
                 loads: tuple[LoadEvent, ...], pi_bandwidth_hz: float = 1.0, J_eq: float | None = None,
                 slip_reference: Callable[[float, float], float] | None = None) -> None:
        """``slip_reference(r_g, T_p)`` [-], if given, replaces the ``slip_r_g``/``slip_nu`` table (which may
        then be empty)."""
        if slip_reference is None and not len(slip_r_g):
            raise ConfigError("source.slip_ref", slip_r_g, "needs a table or a slip_reference")
        if len(slip_r_g) != len(slip_nu):
            raise ConfigError("source.slip_ref", (slip_r_g, slip_nu), "r_g and nu must match in length")
        self.params = params
        self.slip_reference = slip_reference
        self.omega_p_ref = omega_p
        self.T_S2 = T_S2
        self.duration_s = duration_s
        self.slip_r_g = np.asarray(slip_r_g, dtype=float)
        self.slip_nu = np.asarray(slip_nu, dtype=float)
        self.moves = tuple(sorted(moves, key=lambda m: m.t))
        self.loads = tuple(sorted(loads, key=lambda e: e.t))
        self.estimator = Estimator(params)
        self.pi_bandwidth_hz = pi_bandwidth_hz
        self.J_eq = J_eq
        g = params.geometry
        grid = np.linspace(g.r_g_min, g.r_g_max, 4001)
        xp, _ = geometry.positions_from_ratio(g, grid)
        self._xp_grid = np.asarray(xp, dtype=float)  # increasing in r_g
        self._r_grid = grid
        # 3rd-order Butterworth at 5 Hz on ẋ_p,ref (§7.1), discretized by Tustin at 1 kHz.
        b, a = signal.butter(3, 5.0, fs=self.rate_hz)
        self._b = np.asarray(b, dtype=float)
        self._a = np.asarray(a, dtype=float)
        self._output = SourceOutput
        self.reset()

    # ----------------------------------------------------------------------------------------------

    @classmethod
    def from_config(cls, params: PlantParams, cfg: Mapping[str, Any]) -> RigScriptSource:
        """Build from a scenario's ``source:`` mapping (see the module docstring)."""
        if not isinstance(cfg, Mapping):
            raise ConfigError("source", cfg, "must be a mapping")
        unknown = sorted(set(cfg) - set(_KEYS))
        if unknown:
            raise ConfigError(f"source.{unknown[0]}", cfg[unknown[0]], f"unknown key; known: {list(_KEYS)}")
        slip = cfg.get("slip_ref", SLIP_TABLE_6_3)
        strategy_ref: Callable[[float, float], float] | None = None
        r_g: tuple[float, ...] = ()
        nu: tuple[float, ...] = ()
        if slip == "strategy":
            strategy_ref = _strategy_slip_reference(params)
        else:
            if not isinstance(slip, Mapping) or "r_g" not in slip or "nu" not in slip:
                raise ConfigError("source.slip_ref", slip, "must be {r_g: [...], nu: [...]} or 'strategy'")
            try:
                r_g = tuple(float(v) for v in slip["r_g"])
                nu = tuple(float(v) for v in slip["nu"])
            except (TypeError, ValueError):
                raise ConfigError("source.slip_ref", slip, "r_g and nu must be lists of numbers") from None
            if len(r_g) != len(nu) or not r_g or any(b <= a for a, b in itertools.pairwise(r_g)):
                raise ConfigError("source.slip_ref", slip, "r_g must increase and match nu in length")
        moves = []
        for i, m in enumerate(cfg.get("ratio", []) or []):
            if not isinstance(m, Mapping):
                raise ConfigError(f"source.ratio[{i}]", m, "must be {t, r_g, x_p_dot}")
            move = RatioMove(_num(m, "t"), _num(m, "r_g"), abs(_num(m, "x_p_dot")))
            g = params.geometry
            if not g.r_g_min <= move.r_g <= g.r_g_max or move.x_p_dot <= 0.0:
                raise ConfigError(f"source.ratio[{i}]", dict(m), "r_g outside the end stops or x_p_dot = 0")
            moves.append(move)
        loads = []
        for i, e in enumerate(cfg.get("load", []) or []):
            if not isinstance(e, Mapping):
                raise ConfigError(f"source.load[{i}]", e, "must be {t, duration, T}")
            ev = LoadEvent(_num(e, "t"), _num(e, "duration"), _num(e, "T"), str(e.get("label", f"load{i}")))
            if ev.duration <= 0.0:
                raise ConfigError(f"source.load[{i}].duration", ev.duration, "must be > 0")
            loads.append(ev)
        bw = _num(cfg, "pi_bandwidth_hz", 1.0)
        if bw <= 0:
            raise ConfigError("source.pi_bandwidth_hz", bw, "must be > 0")
        J_eq = cfg.get("J_eq")
        omega_p = _num(cfg, "omega_p", 200.0)
        if omega_p <= 0.0:  # the slip ν = 1 − ω_s / (r_g ω_p) of eq. 3.3 and the PI's load estimate need ω_p > 0
            raise ConfigError("source.omega_p", omega_p, "must be > 0 [rad/s]: the drive motor turns the primary "
                              "forward")
        if J_eq is not None and not (isinstance(J_eq, (int, float)) and not isinstance(J_eq, bool)
                                     and math.isfinite(J_eq) and J_eq > 0.0):
            raise ConfigError("source.J_eq", J_eq, "must be a finite number > 0 [kg m^2]")
        return cls(params, omega_p=omega_p, T_S2=_num(cfg, "T_S2", 0.0),
                   duration_s=_num(cfg, "duration_s", 10.0), slip_r_g=r_g, slip_nu=nu, moves=tuple(moves),
                   loads=tuple(loads), pi_bandwidth_hz=bw, J_eq=None if J_eq is None else float(J_eq),
                   slip_reference=strategy_ref)

    # ----------------------------------------------------------------------------------------------

    def reset(self) -> None:
        """Back to t = 0 (the ratio reference restarts from the first measurement's estimate)."""
        self._started = False
        self._x_p_ref = 0.0
        self._move = -1
        self._target = 1.0
        self._ramp = 0.0
        self._zi = np.zeros(3)
        self._pi_int = 0.0
        self._last_t = 0.0
        self.x_p_dot_ref = 0.0

    def nu_ref(self, r_g: float, T_p: float) -> float:
        """Slip reference ν_ref(r_g, T_p) [-]: linear interpolation of the table (§6.3), which does not depend
        on T_p, or the source's load-dependent reference at the input torque T_p [N·m] (module docstring;
        §7.2's is 0 at T_p = 0, as on the drive cycles)."""
        if self.slip_reference is not None:
            return float(self.slip_reference(r_g, T_p))
        return float(np.interp(r_g, self.slip_r_g, self.slip_nu))

    def load_at(self, t: float) -> float:
        """Extra load torque T_load [N·m] at time t [s]."""
        return sum(e.T for e in self.loads if e.t <= t < e.t + e.duration)

    def _ratio_of(self, x_p: float) -> float:
        return float(np.interp(x_p, self._xp_grid, self._r_grid))

    def _xp_of(self, r_g: float) -> float:
        return float(np.interp(r_g, self._r_grid, self._xp_grid))

    def update(self, measurement: Measurement, truth: GroundTruth | None) -> Any:
        """References and rig commands for the measurement stamped t_k."""
        SourceOutput = self._output
        t = measurement.stamp_ns * 1e-9
        dt = 1.0 / self.rate_hz
        if not self._started:
            self._started = True
            # start from the sheave position the servo holds, x_p = θ_mp / r_p (eq. 4.2), so K1 starts
            # without error: the ratio reconstructed from both servos (eq. 3.9) includes the belt's and the
            # actuation's compliance, which θ_mp,ref (unstretched belt) does not, and starting from it made
            # K1 move the sheave by up to 0.5 rad of θ_mp at OD before any scripted event
            self._x_p_ref = self.estimator.sheaves(measurement.theta_mp, measurement.theta_ms)[0]
            r0 = self._ratio_of(self._x_p_ref)
            self._ramp = self._x_p_ref
            self._zi = signal.lfilter_zi(self._b, self._a) * self._x_p_ref
            self._zi = np.asarray(self._zi, dtype=float)
            self._target = r0
            self._pi_int = measurement.T_S1  # bumpless: start from the settled drive torque
        # ratio script: pick the active move and the commanded sheave speed
        while self._move + 1 < len(self.moves) and self.moves[self._move + 1].t <= t:
            self._move += 1
            self._target = self.moves[self._move].r_g
        x_target = self._xp_of(self._target)
        speed = self.moves[self._move].x_p_dot if self._move >= 0 else 0.0
        self._ramp += min(max(x_target - self._ramp, -speed * dt), speed * dt)
        # the ramp through the 3rd-order 5 Hz Butterworth (§7.1; direct form II transposed, DC gain 1,
        # so x_p,ref ends exactly at the target); ẋ_p,ref is the filtered ramp's rate
        b, a = self._b, self._a
        x = self._ramp
        y = b[0] * x + self._zi[0]
        self._zi[0] = b[1] * x - a[1] * y + self._zi[1]
        self._zi[1] = b[2] * x - a[2] * y + self._zi[2]
        self._zi[2] = b[3] * x - a[3] * y
        self.x_p_dot_ref = (y - self._x_p_ref) / dt
        self._x_p_ref = y
        r_ref = self._ratio_of(self._x_p_ref)
        theta_ref = self._x_p_ref * self.estimator.r_p
        # drive motor: PI on ω_p (≈ 1 Hz), plant ≈ 1/(J_eq s): k_p = 2π f J, zero at f/4
        k_p, k_i = speed_pi_gains(self.params, r_ref, self.pi_bandwidth_hz, self.J_eq)
        e = self.omega_p_ref - measurement.omega_p
        T_S1 = self._pi_int + k_p * e
        self._pi_int += k_i * e * dt
        nu = self.nu_ref(r_ref, T_S1)
        T_load = self.load_at(t)
        stamp = measurement.stamp_ns
        refs = References(stamp_ns=stamp, r_g_ref=r_ref, x_p_dot_ref=self.x_p_dot_ref, theta_mp_ref=theta_ref,
                          nu_ref=nu, T_p_est=T_S1, T_ice=T_S1, tc_locked=True, shift_mode=ShiftMode.NORMAL)
        return SourceOutput(references=refs, motor=MotorCommand(stamp_ns=stamp, T_S1=T_S1, T_S2=self.T_S2),
                            tc=TcCommand(stamp_ns=stamp, lock=True),
                            disturbance=Disturbance(stamp_ns=stamp, T_load=T_load))

    @property
    def duration(self) -> float:
        """The script's length [s] (``duration_s``), under the name every source gives its own."""
        return self.duration_s

    def done(self, stamp_ns: int) -> bool:
        """Over after ``duration_s``."""
        return stamp_ns * 1e-9 >= self.duration_s - 1e-12

    def phases(self) -> list[dict[str, Any]]:
        """The script's events (load events and ratio moves) for per-phase summaries."""
        out: list[dict[str, Any]] = [{"label": e.label, "kind": "load", "t": e.t, "duration": e.duration,
                                      "T": e.T} for e in self.loads]
        out += [{"label": f"shift->{m.r_g:g}@{m.x_p_dot * 1e3:g}mm/s", "kind": "ratio", "t": m.t,
                 "r_g": m.r_g, "x_p_dot": m.x_p_dot} for m in self.moves]
        return sorted(out, key=lambda p: p["t"])
