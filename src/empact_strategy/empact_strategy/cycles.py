"""Drive cycles: the FTP72 speed trace (§7.3) and the pedal script of the Audi chassis-dyno cycle (§7.4).

The FTP72 (EPA Urban Dynamometer Driving Schedule, 40 CFR Part 86 App. I) ships with the package as
``data/ftp72_udds.csv`` (1 Hz, mph). :class:`SpeedTrace` interpolates it linearly and gives the
reference acceleration as the linear interpolation of central differences.

The Audi cycle of §7.4 was driven by hand; the thesis gives its order of events and the TC times only.
:func:`audi_a3_script` writes those events as a script (the timing between them is assumed, chosen so
that the hard braking ends after the TC opens at 521 s):

======  ==========================================================  ====================
start   action                                                      ends
======  ==========================================================  ====================
0 s     stand still, brake 30 %                                     5 s
5 s     launch, 55 % throttle                                       v ≥ 70 km/h
        hold 70 km/h                                                100 s
100 s   soft braking, brake 10 % (≈ 1 m/s²)                         v ≤ 12 km/h
        hold 12 km/h                                                140 s
140 s   50 % throttle                                               v ≥ 80 km/h
        hold 80 km/h (TC closes at 239 s)                           260 s
260 s   five short kickdowns, 60 % for 3 s every 40 s, hold 80 between  460 s
460 s   hold 80 km/h                                                518 s
518 s   relatively fast braking, brake 60 % (≈ 6 m/s²); TC opens 521 s  standstill
        stand still, brake 30 %                                     540 s
======  ==========================================================  ====================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import numpy.typing as npt

from empact_strategy._interp import Table
from empact_strategy.errors import CycleError

__all__ = ["MPH", "PedalCommand", "PedalScript", "PedalStep", "SpeedTrace", "audi_a3_script", "load_ftp72"]

MPH = 0.44704
"""One mile per hour in m/s."""

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class SpeedTrace:
    """A speed-time trace v(t) [m/s] sampled at ``t`` [s]."""

    t: FloatArray
    v: FloatArray
    name: str = "trace"
    a: FloatArray = field(init=False, repr=False)
    """dv/dt at ``t`` by central differences [m/s²]."""
    _v_fast: Table = field(init=False, repr=False, compare=False)
    _a_fast: Table = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.t.ndim != 1 or self.t.shape != self.v.shape or len(self.t) < 2:
            raise CycleError(self.name, f"needs matching 1-D time and speed arrays, got {self.t.shape}, {self.v.shape}")
        if np.any(np.diff(self.t) <= 0.0) or not np.all(np.isfinite(self.v)) or np.any(self.v < 0.0):
            raise CycleError(self.name, "times must ascend and speeds be finite and >= 0")
        object.__setattr__(self, "a", np.gradient(self.v, self.t))
        object.__setattr__(self, "_v_fast", Table(self.t, self.v))
        object.__setattr__(self, "_a_fast", Table(self.t, self.a))

    @property
    def duration(self) -> float:
        """Last time of the trace [s]."""
        return float(self.t[-1])

    def speed(self, t: float) -> float:
        """Cycle speed v_FTP(t) [m/s] (linear; held at the ends)."""
        return self._v_fast(float(t))

    def acceleration(self, t: float) -> float:
        """Reference acceleration dv/dt [m/s²] (central differences, linear in between; 0 outside)."""
        if t < self.t[0] or t > self.t[-1]:
            return 0.0
        return self._a_fast(float(t))


def load_ftp72(path: str | Path | None = None) -> SpeedTrace:
    """The FTP72 / UDDS trace (1370 samples, 0–1369 s) from the shipped CSV or ``path``."""
    try:
        if path is None:
            text = resources.files("empact_strategy").joinpath("data/ftp72_udds.csv").read_text()
            name = "ftp72_udds.csv"
        else:
            text = Path(path).read_text()
            name = str(path)
    except OSError as exc:
        raise CycleError(str(path), f"cannot be read: {exc}") from None
    rows = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    if not rows or rows[0].strip() != "time_s,speed_mph":
        raise CycleError(name, "first non-comment line must be the header 'time_s,speed_mph'")
    try:
        data = np.array([[float(x) for x in row.split(",")] for row in rows[1:]])
    except ValueError as exc:
        raise CycleError(name, f"malformed row: {exc}") from None
    if data.ndim != 2 or data.shape[1] != 2:
        raise CycleError(name, "every row must be 'time_s,speed_mph'")
    return SpeedTrace(t=data[:, 0], v=data[:, 1] * MPH, name=name)


@dataclass(frozen=True, slots=True)
class PedalStep:
    """One step of a pedal script.

    Starts at ``t_start`` [s] (or, if ``None``, when the previous step ends). Either sets the pedals
    (``throttle``, ``brake`` ∈ [0, 1]) or holds a speed ``v_hold`` [m/s] with the driver's PI. Ends at
    ``t_end`` or when the speed crosses ``v_until`` (upwards if it lies above the start speed of the
    step, downwards otherwise; ``v_until = 0`` means standstill).
    """

    t_start: float | None
    throttle: float = 0.0
    brake: float = 0.0
    v_hold: float | None = None
    t_end: float | None = None
    v_until: float | None = None

    def __post_init__(self) -> None:
        if not (0.0 <= self.throttle <= 1.0 and 0.0 <= self.brake <= 1.0):
            raise CycleError("pedal step", f"throttle {self.throttle} and brake {self.brake} must lie in [0, 1]")
        if self.t_end is None and self.v_until is None:
            raise CycleError("pedal step", "needs t_end or v_until")


@dataclass(frozen=True, slots=True)
class PedalCommand:
    """What the script asks of the driver at one instant."""

    throttle: float
    brake: float
    v_hold: float | None
    tc_lock: bool | None
    """TC command of the script (``None``: leave it to the TC strategy)."""


class PedalScript:
    """Stateful player of a list of :class:`PedalStep` with an optional TC schedule."""

    def __init__(self, steps: tuple[PedalStep, ...], *, tc_locked_between: tuple[float, float] | None = None,
                 name: str = "pedal script") -> None:
        if not steps:
            raise CycleError(name, "has no steps")
        self.steps = steps
        self.tc_locked_between = tc_locked_between
        self.name = name
        self.reset()

    def reset(self) -> None:
        """Back to the first step."""
        self._index = 0
        self._entered: float | None = None
        self._v_enter = 0.0

    @property
    def finished(self) -> bool:
        """All steps done."""
        return self._index >= len(self.steps)

    @property
    def duration(self) -> float | None:
        """End time of the last step if it ends on time, else ``None``."""
        return self.steps[-1].t_end

    def _ended(self, step: PedalStep, t: float, v: float) -> bool:
        if step.t_end is not None and t >= step.t_end:
            return True
        if step.v_until is not None:
            if step.v_until <= 0.0:
                return v <= 0.05
            rising = step.v_until > self._v_enter
            return v >= step.v_until if rising else v <= step.v_until
        return False

    def update(self, t: float, v: float) -> PedalCommand:
        """The command at time t [s] and vehicle speed v [m/s]; advances through finished steps."""
        while self._index < len(self.steps):
            step = self.steps[self._index]
            if self._entered is None:
                if step.t_start is not None and t < step.t_start:
                    break  # waiting for the step's start time: keep the previous step's command
                self._entered = t
                self._v_enter = v
            if self._ended(step, t, v):
                self._index += 1
                self._entered = None
                continue
            break
        idx = min(self._index, len(self.steps) - 1)
        if self._entered is None and self._index > 0:
            idx = self._index - 1
        step = self.steps[idx]
        tc: bool | None = None
        if self.tc_locked_between is not None:
            tc = self.tc_locked_between[0] <= t < self.tc_locked_between[1]
        return PedalCommand(throttle=step.throttle, brake=step.brake, v_hold=step.v_hold, tc_lock=tc)


def audi_a3_script() -> PedalScript:
    """The chassis-dyno cycle of §7.4 as a script (table in the module docstring)."""
    kmh = 1.0 / 3.6
    steps: list[PedalStep] = [
        PedalStep(0.0, brake=0.3, t_end=5.0),
        PedalStep(5.0, throttle=0.55, v_until=70 * kmh, t_end=60.0),
        PedalStep(None, v_hold=70 * kmh, t_end=100.0),
        PedalStep(100.0, brake=0.1, v_until=12 * kmh, t_end=135.0),
        PedalStep(None, v_hold=12 * kmh, t_end=140.0),
        PedalStep(140.0, throttle=0.5, v_until=80 * kmh, t_end=200.0),
        PedalStep(None, v_hold=80 * kmh, t_end=260.0),
    ]
    for k in range(5):
        t0 = 260.0 + 40.0 * k
        steps.append(PedalStep(t0, throttle=0.6, t_end=t0 + 3.0))
        steps.append(PedalStep(None, v_hold=80 * kmh, t_end=t0 + 40.0))
    steps += [
        PedalStep(460.0, v_hold=80 * kmh, t_end=518.0),
        PedalStep(518.0, brake=0.6, v_until=0.0, t_end=530.0),
        PedalStep(None, brake=0.3, t_end=540.0),
    ]
    return PedalScript(tuple(steps), tc_locked_between=(239.0, 521.0), name="audi-a3")
