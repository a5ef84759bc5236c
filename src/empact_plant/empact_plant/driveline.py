"""Rig and vehicle driveline, thesis §3.1 (eq. 3.1), §A.2–A.3: motors, TC, road load.

* Drive motor S1 (or the engine): torque limited by the table ``driveline.S1_speed/S1_torque``
  (rig: 267 N·m to 2900 rpm, then 78 kW to 5000 rpm; vehicle: the full-load curve). The rig motor
  also brakes (four-quadrant drive) with the same limit; the engine delivers between a motoring drag
  of −0.1 T_max (assumed) and its full-load torque, and nothing above ω_max.
* Torque converter: locked = spring k_tc + damper c_tc (§3.1.1); open = eq. 3.1,
  T_imp = b_tc(r) ω_in², T_tur = α_tc(r) b_tc(r) ω_in², r = ω_out/ω_in; in overrun (r > 1) the roles
  swap with α = 1 (assumed). Lock-up: the clutch slips with capacity ``TC_LOCK_CAPACITY`` until the
  speeds meet within 1 rad/s, then the isolator spring engages unstressed.
* Road load (vehicle on the chassis dyno): F = m g f_r + ½ ρ C_dA v², at the wheel radius.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

__all__ = ["TC_LOCK_CAPACITY", "road_load_torque", "s1_limit", "tc_open_torques"]

TC_LOCK_CAPACITY = 400.0
"""Lock-up clutch torque capacity while engaging [N·m] (assumed: 2× the engine's 210 N·m)."""


@njit(cache=True)
def s1_limit(speeds: npt.NDArray[np.float64], torques: npt.NDArray[np.float64], omega: float) -> float:
    """Maximum drive torque at speed ω [N·m] (linear in the table, 0 beyond its last speed)."""
    w = abs(omega)
    if w > speeds[-1] * 1.0001:
        return 0.0
    return float(np.interp(w, speeds, torques))


@njit(cache=True)
def tc_open_torques(r_grid: npt.NDArray[np.float64], alpha: npt.NDArray[np.float64],
                    b: npt.NDArray[np.float64], omega_in: float, omega_out: float) -> tuple[float, float]:
    """(impeller load T_imp, turbine torque T_tur) [N·m] of the open converter, eq. 3.1.

    T_imp opposes the input; T_tur drives the output. Forward rotation (ω_in > 0) is assumed.
    """
    w_in = max(omega_in, 0.0)
    w_out = max(omega_out, 0.0)
    if w_in <= 1e-6 and w_out <= 1e-6:
        return 0.0, 0.0
    if w_out <= w_in:
        r = w_out / w_in
        bb = float(np.interp(r, r_grid, b))
        aa = float(np.interp(r, r_grid, alpha))
        T_imp = bb * w_in * w_in
        return T_imp, aa * T_imp
    # Overrun: the turbine drives the impeller, α = 1 (assumed).
    r = w_in / w_out
    bb = float(np.interp(r, r_grid, b))
    T = bb * w_out * w_out
    return -T, -T


@njit(cache=True)
def road_load_torque(v: float, mass: float, f_roll: float, rho: float, cdA: float, r_wheel: float) -> float:
    """Road-load torque at the wheels opposing v [N·m]: (m g f_r tanh(v/0.1) + ½ ρ C_dA v|v|) r_w."""
    return (mass * 9.81 * f_roll * math.tanh(v / 0.1) + 0.5 * rho * cdA * v * abs(v)) * r_wheel
