"""The SPEC §9 rows of issue 4 on the whole shipped scenarios, with the issue's tolerances.

Rows the simulated rig does not meet are strict xfails carrying the figures measured on 2026-12-17
(`empact batch <name> --json`), so a change that meets them shows up as an XPASS to be promoted.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from empact_control.config import ControllerConfig
from empact_plant.params import load_params
from empact_ws.batch import load_scenario, run_case, summarize

P = load_params("rig-p2")
AMPLIFIERS_W = 2 * P.servo_p.amp_loss if P.servo_p.amp_loss == P.servo_s.amp_loss else None


def _scenario(name: str) -> dict[str, dict[str, Any]]:
    sc = load_scenario(name)
    out = {}
    for case in sc["cases"]:
        log, src = run_case(P, case, seed=int(sc.get("seed") or 0), progress=False)
        out[case["name"]] = summarize(log, P, src.phases())
    return out


@pytest.fixture(scope="module")
def disturbance() -> dict[str, dict[str, Any]]:
    return _scenario("disturbance")


def _phase(summary: dict[str, Any], label: str) -> dict[str, Any]:
    return next(p for p in summary["phases"] if p["label"] == label)


@pytest.mark.slow
def test_minus_100_pulse_is_below_3pct_within_0p15_s(disturbance: dict[str, dict[str, Any]]) -> None:
    for case, s in disturbance.items():  # measured 0.022 / 0.042 / 0.041 s at r_g 0.5 / 1 / 2
        assert _phase(s, "pulse-100")["time_below_3pct_s"] <= 0.15, case


@pytest.mark.slow
def test_minus_100_pulse_peak_at_most_10pct_at_r_g_1_and_2(disturbance: dict[str, dict[str, Any]]) -> None:
    """Issue: ≤ 10 % (thesis < 5 % at r_g 1 and 2); measured 5.9 / 3.5 % (6.8 / 4.6 % with the earlier stiffness
    fit, a 21 Hz driveshaft)."""
    for case in ("r_g-1.0", "r_g-2.0"):
        assert _phase(disturbance[case], "pulse-100")["slip_peak"] <= 0.10, case


@pytest.mark.slow
def test_minus_100_pulse_peak_at_most_10pct_at_r_g_0p5(disturbance: dict[str, dict[str, Any]]) -> None:
    """Issue ≤ 10 % (thesis ≤ 8 %); measured 3.4 % (7.7 % with the earlier stiffness fit, a 21 Hz driveshaft).
    The rig's 17 N·m input holds K3's integrator there
    (|T_ICE| < 20 N·m, §7), so the conventional floor (|T_p| + 50 N·m at the traction peak) clamps until the
    pulse lifts T_ICE past 20 N·m, and K3 then integrates on from the floor (28.8 % when it dropped to its
    own lower output as the floor ramped away, 15.6 % with a 30 N·m margin)."""
    assert _phase(disturbance["r_g-0.5"], "pulse-100")["slip_peak"] <= 0.10


@pytest.mark.slow
def test_minus_50_peaks_within_1_to_4pct_at_r_g_0p5(disturbance: dict[str, dict[str, Any]]) -> None:
    """Measured pulse 1.3 %, step 1.9 %, below 3 % throughout the step. The step
    lifts |T_ICE| past 20 N·m, so K3 integrates the slip up to its 1.8 % reference from the floor's 0.3 %:
    back within 0.5 % of it after 0.295 s (issue ≤ 0.2 s; bounded at 0.5 s here). After the pulse the slip
    goes back to the 0.3 % the floor holds below the reference, so the pulse's "back within 0.5 % of ν_ref"
    is never reached (the strict xfail below)."""
    s = disturbance["r_g-0.5"]
    pulse, step = _phase(s, "pulse-50"), _phase(s, "step-50")
    assert 0.01 <= pulse["slip_peak"] <= 0.04
    assert 0.01 <= step["slip_peak"] <= 0.04
    assert step["time_back_0p5pct_s"] <= 0.5


@pytest.mark.slow
def test_minus_50_peaks_and_recovery_at_r_g_1_and_2(disturbance: dict[str, dict[str, Any]]) -> None:
    """The §9 row at r_g 1 and 2 (issue: peaks 1–4 %, back within 0.5 % of ν_ref ≤ 0.5 s after the pulse and
    ≤ 0.2 s after the step). Measured pulse 3.1 / 2.1 %, back after 0.15 / 0.14 s; step 3.1 / 2.1 %, back
    after 0.08 / 0.06 s (with the earlier stiffness fit, a 21 Hz driveshaft: 3.7 / 2.9 %, 0.17 / 0.15 s,
    3.6 / 3.0 %, 0.11 / 0.12 s)."""
    for case in ("r_g-1.0", "r_g-2.0"):
        s = disturbance[case]
        pulse, step = _phase(s, "pulse-50"), _phase(s, "step-50")
        assert 0.01 <= pulse["slip_peak"] <= 0.04, case
        assert 0.01 <= step["slip_peak"] <= 0.04, case
        assert pulse["time_back_0p5pct_s"] <= 0.5, case
        assert step["time_back_0p5pct_s"] <= 0.2, case


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured at r_g 0.5: back within 0.5 % of ν_ref never after the −50 N·m pulse "
                   "and 0.295 s after the step (issue: ≤ 0.5 / 0.2 s). The rig's 17 N·m input holds K3's integrator "
                   "(|T_ICE| < 20 N·m, §7) and the conventional safety floor (|T_p| + 50 N·m at the traction peak) "
                   "keeps the slip at 0.3 %, under the 1.8 % reference; the step lifts T_ICE past 20 N·m and K3 "
                   "then unclamps from the floor at its own pace. With the integrator running there (T_ice_hold 0, as "
                   "§6.3's switching during shifts only): pulse 6.2 %, step 6.2 %, −100 N·m 11.6 %, back after 0.35 / "
                   "0.37 s (6.0 %, 10.8 %, 0.33 s with K1's earlier 3 / 48 Hz lead; the 1.8 % reference is at 92 % of "
                   "LOW's traction peak); earlier, a base load that lets the "
                   "integrator run (T_S2 −60…−80 N·m) gave 7.7-8.5 % and the §7.2 torque-dependent reference left the "
                   "slip 0.54 % under its 0.85 % (pulse: never back)")
def test_minus_50_recovery_at_r_g_0p5(disturbance: dict[str, dict[str, Any]]) -> None:
    s = disturbance["r_g-0.5"]
    assert _phase(s, "pulse-50")["time_back_0p5pct_s"] <= 0.5
    assert _phase(s, "step-50")["time_back_0p5pct_s"] <= 0.2


@pytest.mark.slow
def test_shift_ratio_error_below_1_rad() -> None:
    """§6.4.1: |e_θmp| < 1 rad (measured 0.72 rad with the up-shift velocity feedforward, 1.09 without)."""
    s = _scenario("shift")["shift"]
    assert s["max_abs_e_theta_mp_rad"] < 1.0
    # no slip limit cycle while down-shifting: measured peak 1.8 % on the way down (3.8 % with the earlier
    # stiffness fit, 4.9 % with c_tc 1.5 before it, at
    # r_g 1.9, where K3 had unclamped to T_ms 0 and the guard caught the burst; 3.6 % without the guard);
    # 11.9 % (a 23 Hz burst) when the slip reference lay beyond the traction peak at r_g 1.03-1.9
    assert s["slip_peak"] < 0.05


def _run_with(name: str, duration_s: float | None = None, **controller: Any) -> tuple[Any, Any, Any]:
    """(log, source, plant parameters) of the shipped scenario's first case with these controller overrides."""
    sc = load_scenario(name)
    params = load_params(sc["config"])
    base = sc["cases"][0]
    case = {**base, "controller": {**(base.get("controller") or {}), **controller}}
    if duration_s is not None:
        case["duration_s"] = duration_s
    log, src = run_case(params, case, seed=int(sc.get("seed") or 0), progress=False)
    return log, src, params


