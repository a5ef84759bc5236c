"""Continuous designs → discrete 1 kHz realizations with an explicit, separable integrator state.

A controller of the thesis (§5.4.1, §6.1.1) is a rational K(s) with at most one pole at the origin.
It is split into the parallel form K(s) = k_i / s + K_r(s) (partial fraction at s = 0), and each part
is discretized with the *same* named method, Tustin (bilinear) with frequency prewarping:

    s ← (ω_w / tan(ω_w T / 2)) · (z − 1)/(z + 1)

which is exactly ``scipy.signal.cont2discrete(..., method="bilinear")`` applied with the
equivalent step T_w = 2 tan(ω_w T/2)/ω_w. Because the integrator state is its own scalar, hold,
reset and anti-windup act on it exactly, while K_r keeps the high-frequency behaviour (§6.3:
"when switching the integrator part of K_3, the high frequency behaviour of the controller is
maintained").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import signal

from empact_control import _kernel
from empact_control.errors import DesignError

__all__ = ["ContinuousDesign", "DiscreteController", "DiscreteRealization", "discretize", "tustin_step"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ContinuousDesign:
    """K(s) = num(s) / den(s), polynomials in descending powers of s; ``integrator`` if den(0) = 0."""

    num: tuple[float, ...]
    den: tuple[float, ...]

    @property
    def integrator(self) -> bool:
        """Whether K(s) has a pole at the origin."""
        return abs(self.den[-1]) <= 1e-12 * max(abs(c) for c in self.den)

    def freqresp(self, f_hz: FloatArray) -> npt.NDArray[np.complex128]:
        """K(j 2π f) [controller units]."""
        s = 2j * math.pi * np.asarray(f_hz, dtype=float)
        return np.asarray(np.polyval(self.num, s) / np.polyval(self.den, s), dtype=np.complex128)

    def split(self) -> tuple[float, tuple[float, ...], tuple[float, ...]]:
        """(k_i, num_r, den_r) with K(s) = k_i / s + num_r(s) / den_r(s)."""
        num = np.asarray(self.num, dtype=float)
        den = np.asarray(self.den, dtype=float)
        if not self.integrator:
            return 0.0, tuple(num), tuple(den)
        den_r = den[:-1]  # den = s · den_r
        if abs(den_r[-1]) <= 1e-12 * np.max(np.abs(den_r)):
            raise DesignError("controller has a double pole at s = 0; only one integrator is supported")
        k_i = float(num[-1] / den_r[-1])
        # K − k_i/s = (num − k_i den_r) / (s den_r); the numerator vanishes at 0, divide it by s.
        n = np.polysub(num, k_i * den_r)
        n = np.trim_zeros(n, "f") if np.any(n) else np.zeros(1)
        n = n[:-1] if n.size > 1 else np.zeros(1)
        return k_i, tuple(float(c) for c in n), tuple(float(c) for c in den_r)


def tustin_step(dt: float, prewarp_hz: float | None) -> float:
    """Equivalent bilinear step T_w [s] that prewarps Tustin at ``prewarp_hz`` (exact match there)."""
    if prewarp_hz is None or prewarp_hz <= 0.0:
        return dt
    w = 2.0 * math.pi * prewarp_hz
    if w * dt / 2.0 >= math.pi / 2.0:
        raise DesignError(f"prewarp frequency {prewarp_hz} Hz is at or above the Nyquist frequency")
    return 2.0 * math.tan(w * dt / 2.0) / w


@dataclass(frozen=True)
class DiscreteRealization:
    """x[k+1] = A x[k] + B e[k]; u_r[k] = C x[k] + D e[k] (the K_r part), plus the integrator gain.

    The integrator is the Tustin integrator  x_i[k+1] = x_i[k] + k_i T_w e[k],
    u_i[k] = x_i[k] + k_i T_w/2 · e[k].
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: float
    k_i: float
    T_w: float
    dt: float

    def freqresp(self, f_hz: FloatArray) -> npt.NDArray[np.complex128]:
        """K(e^{jωT}) of the whole discrete controller."""
        z = np.exp(2j * math.pi * np.asarray(f_hz, dtype=float) * self.dt)
        n = self.A.shape[0]
        out = np.empty(z.shape, dtype=np.complex128)
        for i, zi in enumerate(z):
            r = self.D + (self.C @ np.linalg.solve(zi * np.eye(n) - self.A, self.B)).item() if n else self.D
            integ = self.k_i * self.T_w / 2.0 * (zi + 1.0) / (zi - 1.0) if self.k_i else 0.0
            out[i] = r + integ
        return out


