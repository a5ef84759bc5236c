"""The SPEC §9 rows of issue 4 on the whole shipped scenarios, with the issue's tolerances.

Every row is met. The figures in the docstrings were measured with `empact batch <name> --json` on the shipped
code; a row the simulated rig did not meet would be a strict xfail carrying its figures, so that a change meeting
it shows up as an XPASS to be promoted.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from empact_control.config import SLIP_TABLE_6_3, ControllerConfig
from empact_plant.params import load_params
from empact_plant.servo import servo_power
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
    """Issue ≤ 0.15 s (thesis < 0.1 s at r_g 0.5); measured 0.026 / 0.038 / 0.039 s at r_g 0.5 / 1 / 2."""
    for case, s in disturbance.items():
        assert _phase(s, "pulse-100")["time_below_3pct_s"] <= 0.15, case


@pytest.mark.slow
def test_minus_100_pulse_peak_at_most_10pct(disturbance: dict[str, dict[str, Any]]) -> None:
    """Issue ≤ 10 % (thesis ≈ 8 % at r_g 0.5, < 5 % at 1 and 2); measured 6.0 / 4.7 / 3.3 %."""
    for case, s in disturbance.items():
        assert _phase(s, "pulse-100")["slip_peak"] <= 0.10, case


@pytest.mark.slow
def test_minus_50_peaks_and_recovery_at_every_ratio(disturbance: dict[str, dict[str, Any]]) -> None:
    """The §9 row (issue: peaks 1–4 %, back within 0.5 % of ν_ref ≤ 0.5 s after the pulse and ≤ 0.2 s after
    the step; thesis ≈ 2.5 %). Measured at r_g 0.5 / 1 / 2: pulse 1.70 / 2.19 / 1.99 %, back after 0.176 /
    0.026 / 0.027 s; step 1.59 / 2.16 / 1.98 %, back after 0.022 / 0.025 / 0.062 s. At r_g 0.5 the rig's
    17 N·m holds K3's integrator and the safety floor clamps, the slip 0.37 % under its reference."""
    for case, s in disturbance.items():
        pulse, step = _phase(s, "pulse-50"), _phase(s, "step-50")
        assert 0.01 <= pulse["slip_peak"] <= 0.04, case
        assert 0.01 <= step["slip_peak"] <= 0.04, case
        assert pulse["time_back_0p5pct_s"] <= 0.5, case
        assert step["time_back_0p5pct_s"] <= 0.2, case


def _low_run(**change: Any) -> tuple[dict[str, Any], dict[str, float]]:
    """The first 2 s of the shipped disturbance scenario at r_g 0.5 (its −50 N·m pulse at 1 s), with
    ``source``/``controller`` entries changed: (the pulse's phase summary, the means over 0.5–1 s before it
    of the slip ν, its reference and T_ms)."""
    sc = load_scenario("disturbance")
    base = sc["cases"][0]
    assert base["name"] == "r_g-0.5"
    case = {**base, "duration_s": 2.0,
            "source": {**base["source"], **change.get("source", {})},
            "controller": {**(base.get("controller") or {}), **change.get("controller", {})}}
    log, src = run_case(P, case, seed=int(sc.get("seed") or 0), progress=False)
    before = slice(500, 1000)
    steady = {"nu": float(np.mean(log["/empact/ground_truth"]["nu"][before])),
              "nu_ref": float(np.mean(log["/empact/references"]["nu_ref"][before])),
              "T_ms": float(np.mean(log["/empact/measurement"]["T_ms"][before]))}
    return _phase(summarize(log, P, src.phases()), "pulse-50"), steady


FIXED_TABLE = {"slip_ref": SLIP_TABLE_6_3}
"""§6.3's fixed slip reference, as a rig-script ``source`` entry."""


@pytest.mark.slow
def test_the_fixed_1p8pct_reference_misses_the_row_at_r_g_0p5_either_way() -> None:
    """Why the scenario has the §7.2 reference (disturbance.yaml). On §6.3's fixed 1.8 %, with chapter 7's
    hold (the default) the safety floor keeps the slip at 0.46 %, far out of the band; without the hold
    (T_ice_hold 0) the rig's 17 N·m needs only T_ms ≈ 0.05 N·m (2.7 kN), half §7.2's 0.1 N·m minimum, and
    the −50 N·m pulse peaks beyond the row's 4 % (measured 6.2 %)."""
    pulse, steady = _low_run(source=FIXED_TABLE)
    assert steady["nu_ref"] - steady["nu"] > 0.01
    assert pulse["time_back_0p5pct_s"] == float("inf")
    pulse, steady = _low_run(source=FIXED_TABLE, controller={"T_ice_hold": 0.0})
    assert steady["nu"] == pytest.approx(0.018, abs=2e-4)
    assert steady["T_ms"] < 0.07
    assert pulse["slip_peak"] > 0.05


