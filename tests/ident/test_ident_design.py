"""Loop-shaping helpers and the H∞ S/KS designs of §6.1 (weights eq. 6.3–6.5) on a P_ω-shaped plant."""

from __future__ import annotations

import json
import math
from pathlib import Path

import control
import numpy as np
import pytest
import yaml

from empact_control.ident.design import (
    balanced_minimal,
    d2c_tustin,
    decentralized_hinf,
    export_controller,
    hankel_singular_values,
    lead_lag,
    loop_margins,
    lowpass2,
    mimo_hinf,
    notch,
    reduce_controller,
    reduction_note,
    reference_plant,
    wks,
    ws_ratio,
    ws_slip,
)
from empact_control.ident.errors import DataError, DesignError
from empact_control.ident.interaction import frequency_response

F = np.logspace(-2, 3, 400)


def _mag(sys: object, f: np.ndarray) -> np.ndarray:
    return np.abs(frequency_response(sys, f)[:, 0, 0])


def test_loop_shaping_blocks() -> None:
    n = notch(65.0, 0.05, 0.5)
    assert _mag(n, np.array([65.0]))[0] == pytest.approx(0.1, rel=1e-9)
    assert _mag(n, np.array([1.0, 2000.0])) == pytest.approx([1.0, 1.0], abs=0.01)
    ll = lead_lag(5.0, 50.0, gain=2.0)
    ph = np.angle(frequency_response(ll, np.array([math.sqrt(250.0)]))[0, 0, 0], deg=True)
    assert ph == pytest.approx(math.degrees(math.asin(9 / 11)), abs=0.01)  # max lead at √(f_z f_p)
    assert _mag(lowpass2(30.0), np.array([30.0]))[0] == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    s = control.tf("s")
    m = loop_margins(10.0 / (s * (s / 100 + 1)))
    wc = math.sqrt((-1 + math.sqrt(1 + 4 * 100 / 1e4)) / (2 / 1e4))  # ω²(1 + ω²/10⁴) = 100
    assert m["crossover_hz"] == pytest.approx(wc / (2 * np.pi), rel=1e-3)
    assert m["phase_margin_deg"] == pytest.approx(90 - math.degrees(math.atan(wc / 100)), abs=0.01)
    with pytest.raises(DataError):
        lead_lag(-1.0, 10.0)


def test_weights_follow_equations_6_3_to_6_5() -> None:
    f_bw = 10.0
    assert _mag(ws_ratio(f_bw), np.array([1e4]))[0] == pytest.approx(0.5, rel=1e-3)  # |S| ≤ 6 dB
    assert _mag(ws_ratio(f_bw), np.array([1e-5]))[0] == pytest.approx(0.5e6, rel=1e-3)
    dc3 = 0.5 * 3 * np.pi * f_bw / (2 * np.pi * f_bw / 1e3)
    assert _mag(ws_slip(f_bw), np.array([1e-6]))[0] == pytest.approx(dc3, rel=1e-3)
    w = wks(f_bw, -25.0)
    assert 20 * np.log10(_mag(w, np.array([1e-3]))[0]) == pytest.approx(-25.0, abs=1e-3)
    assert _mag(w, np.array([1e8]))[0] == pytest.approx(10 ** (-25 / 20) * (2e3 / 6) ** 2, rel=1e-3)


@pytest.fixture(scope="module")
def designs() -> tuple:
    p = reference_plant()
    d1, d3, g22 = decentralized_hinf(p, f_bw1_hz=10.0, f_bw3_hz=10.0)
    dm = mimo_hinf(p, f_bw1_hz=10.0, f_bw3_hz=10.0)
    return p, d1, d3, g22, dm


def test_hinf_designs_reach_gamma_near_one(designs: tuple) -> None:
    """Thesis: γ = 0.99 (K1), 0.95 (K3), 1.23 (MIMO); here 0.8 ≤ γ ≤ 1.3 on the P_ω-shaped plant."""
    p, d1, d3, g22, dm = designs
    for d in (d1, d3, dm):
        assert 0.8 <= d.gamma <= 1.3
    for plant, d in ((p[0, 0], d1), (g22, d3)):
        pf = frequency_response(plant, F)[:, 0, 0]
        kf = frequency_response(d.k, F)[:, 0, 0]
        sens = 1.0 / (1.0 + pf * kf)
        assert np.all(np.abs(frequency_response(d.ws, F)[:, 0, 0] * sens) <= d.gamma * 1.01)
        assert np.all(np.abs(frequency_response(d.wks, F)[:, 0, 0] * kf * sens) <= d.gamma * 1.01)
        cl = control.feedback(control.ss(plant) * d.k, 1)
        assert np.max(cl.poles().real) < 0.0
    clm = control.feedback(p * dm.k, np.eye(2))
    assert np.max(clm.poles().real) < 0.0
    m1 = loop_margins(d1.k * p[0, 0])
    assert m1["phase_margin_deg"] > 30.0
    assert m1["gain_margin_db"] > 6.0


