"""Approximate realization from pulse responses, thesis §5.2 (eq. 5.3–5.20).

A pulse of ``l`` samples and amplitude ``A`` is applied to input i from sample 0 to l−1; sample k of the
record is the response y_k (so y_0 already contains the direct feedthrough D·A). With s_k the step
response (s_k = Σ_{j≤k} h_j, h the Markov parameters) the pulse response is P_k = s_k − s_{k−l}
(eq. 5.4–5.5), hence

* step reconstruction (eq. 5.17):   s_k = P_k + s_{k−l};
* impulse reconstruction (eq. 5.6–5.8): h_k = s_k − s_{k−1} = Σ_{i=0}^{floor(k/l)} (P_{k−il} − P_{k−il−1}).

Both are normalized by A (to a unit impulse / unit step). The impulse reconstruction feeds Kung's
algorithm (Hankel H_E, H_A, H_B, H_C, eq. 5.9–5.16); the step reconstruction feeds the modified Hankel
matrices of Van Helmont et al. (eq. 5.18–5.20), whose entries are partial sums of Markov parameters
(H_E[i, j] = S̃_{i+j+1} − S̃_i, S̃ the step response without feedthrough, S̃_0 = 0).

Data shape: (N,) single output, (N, ny) single input, or (N, ny, nu) with the input index last.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import control
import numpy as np
from numpy.typing import NDArray

from empact_control.ident.errors import DataError, OrderError

__all__ = [
    "Method",
    "Mode",
    "Realization",
    "hankel_matrices",
    "impulse_from_pulse",
    "modal_parameters",
    "realize",
    "select_order",
    "step_from_pulse",
]

Array = NDArray[np.float64]
Method = Literal["impulse", "step"]


def _as_3d(p: Array) -> Array:
    a = np.asarray(p, dtype=float)
    if a.ndim == 1:
        a = a[:, None, None]
    elif a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3:
        raise DataError("pulse response", a.shape, "expected (N,), (N, ny) or (N, ny, nu)")
    if not np.all(np.isfinite(a)):
        raise DataError("pulse response", "non-finite", "contains NaN or inf")
    return a


def step_from_pulse(pulse_response: Array, *, pulse_length: int, amplitude: float = 1.0) -> Array:
    """Unit-step response s_k from an l-sample pulse response, eq. 5.17 (s_k = P_k + s_{k−l}) / A.

    Returns shape (N, ny, nu).
    """
    if pulse_length < 1:
        raise DataError("pulse_length", pulse_length, "must be >= 1 sample")
    if amplitude == 0.0 or not np.isfinite(amplitude):
        raise DataError("amplitude", amplitude, "must be finite and non-zero")
    p = _as_3d(pulse_response) / amplitude
    s = p.copy()
    for k in range(pulse_length, s.shape[0]):
        s[k] += s[k - pulse_length]
    return s


def impulse_from_pulse(pulse_response: Array, *, pulse_length: int, amplitude: float = 1.0) -> Array:
    """Unit-impulse response (Markov parameters) D_k from an l-sample pulse response, eq. 5.6–5.8.

    D_0 = P_0, D_k = P_k − P_{k−1} for k ≤ l and D_k = Σ_{i=0}^{floor(k/l)} (P_{k−il} − P_{k−il−1})
    beyond (P_{−1} = 0), normalized by A. Returns shape (N, ny, nu).
    """
    s = step_from_pulse(pulse_response, pulse_length=pulse_length, amplitude=amplitude)
    return np.diff(s, axis=0, prepend=np.zeros_like(s[:1]))


def hankel_matrices(
    sequence: Array, *, method: Method, size: int
) -> tuple[Array, Array, Array, Array]:
    """(H_E, H_A, H_B, H_C) of block size ``size`` (r).

    ``method='impulse'``: ``sequence`` are Markov parameters D_k, eq. 5.9–5.11 (H_E[i, j] = D_{i+j+1}).
    ``method='step'``: ``sequence`` is the unit-step response s_k; with S̃_k = s_k − s_0 the modified
    matrices of eq. 5.18–5.20 (H_E[i, j] = S̃_{i+j+1} − S̃_i). H_A is H_E shifted one sample.
    Blocks are (ny × nu); H_E is (r·ny × r·nu), H_B (r·ny × nu), H_C (ny × r·nu).
    """
    seq = _as_3d(sequence)
    n, ny, nu = seq.shape
    if size < 1 or 2 * size + 1 > n:
        raise DataError("hankel size r", size, f"needs 1 <= r and 2r+1 <= N = {n}")
    i = np.arange(size)
    idx = i[:, None] + i[None, :] + 1
    if method == "impulse":
        e4, a4 = seq[idx], seq[idx + 1]
    elif method == "step":
        st = seq - seq[0][None]
        e4 = st[idx] - st[i][:, None]
        a4 = st[idx + 1] - st[i + 1][:, None]
    else:
        raise DataError("method", method, "must be 'impulse' or 'step'")

    def flat(b: Array) -> Array:
        return np.asarray(b.transpose(0, 2, 1, 3).reshape(size * ny, size * nu))

    h_e, h_a = flat(e4), flat(a4)
    h_b = h_e[:, :nu].copy()
    h_c = h_e[:ny, :].copy()
    return h_e, h_a, h_b, h_c


def select_order(
    singular_values: Array, *, max_order: int | None = None, threshold_db: float | None = None
) -> int:
    """System order ρ from the Hankel singular values σ_1 ≥ σ_2 ≥ … (§5.2, §5.4.1).

    Default: the largest gap, ρ = argmax σ_ρ/σ_{ρ+1} (ρ ≤ ``max_order``). With ``threshold_db``: the
    number of singular values above σ_1·10^(threshold_db/20) (§5.4.1 keeps those above −20 dB).
    """
    sv = np.asarray(singular_values, dtype=float)
    if sv.ndim != 1 or sv.size < 2 or sv[0] <= 0.0:
        raise OrderError(f"singular values {sv.shape}: need at least two and σ_1 > 0")
    cap = sv.size - 1 if max_order is None else min(max_order, sv.size - 1)
    if cap < 1:
        raise OrderError(f"max_order = {max_order}: must be >= 1")
    if threshold_db is not None:
        rho = int(np.sum(sv >= sv[0] * 10.0 ** (threshold_db / 20.0)))
        return max(1, min(rho, cap))
    tiny = np.finfo(float).tiny
    ratio = sv[:cap] / np.maximum(sv[1 : cap + 1], tiny)
    return int(np.argmax(ratio)) + 1


@dataclass(frozen=True)
class Realization:
    """A discrete realization x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k (eq. 5.1–5.2) at ``dt``."""

    A: Array
    B: Array
    C: Array
    D: Array
    dt: float
    order: int
    method: str
    singular_values: Array

    @property
    def ss(self) -> control.StateSpace:
        """The realization as a python-control discrete StateSpace."""
        return control.ss(self.A, self.B, self.C, self.D, self.dt)

    def frequency_response(self, f_hz: Array) -> NDArray[np.complex128]:
        """Ĥ(e^{jωdt}) at the frequencies f [Hz]: shape (nf, ny, nu)."""
        z = np.exp(1j * 2.0 * np.pi * np.asarray(f_hz, dtype=float) * self.dt)
        n = self.A.shape[0]
        out = np.empty((z.size, self.C.shape[0], self.B.shape[1]), dtype=complex)
        for k, zk in enumerate(z):
            out[k] = self.C @ np.linalg.solve(zk * np.eye(n) - self.A, self.B) + self.D
        return out


def realize(
    pulse_response: Array,
    *,
    pulse_length: int,
    dt: float,
    amplitude: float = 1.0,
    method: Method = "impulse",
    order: int | None = None,
    hankel_size: int | None = None,
    max_order: int | None = None,
    threshold_db: float | None = None,
) -> Realization:
    """Approximate realization (Kung, eq. 5.12–5.16) from an averaged pulse response.

    ``method='impulse'``: impulse reconstruction + Kung; ``'step'``: step reconstruction + Van
    Helmont's modified Hankel matrices. ``order`` fixes ρ; otherwise :func:`select_order` picks it.
    ``hankel_size`` r defaults to floor((N−1)/2) (the thesis' r = floor(N/2) less the one-sample
    shift H_A needs).
    """
    if dt <= 0.0:
        raise DataError("dt", dt, "must be > 0")
    if method == "impulse":
        seq = impulse_from_pulse(pulse_response, pulse_length=pulse_length, amplitude=amplitude)
        d = seq[0]
    elif method == "step":
        seq = step_from_pulse(pulse_response, pulse_length=pulse_length, amplitude=amplitude)
        d = seq[0]
    else:
        raise DataError("method", method, "must be 'impulse' or 'step'")
    r = (seq.shape[0] - 1) // 2 if hankel_size is None else hankel_size
    h_e, h_a, h_b, h_c = hankel_matrices(seq, method=method, size=r)
    u, sv, vt = np.linalg.svd(h_e, full_matrices=False)
    rho = select_order(sv, max_order=max_order, threshold_db=threshold_db) if order is None else order
    if not 1 <= rho <= sv.size or sv[rho - 1] <= 0.0:
        raise OrderError(f"order ρ = {rho}: must be in [1, {sv.size}] with σ_ρ > 0")
    s_inv = 1.0 / np.sqrt(sv[:rho])
    ur, vr = u[:, :rho], vt[:rho].T
    a = s_inv[:, None] * (ur.T @ h_a @ vr) * s_inv[None, :]
    b = s_inv[:, None] * (ur.T @ h_b)
    c = (h_c @ vr) * s_inv[None, :]
    return Realization(
        A=a, B=b, C=c, D=np.array(d), dt=dt, order=rho, method=method, singular_values=sv
    )


@dataclass(frozen=True)
class Mode:
    """A continuous-time mode of a discrete model: natural frequency f_n [Hz] and damping ζ [-]."""

    f_n_hz: float
    zeta: float


def modal_parameters(a: Array, dt: float) -> list[Mode]:
    """Modes of a discrete system matrix A: s = ln(z)/dt, f_n = |s|/2π, ζ = −Re(s)/|s|.

    One entry per real pole or complex-conjugate pair (upper half plane), ascending in f_n.
    """
    z = np.linalg.eigvals(np.asarray(a, dtype=float))
    s = np.log(z.astype(complex)) / dt
    modes = [
        Mode(f_n_hz=float(abs(si) / (2.0 * np.pi)), zeta=float(-si.real / abs(si)) if abs(si) > 0 else 1.0)
        for si in s
        if si.imag >= -1e-9
    ]
    return sorted(modes, key=lambda m: m.f_n_hz)
