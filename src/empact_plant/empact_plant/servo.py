"""Servo motors and amplifiers, thesis §2.2.1 (eq. 2.3–2.4) and Table A.1.

The amplifiers run in current mode: the commanded torque is delivered (k i) up to the peak torque
T_max. Electrical loss (T/k)² R in the windings, a constant 25 W in each amplifier, and no
regeneration: negative mechanical power is not credited (§2.2.1, "the servomotors can not be used as
generators").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from empact_plant.params import ServoParams

__all__ = ["ServoPower", "saturate", "servo_power", "servo_power_kernel"]


@dataclass(frozen=True, slots=True)
class ServoPower:
    """Power of one servo and its amplifier [W] (eq. 2.3–2.4)."""

    mech: float
    """Mechanical power ω T [W] (negative when the servo is driven)."""
    elec: float
    """Winding loss (T/k)² R [W]."""
    amp: float
    """Amplifier dissipation [W]."""

    @property
    def consumed(self) -> float:
        """Power drawn from the supply: max(ω T, 0) + (T/k)² R + amplifier loss [W] (no regeneration)."""
        return max(self.mech, 0.0) + self.elec + self.amp


def servo_power(servo: ServoParams, T: float, omega: float) -> ServoPower:
    """Power of a servo delivering torque T [N·m] at speed ω [rad/s] (eq. 2.3–2.4)."""
    return ServoPower(mech=omega * T, elec=(T / servo.k) ** 2 * servo.R, amp=servo.amp_loss)


@njit(cache=True)
def servo_power_kernel(T: float, omega: float, k: float, R: float, amp: float) -> float:
    """Consumed servo power max(ω T, 0) + (T/k)² R + P_amp [W] (eq. 2.3–2.4, no regeneration)."""
    return max(omega * T, 0.0) + (T / k) ** 2 * R + amp


def saturate(T: float, T_max: float) -> tuple[float, bool]:
    """(T clipped to ±T_max, whether it was clipped)."""
    if not math.isfinite(T):
        raise ValueError(f"servo torque must be finite, got {T!r}")
    if T_max < T:
        return T_max, True
    if -T_max > T:
        return -T_max, True
    return T, False
