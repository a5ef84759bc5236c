"""A faulty secondary command must not unclamp the belt (issue 20 item 6): the torque-carrying floor, K2 filling
in for K3, the slip error (ERROR) and its recovery, on the batch core loop with a command overridden for 0.5 s.

The harness runs the ``disturbance`` scenario's loop (source, K1 → K2 → K3, plant, as
:func:`empact_ws.run.batch.run_case` does) and replaces a command on its way to the plant: K3's as the plant sums
it and K2 reads it (the fault campaign put it on ``/empact/slip_controller/command``), or K2's. The fault lies in
the −50 N·m load step (3–5 s) as the campaign's did: 3.15–3.65 s.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest

from empact_control.config import ControllerConfig
from empact_control.controllers import VelocityController
from empact_control.errors import ConfigError
from empact_control.feedforward import ClampingFeedforward
from empact_control.watchdog import SlipMonitor, Watchdog, part_status
from empact_msgs_py.lockstep import period_ns
from empact_msgs_py.types import DiagnosticLevel
from empact_plant.params import load_params
from empact_ws.run.batch import prepare_case
from empact_ws.scenario import load_scenario
from empact_ws.scenario.sources import SourceOutputs

P = load_params("rig-p2")
CFG = ControllerConfig()
T_MAX = P.servo_s.T_max
FAULT_T0, FAULT_S = 3.15, 0.5
RELEASE = FAULT_T0 + FAULT_S


@dataclasses.dataclass(frozen=True)
class Run:
    """One run's per-sample record (arrays over the samples)."""

    t: np.ndarray
    nu: np.ndarray
    """True slip ν [-]."""
    nu_ref: np.ndarray
    F_s: np.ndarray
    """True secondary clamping force [N] after the sample's command."""
    F_carry: np.ndarray
    """Force that carries the measured T_p at the traction peak of r_g,ref [N] (eq. 3.24, μ_max)."""
    T_sum: np.ndarray
    """K2 + K3 command as the plant sums them [N·m]."""
    T_floor: np.ndarray
    """The floor the core holds the sum to while K2's slip alarm stands [N·m] (NaN without the alarm)."""
    level_k3: np.ndarray
    level_k2: np.ndarray
    T_k3: np.ndarray
    """K3's own command (before the fault replaces it) [N·m]."""
    error_k3: np.ndarray
    """K3's slip error standing (1) or not (0)."""
    trips: int


@cache
def _run(case_name: str, fault: str | None, value: float, duration_s: float = 5.0) -> Run:
    """The disturbance case with ``fault`` ('k3' / 'k2': that command replaced by ``value`` from FAULT_T0 for
    FAULT_S)."""
    sc = load_scenario("disturbance")
    case = dict(next(c for c in sc["cases"] if c["name"] == case_name))
    case["duration_s"] = duration_s
    prep = prepare_case(P, case, seed=0)
    plant, source, ctl = prep.plant, prep.source, prep.controller
    ff = ctl.k3.feedforward
    src_period = period_ns(source.rate_hz, round(plant.dt * 1e9))
    outputs = SourceOutputs(source, tc_lock_initial=True)
    meas, _ = plant.measure()
    last: dict[str, object] = {}
    held = None
    rec: list[tuple[float, ...]] = []
    for _ in range(round(duration_s / plant.dt)):
        if meas.stamp_ns % src_period == 0:
            last.update(outputs.answer(meas))
        refs, motor, dist, tc = (last["references"], last["motor"], last["disturbance"], last["tc"])
        t = meas.stamp_ns * 1e-9
        if refs is not held:
            for k in (ctl.k1, ctl.k2, ctl.k3):
                k.set_reference(refs)  # type: ignore[arg-type]
            held = refs
        u1, u2, u3 = ctl.k1.update(t, meas), ctl.k2.update(t, meas), ctl.k3.update(t, meas)
        own = u3
        if fault and FAULT_T0 <= t < RELEASE:
            if fault == "k3":
                u3 = value
            else:
                u2 = value
        ctl.k2.set_clamping_command(u3)  # what K2 reads next sample: the command as it came
        r_g = float(refs.r_g_ref)  # type: ignore[attr-defined]
        F_carry = ff.carry(float(meas.T_p), r_g) * ff.r_s / CFG.carry_factor
        floor = ff.carry(ctl.k2.T_hold, r_g) if ctl.k2.monitor.alarm and not ctl.k2.monitor.error else math.nan
        meas, _ = plant.step_fields(u1, u2 + u3, motor.T_S1, motor.T_S2, tc.lock,  # type: ignore[attr-defined]
                                    dist.p1, dist.p2, dist.T_load)  # type: ignore[attr-defined]
        truth = plant.measure()[1]
        levels = [part_status(k.snapshot(), ctl.watchdog)[0] for k in (ctl.k3, ctl.k2)]
        rec.append((t, truth.nu, float(refs.nu_ref), truth.F_s, F_carry, u2 + u3, floor,  # type: ignore[attr-defined]
                    float(levels[0]), float(levels[1]), own, float(ctl.k3.monitor.error)))
    a = np.array(rec)
    c = a.T
    return Run(t=c[0], nu=c[1], nu_ref=c[2], F_s=c[3], F_carry=c[4], T_sum=c[5], T_floor=c[6], level_k3=c[7],
               level_k2=c[8], T_k3=c[9], error_k3=c[10], trips=ctl.k3.monitor.trips)


