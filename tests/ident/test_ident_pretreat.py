"""Pulse-data pre-treatment (§5.1): outliers, zero-phase low-pass, trend correction, averaging."""

from __future__ import annotations

import numpy as np
import pytest

from empact_control.ident.errors import DataError
from empact_control.ident.pretreat import (
    PretreatConfig,
    lowpass_zero_phase,
    pretreat,
    remove_outliers,
    remove_trend,
)

DT = 1e-3


def _clean(n: int = 400) -> np.ndarray:
    t = np.arange(n) * DT
    return np.exp(-25.0 * t) * np.sin(2 * np.pi * 8.0 * t)


def test_outlier_repetition_is_removed_and_others_kept() -> None:
    rng = np.random.default_rng(1)
    base = _clean()
    reps = base[None, :] + 0.01 * rng.standard_normal((20, base.size))
    reps[7] += 0.5  # completely out of range
    kept, mask = remove_outliers(reps, threshold=5.0)
    assert not mask[7]
    assert mask.sum() == 19
    assert kept.shape == (19, base.size)


def test_zero_phase_lowpass_adds_no_delay() -> None:
    t = np.arange(2000) * DT
    y = np.sin(2 * np.pi * 2.0 * t)
    noisy = y + 0.3 * np.sin(2 * np.pi * 200.0 * t)
    out = lowpass_zero_phase(noisy, dt=DT, cutoff_hz=25.0, order=8)
    mid = slice(300, 1700)
    # a 2 Hz sine passes with no phase shift (a causal 8th-order filter would lag it by ~ 30 ms)
    assert np.max(np.abs(out[mid] - y[mid])) < 5e-3
    with pytest.raises(DataError):
        lowpass_zero_phase(noisy, dt=DT, cutoff_hz=600.0)


def test_trend_correction_removes_linear_drift() -> None:
    base = _clean(600)
    k = np.arange(600)
    drifted = base + 0.02 + 1e-4 * k
    out = remove_trend(drifted, n_pre=0, tail_fraction=0.3)
    assert np.max(np.abs(out - base)) < 1e-3


def test_pretreat_averages_towards_the_clean_response() -> None:
    rng = np.random.default_rng(2)
    base = np.column_stack([_clean(), 0.5 * _clean()])
    reps = base[None] + 0.05 * rng.standard_normal((50, *base.shape))
    reps[3] += 3.0
    res = pretreat(reps, dt=DT, config=PretreatConfig(cutoff_hz=40.0, tail_fraction=0.2))
    assert res.mean.shape == base.shape
    assert not res.kept[3]
    assert np.max(np.abs(res.mean - base)) < 0.02  # raw noise 0.05 per sample


def test_config_validation_names_the_value() -> None:
    with pytest.raises(DataError, match="tail_fraction"):
        PretreatConfig(tail_fraction=1.5)
