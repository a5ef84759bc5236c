"""K3's slip guard (``slip_guard_*``), the switching order at low torque, and a settled rig-script start."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from empact_control.component import ComponentController
from empact_control.config import ControllerConfig
from empact_control.errors import ConfigError
from empact_control.switching import SlipSwitch, unregulated
from empact_msgs_py.layouts import MEASUREMENT
from empact_msgs_py.types import Measurement, References, ShiftMode
from empact_plant.params import load_params
from empact_ws.run.batch import run_case
from empact_ws.scenario import load_scenario

P = load_params("rig-p2")
CFG = ControllerConfig()
OFF = dataclasses.replace(CFG, slip_guard_gain=0.0, slip_guard_integral=0.0)


def _meas(k: int, nu: float, omega_p: float) -> Measurement:
    # θ_mp = θ_ms = 0 reconstructs r̂_g = 1, so ω_s = ω_p (1 − ν) is slip ν
    return Measurement(stamp_ns=k * 1_000_000, **{**dict.fromkeys(MEASUREMENT.names, 0.0), "omega_p": omega_p,
                                                   "omega_s": omega_p * (1.0 - nu), "omega_d": omega_p})


def _refs(k: int, x_p_dot_ref: float = 0.0) -> References:
    return References(stamp_ns=k * 1_000_000, r_g_ref=1.0, x_p_dot_ref=x_p_dot_ref, theta_mp_ref=0.0, nu_ref=0.008,
                      T_p_est=50.0, T_ice=50.0, tc_locked=True, shift_mode=ShiftMode.NORMAL)


def _k3(cfg: ControllerConfig, nus: list[float], *, omega_p: float = 200.0,
        x_p_dot_ref: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """K3's command and integrator state over one slip value per 1 ms sample, from T_ms = 0.2 N·m."""
    c = ComponentController(P, cfg)
    c.reset()
    c.preset(0.0, 0.2)
    u, x_i = [], []
    for k, nu in enumerate(nus):
        u.append(c.update(_meas(k, nu, omega_p), _refs(k, x_p_dot_ref))[2].T)
        x_i.append(c.k3.ctrl.x_i)
    return np.asarray(u), np.asarray(x_i)


def test_guard_is_silent_within_its_band() -> None:
    """Within ν_ref + band (0.8 + 0.4 %) K3 is the linear K3, bit for bit (so the loop figures hold)."""
    nus = list(0.008 + 0.0035 * np.sin(np.arange(400) * 0.05))
    u_on, x_on = _k3(CFG, nus)
    u_off, x_off = _k3(OFF, nus)
    assert np.array_equal(u_on, u_off)
    assert np.array_equal(x_on, x_off)


def test_guard_adds_its_proportional_term_and_charges_the_integrator_above_the_band() -> None:
    nus = [0.008] * 100 + [0.017] * 5  # 0.9 % above the reference, 0.5 % above the band
    u_on, x_on = _k3(CFG, nus)
    u_off, x_off = _k3(OFF, nus)
    assert np.array_equal(u_on[:100], u_off[:100])
    excess = 0.017 - 0.008 - CFG.slip_guard_band
    charge = CFG.slip_guard_integral * excess * CFG.dt
    # first sample above the band: the linear K3's output + the proportional term + one sample's charge
    assert u_on[100] - u_off[100] == pytest.approx(CFG.slip_guard_gain * excess + charge, rel=1e-9)
    assert x_on[100] - x_off[100] == pytest.approx(charge, rel=1e-9)
    # the charge accumulates in the integrator: what the guard raised is kept
    assert x_on[104] - x_off[104] == pytest.approx(5 * charge, rel=0.05)
    assert np.all(u_on <= P.servo_s.T_max + 1e-12)


def test_guard_is_off_at_low_primary_speed() -> None:
    """Below ``slip_guard_min_omega_p`` the Hall-based ν̂ is coarse and the slip dynamics fast: no guard."""
    nus = [0.008] * 50 + [0.05] * 50
    u_on, _ = _k3(CFG, nus, omega_p=100.0)
    u_off, _ = _k3(OFF, nus, omega_p=100.0)
    assert np.array_equal(u_on, u_off)


def test_guard_does_not_charge_the_integrator_while_shifting() -> None:
    """While the ratio moves (|ẋ_p,ref| > ``slip_guard_shift_rate``) only the proportional term acts."""
    nus = [0.008] * 50 + [0.03] * 20
    u_on, x_on = _k3(CFG, nus, x_p_dot_ref=1e-3)
    u_off, x_off = _k3(OFF, nus, x_p_dot_ref=1e-3)
    assert np.allclose(x_on, x_off, rtol=0.0, atol=1e-12)
    assert np.all(u_on[50:] > u_off[50:])


@pytest.mark.parametrize("name", ["slip_guard_band", "slip_guard_gain", "slip_guard_integral",
                                  "slip_guard_shift_rate", "slip_guard_min_omega_p", "k3_speed_scale_omega_p"])
def test_guard_parameters_must_not_be_negative(name: str) -> None:
    with pytest.raises(ConfigError, match=name):
        ControllerConfig.from_mapping({name: -1.0})