@pytest.mark.slow
def test_shift_up_shift_feedforward_is_what_meets_the_ratio_row() -> None:
    """Without ``k1_velocity_ff_up`` (0 = the symmetric feedforward) the same run misses the row."""
    log, src, _ = _run_with("shift", k1_velocity_ff_up=0.0)
    # measured 1.09 (1.21 with K1's earlier 3 / 48 Hz lead, 1.43 before k1_accel_ff)
    assert summarize(log, P, src.phases())["max_abs_e_theta_mp_rad"] > 1.0


@pytest.mark.slow
def test_shift_rig_ratio_error_and_servo_power() -> None:
    """§6.4.2: |e_θmp| < 2 rad (measured 0.71); servo power < 20 W stationary (measured 51.8 W with the two
    amplifiers' 2 × 25 W, i.e. 1.8 W in the servos) and ≤ 500 W while shifting (measured peak 249 W)."""
    s = _scenario("shift-rig")["shift-rig"]
    assert s["max_abs_e_theta_mp_rad"] < 2.0
    assert AMPLIFIERS_W is not None
    assert s["P_servo_stationary_W"] - AMPLIFIERS_W < 20.0
    assert s["P_servo_peak_W"] <= 500.0


@pytest.mark.slow
def test_shift_rig_mass_feedforward_cuts_the_ratio_error() -> None:
    """K1's mass feedforward (``k1_accel_ff``, the servo's reflected inertia times θ̈_mp,ref) on the shift
    starts and stops of ``shift-rig``: measured max |e_θmp| 0.71 rad with it, 1.00 rad without (0.74 / 1.13
    with K1's earlier 3 / 48 Hz lead)."""
    peak = {}
    for j in (ControllerConfig().k1_accel_ff, 0.0):
        log, src, params = _run_with("shift-rig", k1_accel_ff=j)
        peak[j] = summarize(log, params, src.phases())["max_abs_e_theta_mp_rad"]
    assert peak[ControllerConfig().k1_accel_ff] < 0.85, peak
    assert peak[0.0] > 1.25 * peak[ControllerConfig().k1_accel_ff], peak