def test_balanced_reduction_keeps_the_loop(designs: tuple) -> None:
    _p, _d1, d3, g22, _dm = designs
    k_red = reduce_controller(d3.k, 10)
    assert k_red.nstates == 10
    f = np.logspace(-1, 2, 100)
    gf = frequency_response(g22, f)[:, 0, 0]
    s_full = 1 / (1 + gf * frequency_response(d3.k, f)[:, 0, 0])
    s_red = 1 / (1 + gf * frequency_response(k_red, f)[:, 0, 0])
    assert np.max(np.abs(20 * np.log10(np.abs(s_red / s_full)))) < 0.5  # dB
    assert np.max(control.feedback(g22 * k_red, 1).poles().real) < 0.0


def _two_modes(eps: float) -> control.StateSpace:
    """1/(s + 1) + eps/(s + 2): Hankel singular values σ_1 σ_2 = eps/72, σ_1² + σ_2² = 1/4 + 2eps/9 + eps²/16.

    Realized in mixed coordinates x = T x_modal, so that the Gramians carry rounding errors as a loop
    interconnection's do (in modal coordinates they come out exact).
    """
    t = np.array([[1.0, 2.0], [-3.0, 1.0]])
    ti = np.linalg.inv(t)
    a = t @ np.diag([-1.0, -2.0]) @ ti
    return control.ss(a, t @ np.ones((2, 1)), np.array([[1.0, eps]]) @ ti, [[0.0]])


@pytest.mark.parametrize("eps", [1e-9, 1e-6])
def test_hankel_singular_values_resolve_a_weak_mode(eps: float) -> None:
    """σ_2/σ_1 ≈ eps/18 is near or below √ε_mach, where the eigenvalues of Wo·Wc are noise (python-control's
    ``hsvd`` gives 0 or NaN at 1e-9, 0.4 % off at 1e-6); the square-root method's error is about ε_mach·σ_1,
    so rel 1e-3 leaves it a margin of 10⁴ or more."""
    t = 0.25 + 2 * eps / 9 + eps**2 / 16
    p = eps / 72
    s1 = math.sqrt((t + math.sqrt(t * t - 4 * p * p)) / 2)
    hs = hankel_singular_values(_two_modes(eps))
    assert hs[0] == pytest.approx(s1, rel=1e-9)
    assert hs[1] == pytest.approx(p / s1, rel=1e-3)


def test_balanced_minimal_drops_states_below_the_relative_tolerance() -> None:
    """rtol 1e-8: σ_2/σ_1 ≈ 5.6e-11 is dropped, 5.6e-8 kept (each at least a factor 5 from the threshold)."""
    weak = balanced_minimal(_two_modes(1e-9))
    assert weak.nstates == 1
    f = np.array([0.01, 1.0, 100.0])
    assert _mag(weak, f) == pytest.approx(_mag(_two_modes(1e-9), f), rel=1e-8)
    assert balanced_minimal(_two_modes(1e-6)).nstates == 2
    with pytest.raises(DesignError, match="order-2"):
        hankel_singular_values(control.ss([[1.0, 0.0], [0.0, -2.0]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]]))


def test_reduction_to_the_controllers_own_order_or_above_keeps_it() -> None:
    """A controller of known order (3 states): ``order`` ≥ 3 returns it unchanged with a note, 2 truncates."""
    k = control.ss(control.tf([30.0, 300.0, 1000.0], [1.0, 12.0, 47.0, 60.0]))
    assert k.nstates == 3
    for order in (3, 6):
        kept = reduce_controller(k, order)
        assert kept.nstates == 3
        assert np.array_equal(kept.A, k.A)
        assert np.array_equal(kept.C, k.C)
        assert reduction_note("K3", k, order, kept) == f"K3 has 3 states: --reduce {order} keeps it unreduced"
    red = reduce_controller(k, 2)
    assert red.nstates == 2
    assert reduction_note("K3", k, 2, red) is None
    with pytest.raises(DataError, match="order = 0"):
        reduce_controller(k, 0)


def test_d2c_tustin_inverts_sample_system() -> None:
    sysc = control.ss(reference_plant()[1, 1])
    sysd = control.sample_system(sysc, 1e-3, method="tustin")
    back = d2c_tustin(np.asarray(sysd.A), np.asarray(sysd.B), np.asarray(sysd.C), np.asarray(sysd.D), 1e-3)
    f = np.logspace(-1, 2.5, 50)
    assert np.allclose(frequency_response(back, f), frequency_response(sysc, f), rtol=1e-6)


@pytest.mark.parametrize("suffix", [".npz", ".yaml"])
def test_export_round_trip(designs: tuple, tmp_path: Path, suffix: str) -> None:
    _p, d1, *_ = designs
    path = export_controller(d1.k, tmp_path / f"k1{suffix}", meta={"gamma": d1.gamma, "loop": "K1"})
    if suffix == ".npz":
        data = np.load(path)
        mats = {k: data[k] for k in ("A_d", "B_d", "C_d", "D_d")}
        meta = json.loads(str(data["meta"]))
    else:
        doc = yaml.safe_load(path.read_text())
        mats = {k: np.array(doc[k]) for k in ("A_d", "B_d", "C_d", "D_d")}
        meta = doc["meta"]
    assert meta["dt"] == 1e-3
    assert meta["loop"] == "K1"
    kd = control.ss(mats["A_d"], mats["B_d"], mats["C_d"], mats["D_d"], meta["dt"])
    f = np.array([0.5, 5.0, 20.0])
    assert np.allclose(frequency_response(kd, f), frequency_response(d1.k, f), rtol=0.02)