def discretize(design: ContinuousDesign, dt: float, prewarp_hz: float | None = None) -> DiscreteRealization:
    """Tustin (bilinear) discretization with prewarping at ``prewarp_hz`` of both parallel parts."""
    if not dt > 0.0:
        raise DesignError(f"sample time dt = {dt!r} must be > 0")
    k_i, num_r, den_r = design.split()
    T_w = tustin_step(dt, prewarp_hz)
    A, B, C, D = signal.tf2ss(num_r, den_r)
    if A.size == 0:
        A_d = np.zeros((0, 0))
        B_d = np.zeros((0, 1))
        C_d = np.zeros((1, 0))
        D_d = float(np.asarray(D).item())
    else:
        A_d, B_d, C_d, D_m, _ = signal.cont2discrete((A, B, C, D), T_w, method="bilinear")
        D_d = float(np.asarray(D_m).item())
    return DiscreteRealization(A=np.asarray(A_d, float), B=np.asarray(B_d, float).reshape(-1, 1),
                               C=np.asarray(C_d, float).reshape(1, -1), D=D_d, k_i=k_i, T_w=T_w, dt=dt)


class DiscreteController:
    """Runs a :class:`DiscreteRealization` sample by sample with exact integrator handling.

    ``step(e, gain, integrate, u_min, u_max, offset)`` returns the saturated output
    ``clip(offset + gain·u_r + u_i)``. The integrator state ``x_i`` is kept in *output* units (the
    gain multiplies its increments), so a change of the scheduled gain never steps the output.
    Anti-windup is *conditional integration*: the integrator is
    not advanced in a sample where the output is saturated and the error would drive it further
    into the limit. With ``integrate=False`` the integrator state is held (§6.3 strategy 4).
    """

    def __init__(self, realization: DiscreteRealization) -> None:
        self.realization = realization
        self._n = realization.A.shape[0]
        self._A = realization.A
        self._B = realization.B[:, 0]
        self._C = realization.C[0, :]
        # Orders 2 and 3 run on scalars in the numba kernel, bit-identical to the numpy products
        # (:mod:`empact_control._kernel`); the state then lives in the packed vector ``_s``.
        self._fast = self._n in (2, 3)
        self._p = (_kernel.pack(self._A, self._B, self._C, realization.D, realization.k_i, realization.T_w)
                   if self._fast else np.zeros(0))  # the kernel's packed layout holds orders up to 3
        self._s = np.zeros(_kernel.S_LEN)
        self._x = np.zeros(self._n)
        self._x_i = 0.0
        self._saturated = False
        self._last_unsaturated = 0.0

    # The fast path keeps x, x_i, saturated and last_unsaturated in the kernel's state vector.
    @property
    def x(self) -> FloatArray:
        """K_r state vector (a copy on the fast path: assign to change it)."""
        return self._s[:self._n].copy() if self._fast else self._x

    @x.setter
    def x(self, value: FloatArray) -> None:
        if self._fast:
            self._s[:self._n] = value
        else:
            self._x = np.asarray(value, dtype=float)

    @property
    def x_i(self) -> float:
        """Integrator state [output units]."""
        return float(self._s[_kernel.S_XI]) if self._fast else self._x_i

    @x_i.setter
    def x_i(self, value: float) -> None:
        if self._fast:
            self._s[_kernel.S_XI] = value
        else:
            self._x_i = value

    @property
    def saturated(self) -> bool:
        """Whether the last output was clipped."""
        return bool(self._s[_kernel.S_SAT]) if self._fast else self._saturated

    @saturated.setter
    def saturated(self, value: bool) -> None:
        if self._fast:
            self._s[_kernel.S_SAT] = 1.0 if value else 0.0
        else:
            self._saturated = value

    @property
    def last_unsaturated(self) -> float:
        """The last output before clipping."""
        return float(self._s[_kernel.S_LAST]) if self._fast else self._last_unsaturated

    @last_unsaturated.setter
    def last_unsaturated(self, value: float) -> None:
        if self._fast:
            self._s[_kernel.S_LAST] = value
        else:
            self._last_unsaturated = value

    def reset(self, x_i: float = 0.0) -> None:
        """Zero the K_r states and set the integrator state to ``x_i`` [output units]."""
        self.x = np.zeros(self._n)
        self.x_i = float(x_i)
        self.saturated = False

    def peek(self, e: float, gain: float = 1.0) -> tuple[float, float]:
        """(u_r, u_i) [output units] for error ``e`` without advancing the state."""
        r = self.realization
        u_r = gain * (float(self._C @ self.x) + r.D * e if self._n else r.D * e)
        u_i = self.x_i + gain * r.k_i * r.T_w / 2.0 * e
        return u_r, u_i

    def step(self, e: float, *, gain: float = 1.0, integrate: bool = True, u_min: float = -math.inf,
             u_max: float = math.inf, offset: float = 0.0) -> float:
        """One sample: output for error ``e`` [input units], then advance the state."""
        if self._fast:
            return _kernel.lti_step(self._p, self._s, e, gain, integrate, u_min, u_max, offset)  # type: ignore[no-any-return]
        r = self.realization
        u_r, u_i = self.peek(e, gain)
        u = offset + u_r + u_i
        self.last_unsaturated = u
        u_sat = min(max(u, u_min), u_max)
        self.saturated = u_sat != u
        drive = gain * r.k_i * e
        winding = (u > u_max and drive > 0.0) or (u < u_min and drive < 0.0)
        if self._n:
            self.x = self._A @ self.x + self._B * e
        if integrate and not winding:
            self.x_i += gain * r.k_i * r.T_w * e
        return u_sat