@pytest.mark.slow
def test_audi_first_up_shift_starts_from_the_low_stop_without_the_wound_up_push() -> None:
    """§7.4: |e_θmp| peaks ≈ 3 rad. The Audi cycle's first up-shift starts at 6.8 s from the LOW end stop,
    where K1's integrator has wound up ≈ −1.2 N·m into the stop. Over the first 9 s (measured, 2026-12-17 plant):
    max |e_θmp| 1.94 rad with ``k1_stop_release`` (the push fades out as the reference leaves the stop),
    4.73 rad without it (the integrator swings back through the push while the shift runs); without
    ``k1_stop_push`` 2.28 / 4.73, with K1's earlier 3 / 48 Hz lead 2.39 and 5.15 rad, before K1's mass
    feedforward 2.58 and 5.13 rad."""
    peak = {}
    default = ControllerConfig().k1_stop_release
    for release in (default, 0.0):
        log, _, _ = _run_with("audi-a3", 9.0, k1_stop_release=release)
        m, r = log["/empact/measurement"], log["/empact/references"]
        idx = np.searchsorted(r["stamp_ns"], m["stamp_ns"], side="right").clip(1, r["stamp_ns"].size) - 1
        peak[release] = float(np.max(np.abs(r["theta_mp_ref"][idx] - m["theta_mp"])))
    assert peak[default] < 3.0, peak
    assert peak[0.0] > 4.0, peak


@pytest.mark.slow
def test_push_into_the_low_stop_follows_the_torque_so_standstill_costs_less_copper() -> None:
    """FTP72's first 200 s (three standstills at the LOW stop with the engine idling): with K1's push into the
    parked stop held to ``k1_stop_push`` × |T_p,est| the primary servo's mean power is lower than with the whole
    push (``k1_stop_push`` 0, no limit), and the launches from the stop stay below 10 % slip (measured: 34.3
    against 41.6 W; largest slip 5.8 against 6.0 %)."""
    from empact_ws.batch import _servo_power

    P_mp, slip = {}, {}
    for push in (ControllerConfig().k1_stop_push, 0.0):
        log, _, params = _run_with("ftp72", 200.0, k1_stop_push=push)
        m = log["/empact/measurement"]
        P_mp[push] = float(_servo_power(params.servo_p, m["T_mp"], m["omega_mp"]).mean())
        moving = m["omega_p"] > 30.0
        slip[push] = float(np.abs(log["/empact/ground_truth"]["nu"])[moving].max())
    assert P_mp[ControllerConfig().k1_stop_push] < P_mp[0.0] - 3.0, P_mp
    assert slip[ControllerConfig().k1_stop_push] < 0.10, slip
