"""Variator geometry, thesis §3.2.1 (eq. 3.2–3.10) and §B.3 (eq. B.7).

Sign conventions of Figure 2.5 / 3.8: x_p > 0 closes the primary pulley (larger R_p), x_s > 0 opens
the secondary pulley (smaller R_s); both are zero at r_g = 1 with an unstretched belt.

Every function takes floats or numpy arrays and broadcasts. The solvers are Newton iterations on the
belt-length equation (3.7), which is smooth and monotonic over the whole ratio range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from empact_plant.errors import ParameterError

__all__ = [
    "GeometryParams",
    "belt_elongation",
    "belt_length",
    "dxs_dxp",
    "positions_from_ratio",
    "radii",
    "ratio",
    "secondary_from_primary",
    "sheave_offset",
    "slip",
    "span_angle",
    "wrap_angles",
]

ArrayLike = float | npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class GeometryParams:
    """Pushbelt variator geometry (§3.2.1)."""

    beta: float
    """Half pulley wedge angle β [rad]."""
    a: float
    """Shaft centre distance a [m]."""
    L0: float
    """Unstretched belt length L_0 [m] (at the band radius)."""
    r_g_min: float
    """Lowest geometric ratio (LOW end stop) [-]."""
    r_g_max: float
    """Highest geometric ratio (OD end stop) [-]."""

    def __post_init__(self) -> None:
        if not 0.0 < self.beta < math.pi / 4:
            raise ParameterError("geometry.beta", self.beta, "must lie in (0, π/4) rad")
        if self.a <= 0.0:
            raise ParameterError("geometry.a", self.a, "must be > 0 m")
        if 2.0 * self.a >= self.L0:
            raise ParameterError("geometry.L0", self.L0, f"must exceed 2a = {2 * self.a} m")
        if not 0.0 < self.r_g_min < 1.0 < self.r_g_max:
            raise ParameterError("geometry.r_g_min/r_g_max", (self.r_g_min, self.r_g_max),
                                 "must satisfy 0 < r_g_min < 1 < r_g_max")

    @property
    def R0(self) -> float:
        """Running radius at r_g = 1, R_0 = (L_0 − 2a) / 2π [m] (eq. 3.9)."""
        return (self.L0 - 2.0 * self.a) / (2.0 * math.pi)

    @property
    def tan_beta(self) -> float:
        """tan β [-]."""
        return math.tan(self.beta)


def radii(g: GeometryParams, x_p: ArrayLike, x_s: ArrayLike) -> tuple[ArrayLike, ArrayLike]:
    """Running radii (R_p, R_s) [m] from sheave positions x_p, x_s [m], eq. 3.9."""
    k = 2.0 * g.tan_beta
    return x_p / k + g.R0, -x_s / k + g.R0


def ratio(g: GeometryParams, x_p: ArrayLike, x_s: ArrayLike) -> ArrayLike:
    """Geometric ratio r_g = R_p / R_s [-] from sheave positions, eq. 3.2 and 3.9."""
    R_p, R_s = radii(g, x_p, x_s)
    return R_p / R_s


def span_angle(g: GeometryParams, R_p: ArrayLike, R_s: ArrayLike) -> ArrayLike:
    """Angle φ of the straight belt spans [rad]: R_p − R_s = a sin φ (eq. 3.7)."""
    return np.arcsin(np.clip((R_p - R_s) / g.a, -1.0, 1.0))


def wrap_angles(g: GeometryParams, R_p: ArrayLike, R_s: ArrayLike) -> tuple[ArrayLike, ArrayLike]:
    """Wrapped angles (φ_p, φ_s) = (π + 2φ, π − 2φ) [rad], eq. 3.8."""
    phi = span_angle(g, R_p, R_s)
    return math.pi + 2.0 * phi, math.pi - 2.0 * phi


def belt_length(g: GeometryParams, R_p: ArrayLike, R_s: ArrayLike) -> ArrayLike:
    """Belt length L = 2a cos φ + φ_p R_p + φ_s R_s [m] for the given running radii, eq. 3.7."""
    phi = span_angle(g, R_p, R_s)
    return 2.0 * g.a * np.cos(phi) + (math.pi + 2.0 * phi) * R_p + (math.pi - 2.0 * phi) * R_s


def belt_elongation(g: GeometryParams, x_p: ArrayLike, x_s: ArrayLike) -> ArrayLike:
    """Belt elongation ΔL = L − L_0 [m] from the sheave positions, eq. 3.10.

    Written as in the thesis: ΔL = (φ_p x_p − φ_s x_s) / 2 tan β − 2a (1 − cos φ), with
    φ = arcsin((x_p + x_s) / (2a tan β)).
    """
    phi = np.arcsin(np.clip((x_p + x_s) / (2.0 * g.a * g.tan_beta), -1.0, 1.0))
    phi_p = math.pi + 2.0 * phi
    phi_s = math.pi - 2.0 * phi
    return (phi_p * x_p - phi_s * x_s) / (2.0 * g.tan_beta) - 2.0 * g.a * (1.0 - np.cos(phi))


def _solve_Rs(g: GeometryParams, r_g: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """R_s such that a belt of length L_0 runs at ratio r_g (Newton on eq. 3.7)."""
    R_s = np.full_like(r_g, g.R0)
    for _ in range(50):
        R_p = r_g * R_s
        phi = np.arcsin(np.clip((R_p - R_s) / g.a, -1.0, 1.0))
        L = 2.0 * g.a * np.cos(phi) + (math.pi + 2.0 * phi) * R_p + (math.pi - 2.0 * phi) * R_s
        # dL/dR_s at fixed r_g: the φ terms cancel (dL/dφ = 0 with a sin φ = R_p − R_s).
        dL = (math.pi + 2.0 * phi) * r_g + (math.pi - 2.0 * phi)
        step = (L - g.L0) / dL
        R_s = R_s - step
        if np.all(np.abs(step) < 1e-15):
            break
    return R_s


def positions_from_ratio(g: GeometryParams, r_g: ArrayLike) -> tuple[ArrayLike, ArrayLike]:
    """Sheave positions (x_p, x_s) [m] that give ratio r_g with an unstretched belt (ΔL = 0).

    This is the static reconstruction the strategy and the estimator use (§4.1).
    """
    r = np.asarray(r_g, dtype=float)
    if np.any(r <= 0.0) or not np.all(np.isfinite(r)):
        raise ValueError(f"geometric ratio must be finite and > 0, got {r_g!r}")
    R_s = _solve_Rs(g, np.atleast_1d(r))
    R_p = r.reshape(R_s.shape) * R_s if R_s.shape else r * R_s
    k = 2.0 * g.tan_beta
    x_p = k * (R_p - g.R0)
    x_s = -k * (R_s - g.R0)
    if np.ndim(r_g) == 0:
        return float(x_p[0]), float(x_s[0])
    return x_p.reshape(r.shape), x_s.reshape(r.shape)


def secondary_from_primary(g: GeometryParams, x_p: ArrayLike) -> ArrayLike:
    """x_s [m] that keeps the belt unstretched for a given x_p [m] (Newton on eq. 3.10)."""
    xp = np.atleast_1d(np.asarray(x_p, dtype=float))
    x_s = xp.copy()  # equal travel is the first-order answer (eq. B.7 with φ ≈ 0)
    k = 2.0 * g.tan_beta
    for _ in range(50):
        R_p = xp / k + g.R0
        R_s = -x_s / k + g.R0
        phi = np.arcsin(np.clip((R_p - R_s) / g.a, -1.0, 1.0))
        L = 2.0 * g.a * np.cos(phi) + (math.pi + 2.0 * phi) * R_p + (math.pi - 2.0 * phi) * R_s
        dL = -(math.pi - 2.0 * phi) / k  # dL/dx_s: the φ terms cancel
        step = (L - g.L0) / dL
        x_s = x_s - step
        if np.all(np.abs(step) < 1e-15):
            break
    if np.ndim(x_p) == 0:
        return float(x_s[0])
    return x_s.reshape(np.shape(x_p))


def dxs_dxp(g: GeometryParams, x_p: ArrayLike) -> ArrayLike:
    """f(x_p) = dx_s/dx_p along the unstretched-belt path [-], used in eq. 3.28.

    From dL = 0: φ_p dR_p + φ_s dR_s = 0 with dR_p = dx_p / 2tanβ and dR_s = −dx_s / 2tanβ.
    """
    x_s = secondary_from_primary(g, x_p)
    R_p, R_s = radii(g, x_p, x_s)
    phi_p, phi_s = wrap_angles(g, R_p, R_s)
    return phi_p / phi_s


def sheave_offset(g: GeometryParams, R_p: ArrayLike, R_s: ArrayLike) -> ArrayLike:
    """Δ_x = x_p − x_s [m] along the unstretched-belt path (ΔL = 0) at radii R_p, R_s (App. B.3, eq. B.7).

    From eq. 3.7–3.9 with L = L_0: R_p + R_s − 2R_0 = 2a(1 − cos φ − φ sin φ)/π, hence
    Δ_x = 2 tan β (R_p + R_s − 2R_0) = (4a tan β / π)(1 − cos φ − φ sin φ) ≤ 0, zero at r_g = 1.
    Its change is positive when shifting LOW → MED and negative MED → OD, as §B.3 states.
    Eq. B.7 as printed (2a sin φ tan β) is odd in φ and cannot equal x_p − x_s, which is even in φ
    on this path; the printed form is not used.
    """
    phi = span_angle(g, R_p, R_s)
    return 4.0 * g.a * g.tan_beta / math.pi * (1.0 - np.cos(phi) - phi * np.sin(phi))


def slip(omega_p: ArrayLike, omega_s: ArrayLike, r_g: ArrayLike) -> ArrayLike:
    """Relative slip ν = 1 − r_s / r_g with r_s = ω_s / ω_p [-], eq. 3.3 and 3.6.

    Undefined at ω_p = 0 (App. B.2); callers switch slip control off at low speed.
    """
    return 1.0 - omega_s / (omega_p * r_g)
