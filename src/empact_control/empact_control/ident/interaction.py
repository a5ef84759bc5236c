"""Interaction analysis of a 2×2 plant, thesis §5.5 (eq. 5.23–5.26) and the equivalent plants of §5.4.

All functions work on frequency-response arrays: a plant G of shape (nf, 2, 2) (complex), scalars of
shape (nf,). :func:`frequency_response` evaluates a python-control system (continuous or discrete) on a
frequency grid in Hz.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from empact_control.ident.errors import DataError

__all__ = [
    "complementary_sensitivity",
    "equivalent_plants",
    "frequency_response",
    "input_combination",
    "interaction_bound",
    "nyquist_encirclements",
    "nyquist_interaction_test",
    "relative_error_matrix",
    "rga",
    "rga_lambda11",
    "rijnsdorp_kappa",
    "spectral_radius",
]

CArray = NDArray[np.complex128]
Array = NDArray[np.float64]


def frequency_response(sys: Any, f_hz: Array) -> CArray:
    """G(jω) (continuous) or G(e^{jωT}) (discrete) of a python-control system: shape (nf, ny, nu)."""
    f = np.asarray(f_hz, dtype=float)
    dt = getattr(sys, "dt", 0)
    if dt:
        x = np.exp(1j * 2.0 * np.pi * f * float(dt))
    else:
        x = 1j * 2.0 * np.pi * f
    g = np.asarray(sys(x, squeeze=False), dtype=complex)
    return np.moveaxis(g.reshape(sys.noutputs, sys.ninputs, f.size), -1, 0)


def _check2(g: CArray) -> CArray:
    a = np.asarray(g, dtype=complex)
    if a.ndim != 3 or a.shape[1:] != (2, 2):
        raise DataError("G", a.shape, "expected a 2×2 frequency response of shape (nf, 2, 2)")
    return a


def rga(g: CArray) -> CArray:
    """Relative gain array Λ(G) = G × (G⁻¹)ᵀ (element-wise product) per frequency (§5.5)."""
    a = np.asarray(g, dtype=complex)
    return np.asarray(a * np.transpose(np.linalg.inv(a), (0, 2, 1)))


def rga_lambda11(g: CArray) -> CArray:
    """λ11 = 1 / (1 − g12 g21 / (g11 g22)), eq. 5.23."""
    return np.asarray(1.0 / (1.0 - rijnsdorp_kappa(g)))


def rijnsdorp_kappa(g: CArray) -> CArray:
    """Rijnsdorp interaction measure κ = g12 g21 / (g11 g22) (§5.5)."""
    a = _check2(g)
    return np.asarray(a[:, 0, 1] * a[:, 1, 0] / (a[:, 0, 0] * a[:, 1, 1]))


def relative_error_matrix(g: CArray) -> CArray:
    """E = (G − G̃) G̃⁻¹ with G̃ = diag(G), eq. 5.24."""
    a = np.asarray(g, dtype=complex)
    diag = np.zeros_like(a)
    idx = np.arange(a.shape[1])
    diag[:, idx, idx] = a[:, idx, idx]
    return np.asarray((a - diag) @ np.linalg.inv(diag))


def spectral_radius(m: CArray) -> Array:
    """ρ(M) = max |eig(M)| per frequency."""
    return np.asarray(np.max(np.abs(np.linalg.eigvals(np.asarray(m))), axis=-1), dtype=float)


def interaction_bound(g: CArray) -> Array:
    """Bound on the closed-loop gains |h̃_i| < ρ⁻¹(E) = |κ|^(−1/2), eq. 5.25."""
    return np.asarray(np.abs(rijnsdorp_kappa(g)) ** -0.5, dtype=float)


def complementary_sensitivity(g: CArray, k: CArray) -> CArray:
    """h̃ = g k (1 + g k)⁻¹ for scalar loops (§5.5)."""
    lk = np.asarray(g) * np.asarray(k)
    return np.asarray(lk / (1.0 + lk))


def nyquist_encirclements(curve: CArray, point: complex = -1.0) -> int:
    """Net clockwise encirclements N(point, g) of ``point`` by the Nyquist curve of g.

    ``curve`` is g on a fine positive-frequency grid from (near) 0 to the Nyquist or a high
    frequency where g has rolled off; the negative-frequency half is its complex conjugate, and the
    contour is closed. The curve must not pass through ``point``.
    """
    c = np.asarray(curve, dtype=complex).reshape(-1)
    full = np.concatenate([np.conj(c[::-1]), c]) - point
    if np.min(np.abs(full)) == 0.0:
        raise DataError("Nyquist curve", "passes through the point", f"point = {point}")
    ph = np.unwrap(np.angle(np.concatenate([full, full[:1]])))
    turns = (ph[-1] - ph[0]) / (2.0 * np.pi)
    return -round(turns)


def nyquist_interaction_test(h1: CArray, h2: CArray, kappa: CArray) -> int:
    """N(−1, −h̃1 h̃2 κ) of eq. 5.26 — zero means the 2×2 decentralized loop stays stable."""
    return nyquist_encirclements(-np.asarray(h1) * np.asarray(h2) * np.asarray(kappa), -1.0)


def equivalent_plants(g: CArray, k1: CArray, k2: CArray) -> tuple[CArray, CArray]:
    """Equivalent plants of sequential loop closing (§5.4.1):

    G11 = P11 − P12 K2 S22 P21 with S22 = (1 + P22 K2)⁻¹ and G22 = P22 − P21 K1 S11 P12 with
    S11 = (1 + P11 K1)⁻¹.
    """
    a = _check2(g)
    p11, p12, p21, p22 = a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1]
    k1a, k2a = np.asarray(k1), np.asarray(k2)
    s11 = 1.0 / (1.0 + p11 * k1a)
    s22 = 1.0 / (1.0 + p22 * k2a)
    return np.asarray(p11 - p12 * k2a * s22 * p21), np.asarray(p22 - p21 * k1a * s11 * p12)


def input_combination(g: CArray, c: float) -> CArray:
    """Plant for the combined inputs [u1 − c·u2, u2] → G·[[1, c], [0, 1]] (Figure 5.22).

    With the variator inputs [F_p,act, F_s,act] (closing forces) and c = 1 this is the
    [F_p,act − F_s,act, F_s,act] pairing of §5.5; c = the static force ratio κ = F_p/F_s of the
    operating point decouples the ratio input from the clamping input at r_g ≠ 1 as well.
    """
    t = np.array([[1.0, c], [0.0, 1.0]])
    return np.asarray(_check2(g) @ t)
