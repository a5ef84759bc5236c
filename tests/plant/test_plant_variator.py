"""The variator in one call (thesis §3.2): kernel vs reference, Shafai model (eq. 3.26–3.28), B.1, B.3."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from empact_plant import clamping as C
from empact_plant import variator as V
from empact_plant.geometry import dxs_dxp, positions_from_ratio, radii, secondary_from_primary
from empact_plant.params import load_params
from empact_plant.traction import curve_parameters, traction

P = load_params("rig-p2")
G, BELT, TP = P.geometry, P.belt, P.traction
VP = V.pack_variator_params(G, BELT, TP)


def _pos(r_g: float) -> tuple[float, float]:
    x_p, x_s = positions_from_ratio(G, r_g)
    return float(x_p), float(x_s)


def _radii(x_p: float, x_s: float) -> tuple[float, float]:
    R_p, R_s = radii(G, x_p, x_s)
    return float(R_p), float(R_s)


def _state(r_g: float, dxs: float, nu: float, omega_p: float = 150.0, xd_p: float = 0.0) -> V.VariatorState:
    x_p, x_s = _pos(r_g)
    R_p, R_s = _radii(x_p, x_s - dxs)
    omega_s = (1.0 - nu) * R_p * omega_p / R_s
    return V.variator_state_fast(G, BELT, TP, x_p, x_s - dxs, xd_p, omega_p, omega_s)


def test_parameter_vector_layout() -> None:
    assert VP.shape == (V.VP_N,)
    assert VP.dtype == np.float64


@pytest.mark.parametrize("r_g", [0.4, 0.8, 1.0, 1.5, 2.26])
@pytest.mark.parametrize(("nu", "omega_p", "xd_p"), [(0.01, 150.0, 0.0), (0.03, 300.0, 2e-3),
                                                     (-0.008, 150.0, -4e-3), (0.004, 40.0, 1e-3)])
def test_kernel_agrees_with_plain_python_reference(r_g: float, nu: float, omega_p: float, xd_p: float) -> None:
    x_p, x_s = _pos(r_g)
    x_s -= 2e-5
    R_p, R_s = _radii(x_p, x_s)
    omega_s = (1.0 - nu) * R_p * omega_p / R_s
    fast = V.variator_state_fast(G, BELT, TP, x_p, x_s, xd_p, omega_p, omega_s)
    ref = V.variator_state(G, BELT, TP, x_p, x_s, xd_p, omega_p, omega_s)
    assert fast.regime is ref.regime
    assert fast.flags == ref.flags
    for name in ("F_p", "F_p_static", "F_s", "T_p_i", "T_s_i", "T_loss_p", "T_loss_s", "nu", "mu", "dmu",
                 "r_g", "P_shafai"):
        assert getattr(fast, name) == pytest.approx(getattr(ref, name), rel=1e-6, abs=1e-6), name


@pytest.mark.parametrize("r_g", [0.5, 1.0, 2.0])
def test_torque_is_traction_times_transmitting_force_eq_3_24(r_g: float) -> None:
    s = _state(r_g, 2e-5, 0.006)
    x_p, x_s = _pos(r_g)
    _, R_s = _radii(x_p, x_s - 2e-5)
    F = s.F_s if r_g <= 1.0 else min(s.F_p_static, s.F_s)
    assert s.mu == pytest.approx(traction(TP, s.nu, s.r_g))
    assert s.T_s_i == pytest.approx(2 * s.mu * F * R_s / math.cos(G.beta), rel=1e-8)
    assert s.T_p_i == pytest.approx(s.r_g * s.T_s_i, rel=1e-12)
    # ... and the clamping state is the one at that torque (the algebraic loop is closed).
    cl = C.clamping_fast(G, BELT, x_p, x_s - 2e-5, s.T_p_i, 150.0)
    assert cl.F_s == pytest.approx(s.F_s, rel=1e-8)


@pytest.mark.parametrize(("r_g", "nu", "expected"), [(0.5, 0.01, C.Regime.UD), (0.5, -0.01, C.Regime.UR),
                                                     (2.0, 0.01, C.Regime.OD), (2.0, -0.01, C.Regime.OR)])
def test_regime_follows_the_power_flow(r_g: float, nu: float, expected: C.Regime) -> None:
    s = _state(r_g, 2e-5, nu)
    assert s.regime is expected
    assert s.T_p_i * nu > 0.0


def test_shafai_two_damping_constants_and_quadratic_power_eq_3_26_3_28() -> None:
    base = _state(1.0, 2e-5, 0.005, xd_p=0.0)
    for xd, b_s in ((2e-3, 2.0e6), (-2e-3, 1.5e6)):
        s = _state(1.0, 2e-5, 0.005, xd_p=xd)
        assert s.F_p - s.F_p_static == pytest.approx(b_s * xd)
        assert s.F_p_static == pytest.approx(base.F_p_static)
        assert s.P_shafai == pytest.approx(b_s * xd * xd)
    p1 = _state(1.0, 2e-5, 0.005, xd_p=1e-3).P_shafai
    p2 = _state(1.0, 2e-5, 0.005, xd_p=2e-3).P_shafai
    assert p2 == pytest.approx(4.0 * p1)   # quadratic in ẋ_p
    # eq. 3.28 is eq. 3.27 with ẋ_s = f(x_p) ẋ_p and F_p* = κ F_s.
    x_p, F_s, kappa, xd = 2e-3, 10e3, 1.1, 2e-3
    f = float(dxs_dxp(G, x_p))
    p327 = xd * (kappa * F_s + BELT.b_s_close * xd) - f * xd * F_s
    assert V.shafai_power(BELT, xd, kappa, f, F_s) == pytest.approx(p327)


@pytest.mark.parametrize("F_s", [10e3, 30e3])
@pytest.mark.parametrize("r_g", [0.4, 0.7, 1.0, 1.6, 2.26])
def test_traction_peak_is_reached_before_the_clamping_model_gross_slips(F_s: float, r_g: float) -> None:
    # Consistency of μ2 with traction.mu_max: at the top of the traction curve the active arcs still fit.
    mu_max, _, _ = curve_parameters(TP, r_g)
    R_p, _ = _radii(*_pos(r_g))
    T = 2 * float(mu_max) * F_s * R_p / math.cos(G.beta)
    x_p, x_s = C.positions_for(G, BELT, r_g, F_s, T, 150.0)
    res = C.clamping_fast(G, BELT, x_p, x_s, T, 150.0)
    assert not res.flags & (C.FLAG_GROSS_SLIP_DRIVING | C.FLAG_GROSS_SLIP_DRIVEN | C.FLAG_BUCKLING)


@pytest.mark.parametrize("r_g", [0.4, 0.7, 1.0, 1.6, 2.26])
def test_thrust_ratio_b1_in_the_ck2_range(r_g: float) -> None:
    mu_max, _, _ = curve_parameters(TP, r_g)
    R_p, _ = _radii(*_pos(r_g))
    for F_s in (5e3, 10e3, 30e3):
        for frac in (0.0, 0.5, 0.9):
            T = frac * 2 * float(mu_max) * F_s * R_p / math.cos(G.beta)
            assert 0.5 < V.thrust_ratio(G, BELT, r_g, F_s, T, 150.0) < 2.0


@pytest.mark.parametrize(("r_g", "T"), [(0.5, 40.0), (1.0, 60.0), (2.0, 100.0)])
def test_required_secondary_force_inverts_the_kernel(r_g: float, T: float) -> None:
    nu = 0.006
    F_s = V.required_secondary_force(G, BELT, TP, r_g, T, nu, 150.0)
    x_p, x_s = C.positions_for(G, BELT, r_g, F_s, T, 150.0)
    R_p, R_s = _radii(x_p, x_s)
    # Set ω_s so that the slip is ν at the actual radii, then the kernel must return T.
    out = np.empty(V.VO_N)
    V.variator_kernel(VP, x_p, x_s, 0.0, 150.0, (1.0 - nu) * R_p * 150.0 / R_s, out)
    # positions_for holds F_s at torque T; the kernel closes its own loop at the stretched radii, whose
    # R_p differs from the unstretched one used by the inverse by < 0.5 %.
    assert out[V.VO_T_P_I] == pytest.approx(T, rel=5e-3)
    assert out[V.VO_F_S] == pytest.approx(F_s, rel=2e-3)


def test_inverse_slip_response_b3() -> None:
    # Equal sheave travel (primary servo alone): towards OD the belt shortens in LOW and lengthens in OD.
    for r_g, sign in ((0.5, -1.0), (2.0, 1.0)):
        x_p, x_s = _pos(r_g)
        assert np.sign(V.equal_travel_elongation(G, x_p, x_s)) == sign
        before = _state(r_g, 2e-5, 0.005)
        out = np.empty(V.VO_N)
        dx = 2e-6
        R_p, R_s = _radii(x_p + dx, x_s - 2e-5 + dx)
        V.variator_kernel(VP, x_p + dx, x_s - 2e-5 + dx, 0.0, 150.0, 0.995 * R_p * 150.0 / R_s, out)
        assert np.sign(out[V.VO_F_S] - before.F_s) == sign
        # and Δ_x of eq. B.7 is what the unstretched path needs at the current radii
        assert V.inverse_response_offset(G, x_p, x_s) == pytest.approx(x_p - x_s, abs=1e-12)
        assert x_s == pytest.approx(secondary_from_primary(G, x_p), abs=1e-12)


@pytest.mark.parametrize(("omega_p", "omega_s"), [(0.0, 0.0), (0.0, 30.0), (1e-3, 0.0), (-50.0, -60.0)])
def test_standstill_and_reverse_are_finite(omega_p: float, omega_s: float) -> None:
    x_p, x_s = _pos(1.0)
    out = np.empty(V.VO_N)
    V.variator_kernel(VP, x_p, x_s - 2e-5, 0.0, omega_p, omega_s, out)
    assert np.all(np.isfinite(out))
    slip_speed = abs(out[V.VO_R_P] * omega_p - out[V.VO_R_S] * omega_s)
    assert abs(out[V.VO_NU]) == pytest.approx(slip_speed / max(abs(out[V.VO_R_P] * omega_p), TP.v_reg))


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.floats(-1.2e-2, 1.0e-2), st.floats(-1.2e-2, 1.2e-2), st.floats(-0.05, 0.05),
       st.floats(-800.0, 800.0), st.floats(-800.0, 800.0))
def test_kernel_never_produces_nan(x_p: float, x_s: float, xd_p: float, omega_p: float, omega_s: float) -> None:
    out = np.empty(V.VO_N)
    V.variator_kernel(VP, x_p, x_s, xd_p, omega_p, omega_s, out)
    assert np.all(np.isfinite(out))
    assert out[V.VO_F_S] >= 0.0
    assert out[V.VO_F_P_STATIC] >= 0.0


@pytest.mark.parametrize("hint", ["previous", "perturbed", "nan", "wrong_sign", "huge"])
@pytest.mark.parametrize("r_g", [0.5, 1.0, 2.0])
def test_warm_start_gives_the_cold_result(hint: str, r_g: float) -> None:
    x_p, x_s = _pos(r_g)
    x_s -= 2e-5
    R_p, R_s = _radii(x_p, x_s)
    omega_s = 0.99 * R_p * 150.0 / R_s
    cold = np.zeros(V.VO_N)
    V.variator_kernel(VP, x_p, x_s, 1e-3, 150.0, omega_s, cold)
    T, slope = cold[V.VO_T_P_I], cold[V.VO_LOOP_SLOPE]
    T_hint, slope_hint = {"previous": (T, slope), "perturbed": (1.05 * T, 0.8 * slope),
                          "nan": (math.nan, math.nan), "wrong_sign": (-T, slope), "huge": (1e6, 1e3)}[hint]
    warm = np.zeros(V.VO_N)
    V.variator_kernel_warm(VP, x_p, x_s, 1e-3, 150.0, omega_s, T_hint, slope_hint, warm)
    for i in (V.VO_T_P_I, V.VO_F_S, V.VO_F_P, V.VO_T_S_I, V.VO_Q0):
        assert warm[i] == pytest.approx(cold[i], rel=1e-7, abs=1e-5), i
