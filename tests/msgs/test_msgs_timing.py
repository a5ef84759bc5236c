"""Callback timing without ROS, on a hand-driven clock: what a window reports and when its level rises."""

from __future__ import annotations

import pytest

from empact_msgs_py.timing import (
    LATE_SHARE,
    PARAMETERS,
    TIMING_SUFFIX,
    VALUE_KEYS,
    CallbackTiming,
    TimingError,
    TimingThresholds,
    TimingWindow,
    declare_thresholds,
)
from empact_msgs_py.types import DiagnosticLevel, DiagnosticStatus

US = 1_000
MS = 1_000_000


class Clock:
    """A clock the test moves by hand [ns]."""

    def __init__(self) -> None:
        self.now = 1_000 * MS

    def __call__(self) -> int:
        return self.now


def _timing(period_ns: int | None = None, **thresholds: float) -> tuple[CallbackTiming, Clock]:
    clock = Clock()
    timing = CallbackTiming(TimingThresholds(**thresholds), period_ns=period_ns, clock=clock)
    timing.open()
    clock.now += MS
    return timing, clock


def _callbacks(timing: CallbackTiming, clock: Clock, durations_ns: list[int], gap_ns: int = 100 * US) -> None:
    for ns in durations_ns:
        start = clock.now
        clock.now += ns
        timing.record(start)
        clock.now += gap_ns


def _ticks(timing: CallbackTiming, clock: Clock, periods_ns: list[int], exec_ns: int = 100 * US) -> None:
    """Ticks at the given periods (the first tick starts now), each running ``exec_ns``."""
    start = clock.now
    for period in [0, *periods_ns]:
        start += period
        clock.now = start + exec_ns
        timing.record_tick(start)


def test_mean_max_and_count_over_the_window_then_a_new_window() -> None:
    timing, clock = _timing()
    _callbacks(timing, clock, [100 * US, 300 * US, 200 * US])
    w = timing.take()
    assert (w.callbacks, w.exec_mean_us, w.exec_max_us, w.misses, w.misses_total) == (3, 200.0, 300.0, 0, 0)
    assert w.level == DiagnosticLevel.OK
    assert w.values() == {"exec_count": "3", "exec_mean_us": "200.0", "exec_max_us": "300.0",
                          "deadline_misses": "0", "deadline_misses_total": "0"}
    _callbacks(timing, clock, [50 * US])
    w = timing.take()
    assert (w.callbacks, w.exec_mean_us, w.exec_max_us) == (1, 50.0, 50.0)
    empty = timing.take()
    assert (empty.callbacks, empty.exec_mean_us, empty.exec_max_us, empty.level) == (0, 0.0, 0.0, DiagnosticLevel.OK)


def test_start_up_before_open_is_not_measured() -> None:
    clock = Clock()
    timing = CallbackTiming(clock=clock)
    assert not timing.opened
    start = clock.now
    clock.now += 700 * MS  # the first answer loads the compiled kernels
    timing.open()  # ... and the node opens its timing after it
    timing.record(start)
    assert timing.opened
    _callbacks(timing, clock, [10 * US])
    w = timing.take()
    assert (w.callbacks, w.exec_max_us) == (1, 10.0)
    timing.open()  # a second open changes nothing
    start = clock.now - 1
    clock.now += 5 * US
    timing.record(start)
    assert timing.take().callbacks == 1


@pytest.mark.parametrize(("mean_ns", "level"), [
    (500 * US, DiagnosticLevel.OK), (500 * US + 1, DiagnosticLevel.WARN),
    (1000 * US, DiagnosticLevel.WARN), (1000 * US + 1, DiagnosticLevel.ERROR)])
def test_mean_execution_time_above_warn_and_error(mean_ns: int, level: DiagnosticLevel) -> None:
    timing, clock = _timing()
    _callbacks(timing, clock, [mean_ns - 50 * US, mean_ns + 50 * US])  # the thresholds judge the mean
    w = timing.take()
    assert w.level == level
    if level == DiagnosticLevel.OK:
        assert w.verdict == (DiagnosticLevel.OK, "")
    else:
        name = "error_us" if level == DiagnosticLevel.ERROR else "warn_us"
        assert f"above diagnostics.execution_time.{name}" in w.verdict[1]


def test_a_callback_longer_than_the_error_budget_is_a_missed_deadline_but_one_does_not_raise_the_level() -> None:
    timing, clock = _timing()
    _callbacks(timing, clock, [1000 * US, 1000 * US + 1, *([10 * US] * 98)])
    w = timing.take()
    assert (w.misses, w.misses_total, w.exec_max_us) == (1, 1, 1000.001)
    assert w.level == DiagnosticLevel.OK  # judged by the mean (a preempted callback is not a slow node)
    _callbacks(timing, clock, [2 * MS, 3 * MS])
    w = timing.take()
    assert (w.misses, w.misses_total) == (2, 3)