def _time_back(run: Run, after: float) -> float:
    """Time from ``after`` until |ν| stays within 0.5 % of ν_ref to the end of the run [s] (inf: never)."""
    out = np.nonzero((np.abs(np.abs(run.nu) - run.nu_ref) > 0.005) & (run.t >= after))[0]
    if out.size == 0:
        return 0.0
    return math.inf if out[-1] + 1 >= run.t.size else float(run.t[out[-1] + 1] - after)


def _ms(mask: np.ndarray) -> int:
    return int(mask.sum())


# ------------------------------------------------------------------------------------------------
# the fault campaign's fault, and each stuck command


def test_an_out_of_range_k3_command_does_not_wind_k2_against_k3() -> None:
    """The campaign's 0.5 s of 1e9 on K3's command (the plant saturates it at T_max): K2's clamping-rate path
    took the step as 6e12 rad/s, its lag and lead states wound, and K2 held −T_max against K3's +T_max for
    seconds after the release, F_s 0 and the slip running away for good. K2 now takes the rate of the command
    within K3's own range: the release is a T_max step, the slip stays within a few % and comes back."""
    run = _run("r_g-1.0", "k3", 1e9)
    after = run.t >= RELEASE
    assert np.abs(run.nu[after]).max() < 0.05
    assert _time_back(run, RELEASE) < 0.5
    assert _ms(after & (run.F_s < 0.5 * run.F_carry)) == 0


def test_a_k3_command_stuck_at_the_servo_limit_is_taken_back_without_a_slip_error() -> None:
    """K3's command at +T_max for 0.5 s over-clamps; at the release K3 hands back its own command (its integrator
    wound down meanwhile) and the slip burst stays short and below the slip error's threshold: no ERROR."""
    run = _run("r_g-1.0", "k3", T_MAX)
    assert np.abs(run.nu[run.t >= RELEASE]).max() < CFG.slip_error_factor * 0.0129
    assert _time_back(run, RELEASE) < 0.3
    assert run.trips == 0
    assert np.all(run.level_k3 == DiagnosticLevel.OK)


