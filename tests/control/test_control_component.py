"""Estimator, feedforward, K3 bumpless switching and the ComponentController safe state."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from empact_control.component import ComponentController
from empact_control.config import ControllerConfig
from empact_control.estimator import Estimator
from empact_control.feedforward import ClampingFeedforward
from empact_msgs_py.layouts import MEASUREMENT
from empact_msgs_py.types import DiagnosticLevel, Measurement, References, ShiftMode
from empact_plant import geometry
from empact_plant.actuation import servos_from_positions
from empact_plant.params import load_params
from empact_plant.traction import required_clamping

P = load_params("rig-p2")
CFG = ControllerConfig()


def _meas(stamp_ns: int, *, theta_mp: float = 0.0, theta_ms: float = 0.0, omega_p: float = 200.0,
          omega_s: float = 200.0, omega_ms: float = 0.0) -> Measurement:
    return Measurement(stamp_ns=stamp_ns, **{**dict.fromkeys(MEASUREMENT.names, 0.0), "theta_mp": theta_mp,
                                             "theta_ms": theta_ms, "omega_ms": omega_ms, "omega_p": omega_p,
                                             "omega_s": omega_s, "omega_d": omega_p})


def _refs(stamp_ns: int, **kw: float) -> References:
    base = {"r_g_ref": 1.0, "x_p_dot_ref": 0.0, "theta_mp_ref": 0.0, "nu_ref": 0.008, "T_p_est": 50.0,
            "T_ice": 50.0}
    base.update(kw)
    return References(stamp_ns=stamp_ns, tc_locked=True, shift_mode=ShiftMode.NORMAL, **base)


@pytest.mark.parametrize("r_g", [0.5, 1.0, 2.0])
def test_estimator_inverts_the_plant_kinematics(r_g: float) -> None:
    est = Estimator(P)
    x_p, x_s = (float(v) for v in geometry.positions_from_ratio(P.geometry, r_g))
    th_mp, th_ms = servos_from_positions(P.actuation, x_p, x_s)  # the plant's convention
    e = est.estimate(th_mp, th_ms, 200.0, 200.0 * r_g * (1 - 0.01))
    assert e.r_g == pytest.approx(r_g, rel=1e-9)
    assert e.nu == pytest.approx(0.01, abs=1e-9)
    assert est.theta_mp_ref(r_g) == pytest.approx(th_mp, rel=1e-6, abs=1e-4)  # tabulated: < 5 nm of x_p


def test_omega_ms_reference_follows_the_unstretched_belt_path() -> None:
    est = Estimator(P)
    th_a, th_b = est.theta_mp_ref(0.8), est.theta_mp_ref(0.8 + 1e-4)
    x_a, xs_a = (float(v) for v in geometry.positions_from_ratio(P.geometry, 0.8))
    x_b, xs_b = (float(v) for v in geometry.positions_from_ratio(P.geometry, 0.8 + 1e-4))
    _, ms_a = servos_from_positions(P.actuation, x_a, xs_a)
    _, ms_b = servos_from_positions(P.actuation, x_b, xs_b)
    dt = 0.01
    x_dot = (x_b - x_a) / dt
    assert est.omega_ms_ref(0.5 * (th_a + th_b), x_dot) == pytest.approx((ms_b - ms_a) / dt, rel=1e-3)


def test_feedforward_matches_the_traction_inverse() -> None:
    ff = ClampingFeedforward(P, CFG)
    for r_g, nu in ((0.5, 0.018), (1.0, 0.008), (2.0, 0.008)):
        x_p, x_s = geometry.positions_from_ratio(P.geometry, r_g)
        R_p, _ = geometry.radii(P.geometry, x_p, x_s)
        F = required_clamping(P.traction, 80.0, nu, r_g, float(R_p), P.geometry.beta)
        assert ff.clamping_force(80.0, nu, r_g) == pytest.approx(F, rel=1e-3)
        assert ff(80.0, nu, r_g) == pytest.approx(max(F / P.actuation.r_s, CFG.T_ms_ff_min), rel=1e-3)
    assert ff(0.0, 0.008, 1.0) == CFG.T_ms_ff_min  # §7.2 floor


def _run_k3(cfg: ControllerConfig, refs_at: object, n: int, nu: float = 0.012) -> np.ndarray:
    c = ComponentController(P, cfg)
    c.reset()
    c.preset(0.0, 0.2)
    out = []
    for k in range(n):
        stamp = k * 1_000_000
        m = _meas(stamp, omega_s=200.0 * (1 - nu))
        _, _, u3 = c.update(m, refs_at(stamp))  # type: ignore[operator]
        out.append(u3.T)
    return np.asarray(out)


def test_k3_integrator_hold_and_off_are_bumpless() -> None:
    """Switching at t = 0.3 s (integrator hold) and at 0.6 s (K3 off at low ω_s is tested below)."""
    def refs(stamp: int) -> References:
        fast = 0.3e9 <= stamp < 0.6e9
        return _refs(stamp, x_p_dot_ref=-4e-3 if fast else 0.0)

    u = _run_k3(CFG, refs, 900)
    steps = np.abs(np.diff(u))
    # Bound: away from the switches the command moves by at most `typical`; at the switch instants
    # (0.3 s hold, 0.6 s release) by no more than twice that (no torque step), and never > 2 mN·m.
    typical = float(np.max(steps[50:290]))
    assert np.max(steps[295:305]) <= 2.0 * typical + 1e-12
    assert np.max(steps[595:605]) <= 2.0 * typical + 1e-12
    assert np.max(steps[10:]) < 2e-3
    # held: the integrator does not move between 0.31 and 0.59 s
    c = ComponentController(P, CFG)
    c.reset()
    c.preset(0.0, 0.2)
    for k in range(450):
        c.update(_meas(k * 1_000_000, omega_s=200.0 * (1 - 0.012)), refs(k * 1_000_000))
        if k == 320:
            held = c.k3.ctrl.x_i
    assert c.k3.ctrl.x_i == held


def test_k3_off_at_low_speed_fades_bumplessly() -> None:
    cfg = dataclasses.replace(CFG, fade_s=0.05)
    c = ComponentController(P, cfg)
    c.reset()
    c.preset(0.0, 0.2)
    u = []
    for k in range(600):
        w = 200.0 if k < 300 else 5.0  # ω_s drops below 10 rad/s at 0.3 s
        m = _meas(k * 1_000_000, omega_p=w / 0.99, omega_s=w * (1 - 0.0) if k >= 300 else 198.0 * 0.99)
        u.append(c.update(m, _refs(k * 1_000_000))[2].T)
    u_arr = np.asarray(u)
    safe = c.k3.feedforward.safe(c.k3.T_p_est, c.k3.r_g_ref)
    assert not c.k3.enabled
    # off: the conventional safety clamping (above the slip-controlled feedforward), reached at safe_rate
    assert safe > c.k3.ff
    assert u_arr[-1] == pytest.approx(safe)
    # the feedback part fades linearly over 50 ms while the floor rises at safe_rate: per-sample step
    # ≤ |u_on − floor| / 50 + safe_rate·dt
    jump = abs(u_arr[299] - min(u_arr[299], safe))
    assert np.max(np.abs(np.diff(u_arr[299:])))  <= jump / 50 + cfg.safe_rate * cfg.dt + 1e-9


def test_safety_clamping_is_the_conventional_strategy() -> None:
    """§1.3's conventional strategy: S = 1.3 × the force at the traction peak, or |T_p| + 30 N·m at low
    torque (the thesis quotes 30 or 50 N·m; the default's 30)."""
    ff = ClampingFeedforward(P, CFG)
    for r_g, nu_ref in ((0.5, 0.018), (1.0, 0.008), (2.0, 0.008)):  # §7.2 slip references
        nus = np.linspace(1e-3, 0.2, 2000)
        x_p, x_s = geometry.positions_from_ratio(P.geometry, r_g)
        R_p, _ = geometry.radii(P.geometry, x_p, x_s)
        mu_peak = max(float(ff.mu(float(n), r_g)) for n in nus)
        assert CFG.safe_margin == 30.0
        assert CFG.safe_factor == 1.3
        for T_p, T_design in ((200.0, 260.0), (40.0, 70.0), (0.0, 30.0), (-80.0, 110.0)):
            F = T_design * math.cos(P.geometry.beta) / (2.0 * mu_peak * float(R_p))
            expected = min(max(F / P.actuation.r_s, CFG.T_ms_ff_min), P.servo_s.T_max)
            assert ff.safe(T_p, r_g) == pytest.approx(expected, rel=2e-3)
        # more than the slip-controlled feedforward at the reference slip wherever it is not saturated
        assert ff.safe(60.0, r_g) > ff(60.0, nu_ref, r_g) or ff.safe(60.0, r_g) == P.servo_s.T_max


def _slip_run(T_ms0: float, n: int, k_switch: int, nu: tuple[float, float], T_ice: tuple[float, float]
              ) -> tuple[ComponentController, np.ndarray]:
    """K3's command over ``n`` 1 ms samples at r_g 1: slip ``nu[0]`` and |T_ICE| = T_p,est = ``T_ice[0]``
    before sample ``k_switch``, ``nu[1]`` and ``T_ice[1]`` from it on, starting from T_ms = ``T_ms0``."""
    c = ComponentController(P, CFG)
    c.reset()
    c.preset(0.0, T_ms0)
    u = []
    for k in range(n):
        j = int(k >= k_switch)
        refs = _refs(k * 1_000_000, T_ice=T_ice[j], T_p_est=T_ice[j])
        u.append(c.update(_meas(k * 1_000_000, omega_s=200.0 * (1 - nu[j])), refs)[2].T)
    return c, np.asarray(u)


def test_low_torque_integrator_hold_keeps_the_safety_floor_and_ramps_into_it() -> None:
    """|T_ICE| < 20 N·m holds K3's integrator: the clamping may not sink below the safety floor, and the
    floor is entered at safe_rate (no step)."""
    # 3 % slip > ν_ref asks for more clamping; at 0.3 s the torque drops and slip with it (0.1 %)
    c, u_arr = _slip_run(0.2, 900, 300, (0.03, 0.001), (80.0, 5.0))
    safe = c.k3.feedforward.safe(5.0, c.k3.r_g_ref)
    assert c.k3.enabled
    assert not c.k3.state.integrate
    assert np.all(u_arr[310:] >= min(u_arr[299], safe) - 1e-9)
    assert c.k3.floor == pytest.approx(safe)
    assert u_arr[-1] >= safe - 1e-9


def test_leaving_the_safety_floor_k3_goes_on_from_the_clamping_it_holds() -> None:
    """Below 20 N·m the floor holds the clamping above what K3 asks (the slip sits under its reference);
    when |T_ICE| rises past 20 N·m with the slip now above the reference, K3 integrates up from the
    clamping it holds instead of dropping towards its own lower output as the floor ramps away."""
    # under the 0.8 % reference while floored (15 N·m), above it once |T_ICE| = 25 N·m
    c, u_arr = _slip_run(0.05, 700, 500, (0.002, 0.012), (15.0, 25.0))
    held = u_arr[499]
    assert held == pytest.approx(c.k3.feedforward.safe(15.0, 1.0), rel=1e-6)  # on the floor
    assert c.k3.state.integrate
    # more slip than the reference: the clamping only rises from there (the floor alone would fall at
    # safe_rate, 2 mN·m per sample)
    assert np.all(u_arr[500:] >= held - 1e-9)
    assert u_arr[-1] > held


def test_k3_stays_on_while_the_belt_slips_grossly_at_a_stopped_secondary() -> None:
    """K3's low-speed switch-off looks at the variator, max(|ω_s|, r_g,ref |ω_p|): a secondary stopped
    under a turning primary is gross slip, which K3 clamps against; both pulleys slow: K3 off."""
    c = ComponentController(P, CFG)
    c.reset()
    c.preset(0.0, 0.2)
    for k in range(200):
        c.update(_meas(k * 1_000_000, omega_p=40.0, omega_s=2.0), _refs(k * 1_000_000))
    assert c.k3.enabled
    assert c.k3.u > 0.2  # |ν̂| ≈ 95 %: more clamping
    for k in range(200, 400):
        c.update(_meas(k * 1_000_000, omega_p=5.0, omega_s=4.9), _refs(k * 1_000_000))
    assert not c.k3.enabled
    assert c.k3.state.reason.startswith("off: variator speed")


def test_watchdog_puts_the_component_in_its_safe_state() -> None:
    c = ComponentController(P, CFG)
    c.reset()
    for k in range(20):
        c1, c2, c3 = c.update(_meas(k * 1_000_000), _refs(k * 1_000_000))
    # the same measurement answered 10 ms later: stale
    c1, c2, c3 = c.update(_meas(19 * 1_000_000), _refs(29 * 1_000_000), now_ns=29 * 1_000_000)
    assert c.watchdog.tripped
    assert c1.T == 0.0
    assert c2.T == 0.0
    assert pytest.approx(CFG.T_ms_safe) == c3.T
    # the nodes' wording and level (empact_control.watchdog.part_status): WARN "safe: <why>" on every part
    diag = c.diagnostics()
    assert [s.level for s in diag] == [DiagnosticLevel.WARN] * 3
    assert all(s.message.startswith("safe: stale measurement: ") for s in diag), [s.message for s in diag]
    # no measurement at all for 6 ms at a timer tick also trips
    c.reset()
    c.update(_meas(0), _refs(0))
    assert c.tick(5_000_000) is None
    safe = c.tick(6_000_001)
    assert safe is not None
    assert safe[:2] == (0.0, 0.0)
    assert safe[2] == pytest.approx(CFG.T_ms_safe)
    assert math.isfinite(c.snapshot()["k3"]["u"])


def test_k1_velocity_feedforward_is_asymmetric_and_continuous() -> None:
    """Up-shifts (ẋ_p,ref > 0) take ``k1_velocity_ff_up``, down-shifts ``k1_velocity_ff``; no step at 0."""
    from empact_control.controllers import RatioController

    k1 = RatioController(P, CFG)
    r_p = P.actuation.r_p

    def ff(v: float) -> float:
        k1.set_reference(_refs(0, x_p_dot_ref=v))
        return k1.ff

    assert ff(0.004) == pytest.approx(CFG.k1_velocity_ff_up * r_p * 0.004)
    assert ff(-0.002) == pytest.approx(CFG.k1_velocity_ff * r_p * -0.002)
    assert CFG.k1_velocity_ff_up > CFG.k1_velocity_ff
    assert abs(ff(1e-9)) < 1e-5
    assert abs(ff(-1e-9)) < 1e-5
    assert ff(0.0) == 0.0
    sym = RatioController(P, dataclasses.replace(CFG, k1_velocity_ff_up=0.0))
    sym.set_reference(_refs(0, x_p_dot_ref=0.004))
    assert sym.ff == pytest.approx(CFG.k1_velocity_ff * r_p * 0.004)
    with pytest.raises(Exception, match="k1_velocity_ff"):
        ControllerConfig(k1_velocity_ff_up=-1.0)
    # the feedforward is the whole output at zero error with an empty integrator
    k1.reset()
    k1.set_reference(_refs(0, x_p_dot_ref=0.004, theta_mp_ref=0.0))
    assert k1.update(0.0, _meas(0, theta_mp=0.0)) == pytest.approx(k1.ff, abs=1e-12)