def test_periods_of_a_periodic_callback() -> None:
    timing, clock = _timing(period_ns=MS)
    _ticks(timing, clock, [MS - 50 * US, MS + 150 * US, MS])
    w = timing.take()
    assert (w.callbacks, w.ticks) == (4, 3)
    assert w.period_mean_us == pytest.approx(1000 + 100 / 3)
    assert (w.period_max_us, w.period_error_max_us, w.late, w.misses) == (1150.0, 150.0, 0, 0)
    values = w.values()
    assert set(values) == set(VALUE_KEYS)
    assert (values["period_mean_us"], values["period_max_us"], values["period_late"]) == ("1033.3", "1150.0", "0")
    assert w.level == DiagnosticLevel.OK
    _ticks(timing, clock, [MS])  # its first tick starts 100 µs after the previous window's last one
    w = timing.take()
    assert (w.callbacks, w.ticks, w.period_max_us, w.period_error_max_us, w.late) == (2, 2, 1000.0, 900.0, 1)


def test_the_first_period_after_start_up_is_not_measured() -> None:
    clock = Clock()
    timing = CallbackTiming(period_ns=MS, clock=clock)
    start = clock.now
    clock.now += 20 * MS  # the first step
    timing.record_tick(start)
    timing.open()
    _ticks(timing, clock, [MS, MS])  # the first of these comes 20 ms after the start-up tick
    w = timing.take()
    assert (w.callbacks, w.ticks, w.period_max_us, w.misses) == (3, 2, 1000.0, 0)


@pytest.mark.parametrize(("late", "level"), [(1, DiagnosticLevel.OK), (2, DiagnosticLevel.WARN)])
def test_more_than_one_percent_late_periods_is_warn(late: int, level: DiagnosticLevel) -> None:
    assert LATE_SHARE == 0.01
    timing, clock = _timing(period_ns=MS)
    _ticks(timing, clock, [MS] * (100 - late) + [MS + 200 * US + 1] * late)  # 100 periods
    w = timing.take()
    assert (w.ticks, w.late, w.misses) == (100, late, 0)
    assert w.level == level
    if level:
        assert "2 of 100 periods off 1000 µs by more than diagnostics.period.warn_us = 200 µs" in w.verdict[1]


def test_an_early_period_is_late_too() -> None:
    timing, clock = _timing(period_ns=MS)
    _ticks(timing, clock, [MS - 200 * US - 1] * 2 + [MS] * 98)
    w = timing.take()
    assert (w.late, w.period_error_max_us, w.level) == (2, 200.001, DiagnosticLevel.WARN)


def test_a_period_exactly_at_the_warn_threshold_is_not_late() -> None:
    timing, clock = _timing(period_ns=MS)
    _ticks(timing, clock, [MS + 200 * US, MS - 200 * US] * 5)
    w = timing.take()
    assert (w.late, w.period_error_max_us, w.level) == (0, 200.0, DiagnosticLevel.OK)


@pytest.mark.parametrize(("missed", "level"), [(1, DiagnosticLevel.WARN), (2, DiagnosticLevel.ERROR)])
def test_more_than_one_percent_missed_ticks_is_error(missed: int, level: DiagnosticLevel) -> None:
    timing, clock = _timing(period_ns=MS)
    # 101 ticks; a period 500 µs over the nominal is not yet a miss (but late: at least WARN), 1 ns more is
    _ticks(timing, clock, [MS] * (99 - missed) + [MS + 500 * US] + [MS + 500 * US + 1] * missed)
    w = timing.take()
    assert (w.callbacks, w.misses, w.late) == (101, missed, missed + 1)
    assert w.level == level
    if level == DiagnosticLevel.ERROR:
        assert "2 of 101 ticks missed their deadline" in w.verdict[1]


def test_a_tick_longer_than_the_budget_is_one_miss_even_if_its_period_is_late_too() -> None:
    timing, clock = _timing(period_ns=MS)
    _ticks(timing, clock, [2 * MS], exec_ns=1500 * US)
    w = timing.take()
    assert (w.callbacks, w.ticks, w.misses) == (2, 1, 2)  # both ticks ran 1.5 ms; the second also came late
    timing, clock = _timing(period_ns=MS)
    _ticks(timing, clock, [2 * MS, MS])
    assert timing.take().misses == 1


def test_a_node_without_a_periodic_callback_reports_no_period() -> None:
    timing, clock = _timing()
    _ticks(timing, clock, [5 * MS, 5 * MS])  # periods are measured but have no nominal to be late against
    w = timing.take()
    assert (w.ticks, w.late, w.misses) == (0, 0, 0)
    assert not set(w.values()) & {"period_mean_us", "period_max_us", "period_error_max_us", "period_late"}


