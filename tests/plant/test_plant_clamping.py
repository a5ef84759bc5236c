"""Variator geometry (eq. 3.2–3.10, B.7) and the clamping-force model (§3.2.2, eq. 3.11–3.23)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from empact_plant import clamping as C
from empact_plant.geometry import (
    belt_elongation,
    belt_length,
    dxs_dxp,
    positions_from_ratio,
    radii,
    ratio,
    secondary_from_primary,
    sheave_offset,
    wrap_angles,
)
from empact_plant.params import load_params

P = load_params("rig-p2")
G, BELT = P.geometry, P.belt
RATIOS = (0.4, 0.7, 1.0, 1.6, 2.26)


def _at(r_g: float, dxs: float) -> tuple[float, float]:
    """Sheave positions at r_g with the secondary closed by dxs beyond the unstretched path."""
    x_p, x_s = positions_from_ratio(G, r_g)
    return float(x_p), float(x_s) - dxs


# ---------------------------------------------------------------------------------------- geometry

@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.floats(0.4, 2.26))
def test_positions_from_ratio_round_trip(r_g: float) -> None:
    x_p, x_s = positions_from_ratio(G, r_g)
    assert ratio(G, x_p, x_s) == pytest.approx(r_g, rel=1e-12)
    assert belt_elongation(G, x_p, x_s) == pytest.approx(0.0, abs=1e-12)   # ΔL = 0 on the static path
    assert secondary_from_primary(G, x_p) == pytest.approx(x_s, abs=1e-12)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.floats(-9e-3, 7e-3), st.floats(-7.5e-3, 8e-3))
def test_elongation_eq_3_10_equals_length_change(x_p: float, x_s: float) -> None:
    R_p, R_s = radii(G, x_p, x_s)
    assert belt_elongation(G, x_p, x_s) == pytest.approx(belt_length(G, R_p, R_s) - G.L0, abs=1e-12)


def test_wraps_sum_to_two_pi_and_lengths_are_conserved_along_the_path() -> None:
    r = np.linspace(0.4, 2.26, 50)
    x_p, x_s = positions_from_ratio(G, r)
    R_p, R_s = radii(G, x_p, x_s)
    phi_p, phi_s = wrap_angles(G, R_p, R_s)
    assert np.allclose(phi_p + phi_s, 2 * math.pi)
    assert np.allclose(belt_length(G, R_p, R_s), G.L0, atol=1e-12)


def test_dxs_dxp_is_the_derivative_of_the_static_path() -> None:
    for x_p in (-8e-3, -3e-3, 0.0, 4e-3, 6.5e-3):
        h = 1e-7
        num = (secondary_from_primary(G, x_p + h) - secondary_from_primary(G, x_p - h)) / (2 * h)
        assert dxs_dxp(G, x_p) == pytest.approx(num, rel=1e-6)


def test_sheave_offset_b7_matches_the_static_path_and_the_stated_signs() -> None:
    r = np.linspace(0.4, 2.26, 41)
    x_p, x_s = positions_from_ratio(G, r)
    R_p, R_s = radii(G, x_p, x_s)
    off = np.asarray(sheave_offset(G, R_p, R_s))
    assert np.allclose(off, x_p - x_s, atol=1e-12)
    # §B.3: LOW → MED Δ_x grows, MED → OD it shrinks.
    low, med, od = (np.searchsorted(r, v) for v in (0.4, 1.0, 2.26))
    assert off[med] - off[low] > 1e-4
    assert off[od] - off[med] < -1e-4


# ---------------------------------------------------------------------------------------- regimes

@pytest.mark.parametrize(("r_g", "T", "w", "expected"), [
    (0.5, 20.0, 150.0, C.Regime.UD), (0.5, -20.0, 150.0, C.Regime.UR),
    (2.0, 20.0, 150.0, C.Regime.OD), (2.0, -20.0, 150.0, C.Regime.OR),
    (1.0, 0.0, 150.0, C.Regime.UD), (0.5, -20.0, -150.0, C.Regime.UD), (2.0, 20.0, -150.0, C.Regime.OR),
])
def test_regime_sign_rules(r_g: float, T: float, w: float, expected: C.Regime) -> None:
    assert C.select_regime(r_g, T, w) is expected
    x_p, x_s = _at(r_g, 2e-5)
    assert C.clamping_fast(G, BELT, x_p, x_s, T, w).regime is expected


# ---------------------------------------------------------------------------------------- exact vs fast

CASES = [(r, dxs, T, w) for r in RATIOS for dxs in (8e-6, 4e-5) for T in (-60.0, 0.0, 4.0, 30.0, 150.0)
         for w in (60.0, 300.0)]


def test_fast_kernel_matches_exact_solver() -> None:
    worst = 0.0
    for r, dxs, T, w in CASES:
        x_p, x_s = _at(r, dxs)
        fast = C.clamping_fast(G, BELT, x_p, x_s, T, w)
        exact = C.clamping_exact(G, BELT, x_p, x_s, T, w)
        assert fast.regime is exact.regime
        assert fast.flags == exact.flags, (r, dxs, T, w)
        scale = max(exact.F_s, exact.F_p, 1.0)
        worst = max(worst, abs(fast.F_s - exact.F_s) / scale, abs(fast.F_p - exact.F_p) / scale)
        assert fast.phi1 == pytest.approx(exact.phi1, abs=1e-7)
        assert fast.phi2 == pytest.approx(exact.phi2, abs=1e-7)
        assert pytest.approx(exact.S0, rel=1e-8, abs=1e-6) == fast.S0
    assert worst < 1e-6   # both solve the same model; the budget of the brief is 1-2 %


def test_zero_torque_at_rest_is_the_uniform_string_hand_case() -> None:
    # T = 0, ω = 0: S = S_0 = EA ΔL / L everywhere, F = S_0 φ / (2 tan β) (eq. 3.11, 3.22–3.23).
    x_p, x_s = _at(0.7, 2e-5)
    R_p, R_s = radii(G, x_p, x_s)
    phi_p, phi_s = wrap_angles(G, R_p, R_s)
    L = float(belt_length(G, R_p, R_s))
    S0 = BELT.EA * (L - G.L0) / L
    res = C.clamping_fast(G, BELT, x_p, x_s, 0.0, 0.0)
    assert pytest.approx(S0, rel=1e-9) == res.S0
    assert res.F_p == pytest.approx(S0 * phi_p / (2 * G.tan_beta), rel=1e-9)
    assert res.F_s == pytest.approx(S0 * phi_s / (2 * G.tan_beta), rel=1e-9)
    assert res.kappa == pytest.approx(phi_p / phi_s, rel=1e-9)


def test_slack_belt_carries_no_clamping_force() -> None:
    x_p, x_s = _at(1.0, -1e-5)   # secondary opened: belt shorter than L_0
    res = C.clamping_fast(G, BELT, x_p, x_s, 10.0, 100.0)
    assert res.F_p == 0.0
    assert res.F_s == 0.0
    assert res.flags & C.FLAG_SLACK


def test_forces_continuous_through_the_band_torque() -> None:
    # Below the band torque the bands carry all torque (partial band slip); above it Q_0 > 0.
    x_p, x_s = _at(0.5, 2e-5)
    Ts = np.linspace(0.0, 25.0, 501)
    res = [C.clamping_fast(G, BELT, x_p, x_s, T, 150.0) for T in Ts]
    partial = np.array([bool(r.flags & C.FLAG_PARTIAL_BAND_SLIP) for r in res])
    assert partial[0]
    assert not partial[-1]
    F_s = np.array([r.F_s for r in res])
    assert np.max(np.abs(np.diff(F_s))) < 0.02 * F_s[0]


# ---------------------------------------------------------------------------------------- Figure 3.5

def test_active_arc_grows_to_full_wrap_with_compression_figure_3_5() -> None:
    # r_g = 1, ω_p = 250 rad/s as in Figure 3.5: φ1 rises with Q0/S0 until the whole wrap is active.
    x_p, x_s = _at(1.0, 2e-5)
    Ts = np.linspace(0.0, 200.0, 401)
    res = [C.clamping_fast(G, BELT, x_p, x_s, T, 250.0) for T in Ts]
    q = np.array([r.Q0 / r.S0 for r in res])
    phi1 = np.array([r.phi1 for r in res])
    active = q > 0.0
    assert np.all(np.diff(phi1[active]) >= -1e-12)
    assert phi1[active][0] < 0.1 * math.pi
    saturated = np.array([bool(r.flags & C.FLAG_GROSS_SLIP_DRIVING) for r in res])
    assert saturated[-1]
    phi_p, _ = wrap_angles(G, *radii(G, x_p, x_s))
    assert phi1[-1] == pytest.approx(phi_p, abs=1e-12)
    # Buckling is flagged exactly where Q0 > S0.
    buckling = np.array([r.buckling for r in res])
    assert buckling.any()
    assert np.array_equal(buckling, q > 1.0)


def test_active_arc_shrinks_with_tension_at_fixed_compression() -> None:
    # Figure 3.5: a large tension against a given compression gives a small active arc.
    phis = []
    for dxs in (1.5e-5, 2e-5, 3e-5, 5e-5):
        x_p, x_s = _at(1.0, dxs)
        R_p = float(radii(G, x_p, x_s)[0])
        ref = C.clamping_fast(G, BELT, x_p, x_s, 150.0, 250.0)   # full band slip: S_0, S_1 fixed by ΔL
        assert not ref.flags & C.FLAG_PARTIAL_BAND_SLIP
        T = (ref.S1 - ref.S0) * (R_p + BELT.dR) + 300.0 * R_p   # eq. 3.19 with Q_0 = 300 N
        res = C.clamping_fast(G, BELT, x_p, x_s, T, 250.0)
        assert pytest.approx(300.0, rel=1e-3) == res.Q0
        phis.append(res.phi1)
    assert all(b < a for a, b in itertools.pairwise(phis))


# ---------------------------------------------------------------------------------------- κ trends (B.1)

def _kappa(r_g: float, F_s: float, T: float) -> float:
    x_p, x_s = C.positions_for(G, BELT, r_g, F_s, T, 150.0)
    res = C.clamping_fast(G, BELT, x_p, x_s, T, 150.0)
    assert res.F_s == pytest.approx(F_s, rel=1e-6)
    return res.kappa


def test_kappa_rises_with_torque_in_underdrive() -> None:
    # Flat (κ = φ_p/φ_s) while the bands alone carry the torque, rising once the blocks push (Q_0 > 0).
    for r_g, T_max in ((0.5, 40.0), (0.7, 55.0), (1.0, 80.0)):
        Ts = np.linspace(0.0, T_max, 9)
        ks = np.array([_kappa(r_g, 10e3, T) for T in Ts])
        assert np.all(np.diff(ks) > -1e-9), (r_g, ks)
        assert ks[-1] > ks[0] + 0.1, (r_g, ks)
        assert np.all(np.diff(ks[-4:]) > 1e-3), (r_g, ks)


def test_kappa_rises_with_ratio_and_stays_in_the_ck2_range() -> None:
    # App. B.1: 0.5 < κ < 2 in the CK2 variator.
    for F_s in (5e3, 10e3, 30e3):
        ks = [_kappa(r, F_s, 0.3 * F_s * 2 * 0.085 * r * 0.05) for r in RATIOS]
        assert all(b > a for a, b in itertools.pairwise(ks)), ks
        assert all(0.5 < k < 2.0 for k in ks), ks


def test_axial_stiffness_signs_and_hand_estimate() -> None:
    x_p, x_s = _at(1.0, 2e-5)
    jac = C.axial_stiffness(G, BELT, x_p, x_s, 0.0, 0.0)
    assert jac[0, 0] > 0.0   # closing the primary stretches the belt
    assert jac[1, 1] < 0.0   # opening the secondary slackens it
    # Uniform string: ∂F_s/∂x_s ≈ −EA φ_s² / (4 tan²β L) at r_g = 1.
    hand = -BELT.EA * math.pi**2 / (4 * G.tan_beta**2 * G.L0)
    assert jac[1, 1] == pytest.approx(hand, rel=0.02)


@pytest.mark.parametrize("r_g", [0.5, 1.0, 2.0])
@pytest.mark.parametrize("T", [0.5, 8.0, 20.0, 60.0, -8.0, -40.0])
def test_torque_sensitivities_match_finite_differences(r_g: float, T: float) -> None:
    x_p, x_s = _at(r_g, 2e-5)
    cp = C.pack_clamping_params(G, BELT)
    out, up, dn = np.empty(C.CL_N), np.empty(C.CL_N), np.empty(C.CL_N)
    h = 1e-4
    C.clamping_kernel(cp, x_p, x_s, T, 150.0, out)
    C.clamping_kernel(cp, x_p, x_s, T + h, 150.0, up)
    C.clamping_kernel(cp, x_p, x_s, T - h, 150.0, dn)
    for i, d in ((C.CL_F_P, C.CL_DFP_DT), (C.CL_F_S, C.CL_DFS_DT)):
        assert out[d] == pytest.approx((up[i] - dn[i]) / (2 * h), rel=1e-5, abs=1e-3)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.floats(0.4, 2.26), st.floats(-5e-6, 6e-5), st.floats(-300.0, 300.0), st.floats(-500.0, 500.0))
def test_fast_kernel_matches_exact_solver_anywhere(r_g: float, dxs: float, T: float, w: float) -> None:
    x_p, x_s = _at(r_g, dxs)
    fast = C.clamping_fast(G, BELT, x_p, x_s, T, w)
    exact = C.clamping_exact(G, BELT, x_p, x_s, T, w)
    scale = max(exact.F_s, exact.F_p, 1.0)   # forces are continuous across the regime boundaries
    assert abs(fast.F_s - exact.F_s) <= 1e-6 * scale
    assert abs(fast.F_p - exact.F_p) <= 1e-6 * scale