def test_a_k3_command_stuck_at_zero_is_filled_in_by_k2() -> None:
    """K3's command at 0 for 0.5 s: without a fill-in the plant gets K2's damping torque alone and F_s falls to 0.
    Once the slip is beyond ``slip_error_factor`` × the traction peak K2 fills in to the torque-carrying floor
    (with the held |T_p,est|), and after ``slip_error_time_s`` to the recovery clamping: F_s lies below the force
    that carries the measured T_p at the peak only for the detection's few tens of ms, the slip error is ERROR
    on K3 and K2, and OK again once the slip is back."""
    run = _run("r_g-1.0", "k3", 0.0)
    fault = (run.t >= FAULT_T0) & (run.t < RELEASE)
    assert _ms(fault & (run.F_s < run.F_carry)) <= 50
    assert np.abs(run.nu[fault]).max() < 0.3
    # the core's guarantee: from the alarm on, K2 + K3 as summed are at least the floor (K2 below T_max)
    held = np.isfinite(run.T_floor[:-1]) & fault[:-1]
    assert held.any()
    assert np.all(run.T_sum[1:][held] >= run.T_floor[:-1][held] - 1e-9)
    for level in (run.level_k3, run.level_k2):
        assert np.any(level[fault] == DiagnosticLevel.ERROR)
        assert level[-1] == DiagnosticLevel.OK
    assert _time_back(run, RELEASE) < 0.6


@pytest.mark.parametrize(("fault", "what"), [("k3", "K3 stuck at its negative limit"), ("k2", "K2 against K3")])
def test_a_command_that_cancels_the_clamping_is_an_error_and_is_recovered_from(fault: str, what: str) -> None:
    """K3's command at −T_max, or K2's at −T_max against K3: the plant sums the two commands and each is
    limited to ±T_max, so the other can at most cancel it and F_s is 0 for the 0.5 s whatever the core does (the
    node should refuse a K3 command below ``T_ms_min``); without a recovery the belt at r_g 2 runs backwards
    and does not come back. The slip error is ERROR within ``slip_error_time_s``, the healthy controller
    commands +T_max throughout, the recovery clamping brings the belt back after the release and the ERROR
    clears."""
    del what
    run = _run("r_g-2.0", fault, -T_MAX)
    fault_t = (run.t >= FAULT_T0) & (run.t < RELEASE)
    error = run.level_k3 == DiagnosticLevel.ERROR
    assert error[fault_t].any()
    assert (run.level_k2 == DiagnosticLevel.ERROR)[fault_t].any()
    first = run.t[error][0]
    assert first - FAULT_T0 < 0.2  # the slip passes 3 ν_peak within a few ms, the error needs 0.1 s more
    assert _time_back(run, RELEASE) < 1.3
    assert run.level_k3[-1] == DiagnosticLevel.OK
    assert run.level_k2[-1] == DiagnosticLevel.OK
    assert _ms((run.t >= RELEASE + 0.2) & (run.F_s < 0.5 * run.F_carry)) == 0
    # the hand-back is bumpless: K3's command does not step where the error clears (the floor decays at
    # safe_rate, K3's integrator takes over the clamping held)
    cleared = int(np.nonzero(np.diff(run.error_k3) < 0)[0][-1]) + 1
    assert np.abs(np.diff(run.T_k3[cleared - 5:cleared + 50])).max() < 0.01


def test_the_disturbance_scenario_raises_no_slip_error() -> None:
    """Without a fault: the −100 N·m pulse at r_g 1 (7 s) takes |ν̂| past 3 ν_peak for a few ms, which raises
    the alarm (the floor is below the clamping K3 and K2 hold then), but no slip error: it is shorter than
    §4.2's 0.1 s."""
    run = _run("r_g-1.0", None, 0.0, duration_s=7.6)
    assert run.trips == 0
    assert np.all(run.level_k3 == DiagnosticLevel.OK)
    assert np.all(run.level_k2 == DiagnosticLevel.OK)
    assert np.abs(run.nu[run.t > 7.0]).max() > CFG.slip_error_factor * 0.0129  # the alarm's threshold was passed


# ------------------------------------------------------------------------------------------------
# the parts


def _monitor(nus: list[float], *, peak: float = 0.01, active: bool = True) -> tuple[list[bool], list[bool]]:
    m = SlipMonitor(factor=3.0, samples=100)
    alarms, errors = [], []
    for nu in nus:
        alarms.append(m.update(nu, peak, active))
        errors.append(m.error)
    return alarms, errors


