"""The §5.2 example: both reconstructions recover the system; Figure 5.4's split, over seeds."""

from __future__ import annotations

import numpy as np
import pytest

from empact_control.ident.example import run_ensemble, run_example


def test_both_reconstructions_recover_the_second_order_system() -> None:
    res = run_example(seed=0)
    for m in ("impulse", "step"):
        s = res.summaries[m]
        assert s.order == 2
        assert s.f_n_hz == pytest.approx(100.0 / (2 * np.pi), rel=0.01)
        assert s.zeta == pytest.approx(0.25, abs=0.01)
        assert s.dc_gain_db == pytest.approx(-20.0, abs=0.05)
        assert s.max_err_above_10hz < 1e-3


def test_figure_5_4_split_over_an_ensemble_of_seeds() -> None:
    """Noise σ = 2e-5, N = 300, ρ = 2, 30 seeds (median error curves and per-seed wins).

    Step reconstruction lower below 2 Hz (median curve ≥ 20 % lower, wins in ≥ 60 % of seeds), impulse
    reconstruction lower over 10–30 Hz (≥ 10 % lower, ≥ 60 % of seeds). Above ~100 Hz both errors
    are the shared D = P_0 estimate.
    """
    ens = run_ensemble(n_seeds=30).as_dict()
    assert ens["median_err_below_2hz_step"] < 0.8 * ens["median_err_below_2hz_impulse"]
    assert ens["median_err_10_30hz_impulse"] < 0.9 * ens["median_err_10_30hz_step"]
    assert ens["step_wins_below_2hz"] >= 0.6
    assert ens["impulse_wins_10_30hz"] >= 0.6


def test_gap_order_selection_degrades_the_impulse_realization_first() -> None:
    """Fig. 5.3: at higher noise the impulse singular values lose their gap, the step ones keep it."""
    res = run_example(seed=3, noise_std=1e-4, n_samples=600, order=None)
    assert res.summaries["step"].order == 2
    sv_i = res.realizations["impulse"].singular_values
    sv_s = res.realizations["step"].singular_values
    assert sv_s[1] / sv_s[2] > 5.0 * sv_i[1] / sv_i[2]