@pytest.mark.slow
def test_the_held_low_slip_is_within_the_band_with_a_30_nm_safety_margin_not_50() -> None:
    """Why ``safe_margin`` is 30 N·m, not 50 (the two values §1.3 quotes for conventional CVTs): at r_g 0.5
    the integrator is held and the floor sets the clamping, so the slip is not regulated to its reference;
    with 50 it sits more than 0.5 % under the §7.2 reference already before the pulse (measured 0.32 %
    against 0.87 %) and is never back within 0.5 % of it, though it rejects the pulse better (1.08 % peak);
    with 30 it sits at 0.45 % against 0.82 %, within the band."""
    pulse, steady = _low_run(controller={"safe_margin": 50.0})
    assert steady["nu_ref"] - steady["nu"] > 0.005
    assert pulse["time_back_0p5pct_s"] == float("inf")
    pulse, steady = _low_run()
    assert ControllerConfig().safe_margin == 30.0
    assert 0.0 < steady["nu_ref"] - steady["nu"] < 0.0045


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
    """§6.4.2: |e_θmp| < 2 rad (measured 0.80); servo power < 20 W stationary (measured 51.3 W with the two
    amplifiers' 2 × 25 W, i.e. 1.3 W in the servos) and ≤ 500 W while shifting (measured peak 349 W; 310 W on
    §6.3's fixed slip reference, whose higher slip needs less clamping)."""
    s = _scenario("shift-rig")["shift-rig"]
    assert s["max_abs_e_theta_mp_rad"] < 2.0
    assert AMPLIFIERS_W is not None
    assert s["P_servo_stationary_W"] - AMPLIFIERS_W < 20.0
    assert s["P_servo_peak_W"] <= 500.0


@pytest.mark.slow
def test_shift_rig_mass_feedforward_cuts_the_ratio_error() -> None:
    """K1's mass feedforward (``k1_accel_ff``, the servo's reflected inertia times θ̈_mp,ref) on the shift
    starts and stops of ``shift-rig``: measured max |e_θmp| 0.80 rad with it, 1.05 rad without (0.72 / 1.05
    with a 50 N·m ``safe_margin``, 0.71 / 1.00 on §6.3's fixed slip reference as well, 0.74 / 1.13 with K1's
    earlier 3 / 48 Hz lead too)."""
    peak = {}
    for j in (ControllerConfig().k1_accel_ff, 0.0):
        log, src, params = _run_with("shift-rig", k1_accel_ff=j)
        peak[j] = summarize(log, params, src.phases())["max_abs_e_theta_mp_rad"]
    assert peak[ControllerConfig().k1_accel_ff] < 0.85, peak
    assert peak[0.0] > 1.2 * peak[ControllerConfig().k1_accel_ff], peak  # measured 1.31


@pytest.mark.slow
def test_audi_first_up_shift_starts_from_the_low_stop_without_the_wound_up_push() -> None:
    """§7.4: |e_θmp| peaks ≈ 3 rad. The Audi cycle's first up-shift starts at 6.8 s from the LOW end stop,
    where K1's integrator has wound up ≈ −1.2 N·m into the stop. Over the first 9 s (measured, 2026-12-17 plant):
    max |e_θmp| 1.94 rad with ``k1_stop_release`` (the push fades out as the reference leaves the stop),
    4.35 rad without it (the integrator swings back through the push while the shift runs); 2.33 without
    ``k1_stop_push``. With a 50 N·m ``safe_margin`` 1.94 / 4.73 and 2.28 without the push limit; with K1's
    earlier 3 / 48 Hz lead as well 2.39 and 5.15 rad, before K1's mass feedforward 2.58 and 5.13 rad."""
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
    push (``k1_stop_push`` 0, no limit), and the launches from the stop stay below 10 % slip (measured: 34.2
    against 39.1 W, largest slip 6.0 against 6.3 %; 34.3 against 41.6 W with a 50 N·m ``safe_margin``)."""
    P_mp, slip = {}, {}
    for push in (ControllerConfig().k1_stop_push, 0.0):
        log, _, params = _run_with("ftp72", 200.0, k1_stop_push=push)
        m = log["/empact/measurement"]
        s = params.servo_p
        P_mp[push] = float(servo_power(m["T_mp"], m["omega_mp"], s.k, s.R, s.amp_loss).mean())
        moving = m["omega_p"] > 30.0
        slip[push] = float(np.abs(log["/empact/ground_truth"]["nu"])[moving].max())
    assert P_mp[ControllerConfig().k1_stop_push] < P_mp[0.0] - 3.0, P_mp
    assert slip[ControllerConfig().k1_stop_push] < 0.10, slip