def test_a_slip_burst_shorter_than_the_error_time_is_an_alarm_only() -> None:
    alarms, errors = _monitor([0.005] * 10 + [0.035] * 99 + [0.008] * 10)
    assert alarms[10]
    assert not any(errors)
    assert not alarms[-1]  # back on the stable side: the alarm is lowered


def test_a_slip_error_is_set_after_the_error_time_and_cleared_after_as_long_below_the_peak() -> None:
    alarms, errors = _monitor([0.035] * 100 + [0.015] * 50 + [0.009] * 100 + [0.009])
    assert errors[99]
    assert not errors[98]
    assert all(errors[99:249])  # between the peak and 3 ν_peak the error stands, and 99 samples below it
    assert not errors[249]
    assert not alarms[249]


def test_undefined_slip_neither_raises_nor_holds_a_slip_error() -> None:
    _, errors = _monitor([1.0] * 300, active=False)
    assert not any(errors)


def test_a_slip_error_is_an_error_level_before_the_watchdog() -> None:
    wd = Watchdog(period_ns=1_000_000, max_periods=5, recover=10)
    wd._trip("stale measurement")
    level, message = part_status({"slip_error": "slip error: |ν̂| up to 40 %", "mode": "on"}, wd)
    assert level == DiagnosticLevel.ERROR
    assert message.startswith("slip error")
    assert part_status({"slip_error": "", "mode": "on"}, Watchdog(period_ns=1, max_periods=5, recover=1)) == \
        (DiagnosticLevel.OK, "on")


def test_k2_takes_the_clamping_rate_of_a_command_within_k3s_range_and_ignores_a_non_finite_one() -> None:
    ff = ClampingFeedforward(P, CFG)
    rates = []
    for value in (T_MAX, 1e9):
        k2 = VelocityController(P, CFG, feedforward=ff)
        k2.set_clamping_command(0.2)
        k2.set_clamping_command(value)
        rates.append(k2.omega_clamp)
        k2.set_clamping_command(math.nan)
        assert k2.omega_clamp == rates[-1]
        assert k2.T_k3 == T_MAX
    assert rates[0] == rates[1] == pytest.approx(CFG.k2_clamping_compliance * (T_MAX - 0.2) / CFG.dt)
    k2.set_clamping_command(-1e9)  # below K3's range: the rate of a step to T_ms_min, the fill sees −T_max
    assert k2.omega_clamp == pytest.approx(CFG.k2_clamping_compliance * (CFG.T_ms_min - T_MAX) / CFG.dt)
    assert k2.T_k3 == -T_MAX


def test_the_floor_carries_the_torque_at_the_traction_peak_and_the_recovery_the_safety_clamping_where_the_belt_is(
) -> None:
    ff = ClampingFeedforward(P, CFG)
    T_p, r_g = 60.0, 1.0
    _, R_p = ff._R_p(r_g)
    peak_mu = max(ff.mu(float(n), r_g) for n in np.linspace(1e-3, 0.2, 4000))
    F = T_p * math.cos(P.geometry.beta) / (2.0 * peak_mu * R_p)  # eq. 3.24-3.25 at μ_max
    assert ff.carry(T_p, r_g) * ff.r_s == pytest.approx(F, rel=1e-3)
    nu_peak = ff.peak_slip(r_g)
    assert ff.mu(nu_peak, r_g) == pytest.approx(peak_mu, rel=1e-4)
    assert ff.recovery(T_p, r_g, nu_peak) == pytest.approx(ff.safe(T_p, r_g), rel=1e-3)
    far = ff.recovery(T_p, r_g, 10 * nu_peak)
    assert far == pytest.approx(ff.safe(T_p, r_g) * peak_mu / ff.mu(10 * nu_peak, r_g), rel=1e-3)
    assert far < T_MAX


@pytest.mark.parametrize(("key", "value"), [("carry_factor", -0.1), ("slip_error_factor", 1.0),
                                            ("slip_error_time_s", 0.0)])
def test_the_floor_and_slip_error_parameters_are_checked(key: str, value: float) -> None:
    with pytest.raises(ConfigError, match=key):
        ControllerConfig.from_mapping({key: value})
