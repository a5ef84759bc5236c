"""Friction models of thesis §3.4: LuGre (eq. 3.39–3.41) with load-dependent levels (eq. 3.42–3.47).

Every friction element of the actuation is a LuGre contact on one relative coordinate u with
velocity u̇, friction torque T = σ0 z + σ1 ż + σ2 u̇ (3.39), ż = u̇ − σ0 |u̇| z / g (3.40) and the level
g = T_f (3.41) given by the element type:

* tooth friction (3.42)              T_f = T_in H_v f      (not used separately: lumped in the efficiencies)
* Palmgren bearing (3.43–3.46)       T_f = f1 F d_m + T_v(N ν_l)
* screw / worm efficiency (3.47)     T_f = T_in (1 − η)

The bristle ODE is integrated exactly over a step with u̇ held (it is linear in z):
z(t+h) = z_ss + (z − z_ss) exp(−σ0 |u̇| h / g), z_ss = sgn(u̇) g / σ0, which is unconditionally stable
however stiff the bristles are.

Units: Palmgren's formulas are written for d_m in mm and give N·mm; :func:`palmgren_torque` takes d_m
in metres and returns N·m.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = [
    "efficiency_level",
    "lugre_step",
    "lugre_torque",
    "palmgren_torque",
    "screw_level",
]


@njit(cache=True)
def palmgren_torque(F: float, d_m: float, f0: float, f1: float, nu_oil: float, omega: float) -> float:
    """Bearing friction level T_l + T_v [N·m] (eq. 3.43–3.46), F [N], d_m [m], ν_l [cSt], ω [rad/s]."""
    T_l = f1 * abs(F) * d_m  # eq. 3.44: N·mm with d_m in mm = N·m with d_m in m
    N = abs(omega) * 60.0 / (2.0 * math.pi)
    d_mm = d_m * 1e3
    if N * nu_oil > 2000.0:
        T_v = 1e-7 * f0 * (N * nu_oil) ** (2.0 / 3.0) * d_mm**3  # eq. 3.45 [N·mm]
    else:
        T_v = 160e-7 * f0 * d_mm**3  # eq. 3.46 [N·mm]
    return T_l + 1e-3 * T_v


@njit(cache=True)
def efficiency_level(T_in: float, eta: float, T_c: float) -> float:
    """Friction level of a worm, chain or gear stage T_c + |T_in| (1 − η) [N·m] (eq. 3.47)."""
    return T_c + abs(T_in) * (1.0 - eta)


@njit(cache=True)
def screw_level(F: float, s: float, eta: float) -> float:
    """Spindle friction level at the nut rotation [N·m]: |F| s (1 − η)/η, i.e. eq. 3.47 with T_in = F s / η."""
    return abs(F) * s * (1.0 - eta) / eta


@njit(cache=True)
def lugre_step(z: float, u_dot: float, g: float, sigma0: float, h: float) -> float:
    """Bristle deflection after a step h with relative speed u̇ held (exact solution of eq. 3.40)."""
    g = max(g, 1e-9)
    z_ss = g / sigma0 if u_dot > 0.0 else (-g / sigma0 if u_dot < 0.0 else 0.0)
    decay = math.exp(-sigma0 * abs(u_dot) * h / g)
    z_new = z_ss + (z - z_ss) * decay
    # The bristle cannot deflect beyond the sliding level g / σ0 (a load drop releases it).
    lim = g / sigma0
    return min(max(z_new, -lim), lim)


@njit(cache=True)
def lugre_torque(z: float, z_dot: float, u_dot: float, sigma0: float, sigma1: float, sigma2: float) -> float:
    """Friction torque σ0 z + σ1 ż + σ2 u̇ [N·m] (eq. 3.39)."""
    return sigma0 * z + sigma1 * z_dot + sigma2 * u_dot