def test_low_torque_holds_with_the_safety_floor_even_while_down_shifting_fast() -> None:
    """|T_ICE| < 20 N·m and ẋ_p,ref < −2 mm/s both hold the integrator; the low torque is the reason, so the
    conventional safety floor applies (``safe_factor``, thesis §1.3)."""
    sw = SlipSwitch(CFG)
    mode = sw.mode(-4e-3, 10.0, 10.0, 100.0)
    assert mode[0]
    assert not mode[1]
    assert unregulated(mode)
    assert sw.state_of(mode).reason.startswith("integrator held: |T_ICE|")
    fast = sw.mode(-4e-3, 50.0, 50.0, 100.0)
    assert fast[0]
    assert not fast[1]
    assert not unregulated(fast)


@pytest.mark.parametrize("r_g", [0.5, 2.0])
def test_a_rig_script_starts_settled(r_g: float) -> None:
    """The source starts θ_mp,ref at the sheave position the servo holds: no ratio error and no drift of the
    ratio before the first scripted event."""
    case = copy.deepcopy(next(c for c in load_scenario("switching")["cases"] if c["name"] == "integrator"))
    case["duration_s"] = 0.9
    case["initial"]["r_g"] = r_g
    log, _ = run_case(P, case, progress=False)
    refs, meas, gt = log["/empact/references"], log["/empact/measurement"], log["/empact/ground_truth"]
    e = refs["theta_mp_ref"] - meas["theta_mp"]
    assert np.max(np.abs(e)) < 0.05  # not 0: at LOW K1 still settles the worm
    assert abs(gt["r_g"][-1] - r_g) < 1e-3 * r_g


def _k3_torque_step(cfg: ControllerConfig, n: int, k_on: int, nu: float) -> tuple[ComponentController, np.ndarray]:
    """K3's integrator over ``n`` samples at slip ``nu``: |T_ICE| 15 N·m (held, floored) before ``k_on``,
    25 N·m (integrating) from it on."""
    c = ComponentController(P, cfg)
    c.reset()
    c.preset(0.0, 0.05)
    x_i = []
    for k in range(n):
        T = 15.0 if k < k_on else 25.0
        refs = References(stamp_ns=k * 1_000_000, r_g_ref=1.0, x_p_dot_ref=0.0, theta_mp_ref=0.0, nu_ref=0.008,
                          T_p_est=T, T_ice=T, tc_locked=True, shift_mode=ShiftMode.NORMAL)
        c.update(_meas(k, nu, 200.0), refs)
        x_i.append(c.k3.ctrl.x_i)
    return c, np.asarray(x_i)


def test_leaving_the_floor_does_not_turn_the_guard_term_into_integrator_charge() -> None:
    """K3 goes on from the clamping the floor held, without the guard's proportional term of that sample
    (a review found the integrator jump 0.08 → 0.47 N·m in one sample when it was counted)."""
    nu = 0.02  # 0.8 % above the band, held by |T_ICE| < 20 N·m, then integrating
    _, x_on = _k3_torque_step(CFG, 400, 300, nu)
    _, x_off = _k3_torque_step(OFF, 400, 300, nu)
    assert np.array_equal(x_on[:300], x_off[:300])  # held: no charge
    one_sample = CFG.slip_guard_integral * (nu - 0.008 - CFG.slip_guard_band) * CFG.dt
    assert abs(x_on[300] - x_off[300]) <= one_sample + 1e-12


def test_safe_state_clears_the_guard_and_a_guard_at_the_limit_is_saturation() -> None:
    c = ComponentController(P, CFG)
    c.reset()
    c.preset(0.0, 0.2)
    rows = []
    for k in range(20):
        c.update(_meas(k, 0.2, 200.0), _refs(k))  # 20 % slip: the guard drives the servo to its limit
        rows.append((c.k3.guard, c.k3.u, c.k3.ctrl.saturated))
    at_limit = [r for r in rows if r[1] >= P.servo_s.T_max]
    assert any(g > 0.0 for g, _, _ in at_limit)  # the guard put it there
    assert all(sat for _, _, sat in at_limit)
    c.k3.safe(0.02)
    assert c.k3.snapshot()["T_ms_guard"] == 0.0


def test_k3_gain_is_scaled_by_the_primary_speed_below_its_corner() -> None:
    """g_K3 × min(1, |ω_p| / ``k3_speed_scale_omega_p``): at 75 rad/s half the gain of 150 and above."""
    gains = {}
    for omega_p in (300.0, 150.0, 75.0):
        c = ComponentController(P, CFG)
        c.reset()
        c.preset(0.0, 0.2)
        c.update(_meas(0, 0.008, omega_p), _refs(0))
        gains[omega_p] = c.k3.gain
    assert gains[300.0] == gains[150.0]
    assert gains[75.0] == pytest.approx(0.5 * gains[150.0], rel=1e-12)
    c = ComponentController(P, dataclasses.replace(CFG, k3_speed_scale_omega_p=0.0))
    c.reset()
    c.preset(0.0, 0.2)
    c.update(_meas(0, 0.008, 75.0), _refs(0))
    assert c.k3.gain == gains[150.0]