def test_thresholds_are_the_node_parameters() -> None:
    timing, clock = _timing(execution_warn_us=50.0, execution_error_us=80.0)
    _callbacks(timing, clock, [60 * US])
    assert timing.take().level == DiagnosticLevel.WARN
    timing.thresholds = TimingThresholds(execution_warn_us=10.0, execution_error_us=20.0)
    _callbacks(timing, clock, [60 * US])
    w = timing.take()
    assert (w.level, w.misses) == (DiagnosticLevel.ERROR, 1)


def test_defaults_for_a_node_period() -> None:
    assert TimingThresholds() == TimingThresholds.for_period(MS)
    slow = TimingThresholds.for_period(10 * MS)  # a 100 Hz source
    assert (slow.execution_warn_us, slow.execution_error_us) == (5000.0, 10000.0)
    assert (slow.period_warn_us, slow.period_error_us) == (200.0, 500.0)
    with pytest.raises(TimingError, match="answer period 0 ns"):
        TimingThresholds.for_period(0)


@pytest.mark.parametrize(("fields", "match"), [
    ({"execution_warn_us": 0.0}, r"diagnostics\.execution_time\.warn_us = 0\.0: must be a finite number"),
    ({"period_error_us": float("nan")}, r"diagnostics\.period\.error_us = nan"),
    ({"execution_warn_us": True}, r"warn_us = True"),
    ({"execution_warn_us": 2000.0}, r"warn_us = 2000 µs: above diagnostics\.execution_time\.error_us = 1000 µs"),
    ({"period_warn_us": 600.0}, r"period\.warn_us = 600 µs: above diagnostics\.period\.error_us = 500 µs")])
def test_bad_thresholds_name_the_parameter(fields: dict[str, float], match: str) -> None:
    with pytest.raises(TimingError, match=match):
        TimingThresholds(**fields)


def test_declare_thresholds_declares_each_parameter_with_a_description() -> None:
    declared: dict[str, tuple[float, str]] = {}

    def declare(name: str, default: float, description: str) -> float:
        declared[name] = (default, description)
        return {"diagnostics.execution_time.warn_us": 300}.get(name, default)  # an override

    th = declare_thresholds(declare, TimingThresholds.for_period(MS))
    assert set(declared) == {"diagnostics.execution_time.warn_us", "diagnostics.execution_time.error_us"}
    assert th.execution_warn_us == 300.0
    assert all(description for _, description in declared.values())
    th = declare_thresholds(declare, TimingThresholds(), period=True)
    assert set(declared) == {name for name, _ in PARAMETERS.values()}
    with pytest.raises(TimingError, match=r"^plant\.diagnostics\.execution_time\.warn_us = 300 µs: above"):
        declare_thresholds(declare, TimingThresholds(execution_warn_us=100.0, execution_error_us=200.0),
                           node="plant")


def test_the_timing_is_a_status_of_its_own_beside_the_nodes() -> None:
    node = DiagnosticStatus(name="slip_controller", level=DiagnosticLevel.WARN, message="safe: stale",
                            hardware_id="/empact_run_1/slip_controller", values={"mode": "safe"})
    ok = TimingWindow(callbacks=10, exec_mean_us=10.0, exec_max_us=20.0, misses=0, misses_total=0,
                      thresholds=TimingThresholds())
    st = ok.status(node)
    assert (st.name, st.level, st.message, st.hardware_id) == (
        "slip_controller" + TIMING_SUFFIX, DiagnosticLevel.OK, "ok", node.hardware_id)
    assert dict(st.values) == ok.values()
    slow = TimingWindow(callbacks=10, exec_mean_us=600.0, exec_max_us=900.0, misses=0, misses_total=0,
                        thresholds=TimingThresholds())
    st = slow.status(node)
    assert st.level == DiagnosticLevel.WARN
    assert st.message == "execution time 600 µs on average, above diagnostics.execution_time.warn_us = 500 µs"
    assert node.level == DiagnosticLevel.WARN
    assert node.message == "safe: stale"  # the node's own status is left as it is


def test_bad_periods() -> None:
    with pytest.raises(TimingError, match="nominal period 0 ns"):
        CallbackTiming(period_ns=0)


def test_an_event_status_goes_alone_and_a_periodic_one_with_its_window() -> None:
    timing, clock = _timing()
    node = DiagnosticStatus(name="plant", level=DiagnosticLevel.OK, message="ok")
    assert timing.statuses(node, periodic=False) == (node,)
    start = clock.now
    clock.now += 100 * US
    timing.record(start)
    own, window = timing.statuses(node)
    assert own == node
    assert window.name == "plant" + TIMING_SUFFIX
    assert window.values["exec_count"] == "1"
