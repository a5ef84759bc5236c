"""Pre-treatment of repeated pulse-response data, thesis §5.1.

"Measurements which are completely out of range with respect to other measurements are removed from the
data set. High frequent measurement noise is reduced by low pass filtering ... applied forward and
reverse, such that it causes no additional time delay. ... trend correction is applied to remove these
low-frequency disturbances." The responses are then averaged (typically over 50 repetitions).

Array convention: ``responses`` has shape ``(R, N)`` or ``(R, N, ny)`` — R repetitions, N samples at
``dt``, ny output channels. Sample 0 is the first sample of the record; ``n_pre`` samples before the
pulse start may be present (they then carry the baseline).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import signal

from empact_control.ident.errors import DataError

__all__ = [
    "PretreatConfig",
    "Pretreated",
    "average",
    "lowpass_zero_phase",
    "pretreat",
    "remove_outliers",
    "remove_trend",
]

Array = NDArray[np.float64]


def _as_3d(responses: Array, name: str = "responses") -> Array:
    r = np.asarray(responses, dtype=float)
    if r.ndim == 2:
        r = r[:, :, None]
    if r.ndim != 3:
        raise DataError(name, r.shape, "expected shape (R, N) or (R, N, ny)")
    if not np.all(np.isfinite(r)):
        raise DataError(name, "non-finite", "responses contain NaN or inf")
    return r


def remove_outliers(responses: Array, *, threshold: float = 5.0) -> tuple[Array, NDArray[np.bool_]]:
    """Drop repetitions that are completely out of range with respect to the others (§5.1).

    Robust statistic: per repetition the RMS distance d_i to the sample-wise median response (all
    channels, each channel scaled by its median RMS deviation); a repetition is an outlier when
    (d_i − median(d)) / (1.4826·MAD(d)) > ``threshold``. Returns (kept responses, kept mask).
    """
    if threshold <= 0.0:
        raise DataError("threshold", threshold, "must be > 0")
    r = _as_3d(responses)
    if r.shape[0] < 3:
        return np.asarray(responses, dtype=float), np.ones(r.shape[0], dtype=bool)
    med = np.median(r, axis=0)
    dev = r - med[None]
    scale = np.median(np.sqrt(np.mean(dev**2, axis=1)), axis=0)  # (ny,)
    scale = np.where(scale > 0.0, scale, 1.0)
    d = np.sqrt(np.mean((dev / scale[None, None, :]) ** 2, axis=(1, 2)))
    d_med = float(np.median(d))
    mad = 1.4826 * float(np.median(np.abs(d - d_med)))
    if mad <= 0.0:
        mad = max(1e-12, 1e-9 * d_med)
    keep = (d - d_med) / mad <= threshold
    out = np.asarray(responses, dtype=float)[keep]
    return out, keep


def lowpass_zero_phase(y: Array, *, dt: float, cutoff_hz: float = 25.0, order: int = 8) -> Array:
    """Zero-phase Butterworth low-pass along the time axis (axis −2 of (…, N, ny), axis −1 of (N,)).

    Forward–reverse filtering (scipy ``sosfiltfilt``, the second-order-section form of filtfilt) so no
    delay is added; §5.4.2 uses an 8th-order Butterworth at 25 Hz on the slip.
    """
    if dt <= 0.0:
        raise DataError("dt", dt, "must be > 0")
    nyq = 0.5 / dt
    if not 0.0 < cutoff_hz < nyq:
        raise DataError("cutoff_hz", cutoff_hz, f"must be in (0, {nyq:g}) Hz (Nyquist)")
    if order < 1:
        raise DataError("order", order, "must be >= 1")
    a = np.asarray(y, dtype=float)
    axis = -1 if a.ndim == 1 else -2
    sos = signal.butter(order, cutoff_hz, btype="low", fs=1.0 / dt, output="sos")
    padlen = min(3 * (2 * len(sos) + 1), a.shape[axis] - 1)
    return np.asarray(signal.sosfiltfilt(sos, a, axis=axis, padlen=padlen), dtype=float)


def remove_trend(y: Array, *, n_pre: int = 0, tail_fraction: float = 0.2) -> Array:
    """Trend correction: subtract a straight line a + b·k fitted on the pulse-free windows (§5.1).

    The windows are the ``n_pre`` samples before the pulse and the last ``tail_fraction`` of the
    record, where a stable (closed-loop) pulse response has died out; drift and offset there do not
    average out over repetitions and would cause low-frequency model errors. Works on (N,), (N, ny)
    and (R, N, ny) arrays (per repetition and channel).
    """
    if not 0.0 < tail_fraction < 1.0:
        raise DataError("tail_fraction", tail_fraction, "must be in (0, 1)")
    a = np.asarray(y, dtype=float)
    squeeze = a.ndim == 1
    a3 = a.reshape(1, -1, 1) if squeeze else (a[None] if a.ndim == 2 else a)
    n = a3.shape[1]
    n_tail = max(2, round(tail_fraction * n))
    if n_pre < 0 or n_pre + n_tail > n:
        raise DataError("n_pre", n_pre, f"with a tail of {n_tail} samples does not fit in {n} samples")
    idx = np.r_[np.arange(n_pre), np.arange(n - n_tail, n)].astype(int)
    k = np.arange(n, dtype=float)
    basis = np.column_stack([np.ones(idx.size), k[idx]])
    out = np.empty_like(a3)
    for i in range(a3.shape[0]):
        coef, *_ = np.linalg.lstsq(basis, a3[i, idx, :], rcond=None)
        out[i] = a3[i] - (coef[0][None, :] + k[:, None] * coef[1][None, :])
    if squeeze:
        return out.reshape(-1)
    return out[0] if a.ndim == 2 else out


def average(responses: Array) -> Array:
    """Average over the repetitions (axis 0): (R, N[, ny]) -> (N[, ny])."""
    r = np.asarray(responses, dtype=float)
    if r.ndim < 2 or r.shape[0] == 0:
        raise DataError("responses", r.shape, "need at least one repetition")
    return np.asarray(r.mean(axis=0), dtype=float)


@dataclass(frozen=True)
class PretreatConfig:
    """Settings of :func:`pretreat`; ``cutoff_hz=None`` skips filtering, ``tail_fraction=None`` skips trend."""

    outlier_threshold: float | None = 5.0
    cutoff_hz: float | None = 25.0
    filter_order: int = 8
    tail_fraction: float | None = 0.2
    n_pre: int = 0

    def __post_init__(self) -> None:
        if self.outlier_threshold is not None and self.outlier_threshold <= 0.0:
            raise DataError("outlier_threshold", self.outlier_threshold, "must be > 0")
        if self.cutoff_hz is not None and self.cutoff_hz <= 0.0:
            raise DataError("cutoff_hz", self.cutoff_hz, "must be > 0")
        if self.filter_order < 1:
            raise DataError("filter_order", self.filter_order, "must be >= 1")
        if self.tail_fraction is not None and not 0.0 < self.tail_fraction < 1.0:
            raise DataError("tail_fraction", self.tail_fraction, "must be in (0, 1)")
        if self.n_pre < 0:
            raise DataError("n_pre", self.n_pre, "must be >= 0")


@dataclass(frozen=True)
class Pretreated:
    """Result of :func:`pretreat`: the averaged response (N, ny) and which repetitions were kept."""

    mean: Array
    kept: NDArray[np.bool_]
    treated: Array


def pretreat(responses: Array, *, dt: float, config: PretreatConfig | None = None) -> Pretreated:
    """Outlier removal -> zero-phase low-pass -> trend correction -> average, as §5.1 describes."""
    cfg = config or PretreatConfig()
    r = _as_3d(responses)
    kept = np.ones(r.shape[0], dtype=bool)
    if cfg.outlier_threshold is not None:
        r, kept = remove_outliers(r, threshold=cfg.outlier_threshold)
    if cfg.cutoff_hz is not None:
        r = lowpass_zero_phase(r, dt=dt, cutoff_hz=cfg.cutoff_hz, order=cfg.filter_order)
    if cfg.tail_fraction is not None:
        r = remove_trend(r, n_pre=cfg.n_pre, tail_fraction=cfg.tail_fraction)
    return Pretreated(mean=average(r), kept=kept, treated=r)
