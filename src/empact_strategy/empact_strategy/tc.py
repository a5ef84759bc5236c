"""Torque-converter lock-up strategy (§7): open below 1300 rpm engine speed, with hysteresis.

The thesis states only the opening rule ("the TC clutch is opened for engine speeds below 1300 rpm",
§7 introduction). The closing rule and the dwell time are assumed here:

* open  when the engine speed ω_e < 1300 rpm (thesis);
* close when the primary (turbine) speed ω_p ≥ 1450 rpm and the clutch has been open for at least the
  dwell time. Testing the turbine speed means that after lock-up (ω_e = ω_p) the engine runs at
  ≥ 1450 rpm, 150 rpm above the opening threshold: the hysteresis band that keeps the clutch from
  chattering;
* a minimum dwell of 0.5 s in each state.
"""

from __future__ import annotations

from dataclasses import dataclass

from empact_strategy.engine import RPM
from empact_strategy.errors import ParameterError

__all__ = ["TcParams", "TcStrategy", "locked_at_start"]


@dataclass(frozen=True, slots=True)
class TcParams:
    """Lock-up thresholds."""

    open_below_rpm: float = 1300.0
    """Engine speed below which the clutch opens [rpm] — thesis §7."""
    close_above_rpm: float = 1450.0
    """Primary (turbine) speed above which the clutch closes [rpm] — assumed (150 rpm hysteresis)."""
    dwell_s: float = 0.5
    """Minimum time in a state before switching again [s] — assumed."""

    def __post_init__(self) -> None:
        if not 0.0 < self.open_below_rpm < self.close_above_rpm:
            raise ParameterError("tc.close_above_rpm", self.close_above_rpm,
                                 f"must exceed open_below_rpm = {self.open_below_rpm}")
        if self.dwell_s < 0.0:
            raise ParameterError("tc.dwell_s", self.dwell_s, "must be >= 0")


def locked_at_start(params: TcParams, omega_e: float, omega_p: float) -> bool:
    """Whether a run that starts at engine speed ω_e and primary (turbine) speed ω_p [rad/s] starts with
    the clutch closed: the engine at or above the closing speed and pump and turbine together (within 2 %)."""
    return omega_e >= params.close_above_rpm * RPM and abs(omega_e - omega_p) < 0.02 * max(omega_e, 1.0)


class TcStrategy:
    """Lock-up clutch command from the engine and primary speeds."""

    def __init__(self, params: TcParams | None = None, *, locked: bool = False) -> None:
        self.params = params if params is not None else TcParams()
        self._initial = locked
        self.reset()

    def reset(self, locked: bool | None = None) -> None:
        """Back to the initial state (or to ``locked`` if given)."""
        self.locked = self._initial if locked is None else locked
        self._dwell = self.params.dwell_s

    def update(self, dt: float, omega_e: float, omega_p: float) -> bool:
        """Clutch state after dt [s] at engine speed ω_e and primary speed ω_p [rad/s]; True = closed."""
        p = self.params
        self._dwell += dt
        if self._dwell < p.dwell_s:
            return self.locked
        if self.locked and omega_e < p.open_below_rpm * RPM:
            self.locked = False
            self._dwell = 0.0
        elif not self.locked and omega_p >= p.close_above_rpm * RPM and omega_e >= p.close_above_rpm * RPM:
            self.locked = True
            self._dwell = 0.0
        return self.locked
