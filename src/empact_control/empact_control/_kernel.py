"""Numba kernel of one :class:`~empact_control.lti.DiscreteController` sample (issue 8: speed).

The state-space part of a sample, ``C x`` and ``A x + B e``, used to be two numpy products, each
about a microsecond of call overhead for a 2×2 or 3×3 matrix. The kernel does the same arithmetic on
scalars, *bit for bit*: numpy hands these products to OpenBLAS, whose kernels accumulate with fused
multiply-adds in a fixed order, and :func:`fma` (LLVM's ``llvm.fma.f64``, always fused, a libm call
where the CPU has no FMA) reproduces that order exactly:

* ``C @ x`` (``ddot``): ``fma(c2, x2, fma(c1, x1, c0 x0))`` (n = 3), ``fma(c1, x1, c0 x0)`` (n = 2);
* ``A @ x`` (``dgemv``, row-major A), row i: ``fma(a_i2, x2, fma(a_i0, x0, a_i1 x1))`` (n = 3),
  ``fma(a_i0, x0, a_i1 x1)`` (n = 2).

Only orders 2 and 3 (those of K1, K2, K3) take the kernel; any other order keeps the numpy path. The
orders were identified against numpy on random and on the controllers' own matrices, and the batch
RunLogs of the shipped scenarios are bit-identical to the numpy path's.

Packed layouts (float64 arrays):

* parameters ``p``: ``[n, D, k_i, T_w, A (row-major, 9 slots), B (3), C (3)]``;
* state ``s``: ``[x_0, x_1, x_2, x_i, last_unsaturated, saturated]``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

__all__ = [
    "P_A",
    "P_B",
    "P_C",
    "P_D",
    "P_KI",
    "P_LEN",
    "P_N",
    "P_TW",
    "S_LAST",
    "S_LEN",
    "S_SAT",
    "S_XI",
    "fma",
    "lti_step",
    "pack",
]

P_N, P_D, P_KI, P_TW, P_A, P_B, P_C, P_LEN = 0, 1, 2, 3, 4, 13, 16, 19
S_XI, S_LAST, S_SAT, S_LEN = 3, 4, 5, 6


@intrinsic
def _fma_intrinsic(typingctx, a, b, c):  # type: ignore[no-untyped-def]
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        dbl = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [dbl], ir.FunctionType(dbl, [dbl, dbl, dbl]))
        return builder.call(fn, args)

    return sig, codegen


_fused: Callable[[float, float, float], float] = _fma_intrinsic  # type: ignore[assignment]
"""The intrinsic, typed as what it computes (numba resolves this global to the intrinsic)."""


@njit(cache=True)
def fma(a: float, b: float, c: float) -> float:
    """a·b + c with one rounding (IEEE fusedMultiplyAdd)."""
    return _fused(a, b, c)


def pack(A: npt.NDArray[np.float64], B: npt.NDArray[np.float64], C: npt.NDArray[np.float64], D: float,
         k_i: float, T_w: float) -> npt.NDArray[np.float64]:
    """The parameter vector ``p`` of :func:`lti_step` (A n×n, B and C of length n, n ≤ 3)."""
    n = A.shape[0]
    p = np.zeros(P_LEN)
    p[P_N], p[P_D], p[P_KI], p[P_TW] = n, D, k_i, T_w
    for i in range(n):
        for j in range(n):
            p[P_A + 3 * i + j] = A[i, j]
        p[P_B + i] = B[i]
        p[P_C + i] = C[i]
    return p


@njit(cache=True)
def lti_step(p: npt.NDArray[np.float64], s: npt.NDArray[np.float64], e: float, gain: float, integrate: bool,
             u_min: float, u_max: float, offset: float) -> float:
    """One sample of ``DiscreteController.step`` on the packed state ``s`` (advanced in place)."""
    D, k_i, T_w = p[P_D], p[P_KI], p[P_TW]
    x0, x1, x2 = s[0], s[1], s[2]
    if p[P_N] == 3.0:
        cx = _fused(p[P_C + 2], x2, _fused(p[P_C + 1], x1, p[P_C] * x0))
    else:
        cx = _fused(p[P_C + 1], x1, p[P_C] * x0)
    u_r = gain * (cx + D * e)
    u_i = s[S_XI] + gain * k_i * T_w / 2.0 * e
    u = offset + u_r + u_i
    s[S_LAST] = u
    # min(max(u, u_min), u_max) with Python's semantics (the first argument wins unless the other is
    # strictly beyond it)
    u_sat = u_min if u_min > u else u
    u_sat = u_max if u_max < u_sat else u_sat
    s[S_SAT] = 1.0 if u_sat != u else 0.0
    drive = gain * k_i * e
    winding = (u > u_max and drive > 0.0) or (u < u_min and drive < 0.0)
    if p[P_N] == 3.0:
        a = P_A
        y0 = _fused(p[a + 2], x2, _fused(p[a], x0, p[a + 1] * x1))
        y1 = _fused(p[a + 5], x2, _fused(p[a + 3], x0, p[a + 4] * x1))
        y2 = _fused(p[a + 8], x2, _fused(p[a + 6], x0, p[a + 7] * x1))
        s[0] = y0 + p[P_B] * e
        s[1] = y1 + p[P_B + 1] * e
        s[2] = y2 + p[P_B + 2] * e
    else:
        a = P_A
        y0 = _fused(p[a], x0, p[a + 1] * x1)
        y1 = _fused(p[a + 3], x0, p[a + 4] * x1)
        s[0] = y0 + p[P_B] * e
        s[1] = y1 + p[P_B + 1] * e
    if integrate and not winding:
        s[S_XI] += gain * k_i * T_w * e
    return u_sat
