"""Timing on /diagnostics (issue 21 item 2): a node made slow on purpose is reported at WARN and at ERROR
by its ``diagnostics.*`` thresholds, with the execution time and the period in its values; ``empact
analyze`` sums up the missed deadlines and the worst execution time per node from a bag, and says
nothing of timing for a bag without it."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import pytest
from test_ws_bag_samples import MS, measurement

from empact_msgs_py.timing import TIMING_SUFFIX, TimingError
from empact_msgs_py.types import DiagnosticLevel, Diagnostics, DiagnosticStatus
from empact_ws.bag import BagWriter
from empact_ws.cli.analyze import register
from empact_ws.testing import spin_until

SLOW_NS = 300_000
"""How long the plant's step is made to take [ns]: a third of its 1 ms period."""

WIDE = {"diagnostics.execution_time.warn_us": 1e6, "diagnostics.execution_time.error_us": 1e6,
        "diagnostics.period.warn_us": 1e6, "diagnostics.period.error_us": 1e6}
"""Thresholds nothing reaches; each case narrows the ones it is about."""


def _free_run_plant(context: Any, executor: Any, monkeypatch: pytest.MonkeyPatch,
                    **thresholds: float) -> list[DiagnosticStatus]:
    """Run a free-run plant alone (no answers awaited) for 1.1 s with every step made ``SLOW_NS`` long;
    return its timing statuses."""
    import rclpy

    from empact_msgs_py import ros
    from empact_plant.nodes.plant_node import PlantNode

    overrides: dict[str, Any] = {"mode": "free-run", "answers": [""], "min_subscribers": 0, "duration_s": 1.1,
                                 **WIDE, **thresholds}
    plant = PlantNode(context, **overrides)
    step = plant._step

    def slow_step() -> None:
        end = time.perf_counter_ns() + SLOW_NS
        step()
        while time.perf_counter_ns() < end:
            pass

    monkeypatch.setattr(plant, "_step", slow_step)
    statuses: list[DiagnosticStatus] = []
    monitor = rclpy.create_node("monitor", context=context)
    ros.create_subscription(monitor, "/diagnostics",
                            lambda msg: statuses.extend(ros.from_msg(Diagnostics, msg).status))
    executor.add_node(monitor)
    executor.add_node(plant)
    spin_until(executor, lambda: plant.finished and any("exec_count" in s.values and s.values["exec_count"] != "0"
                                                        for s in statuses),
               timeout_s=20.0, what="the plant's status at 1 s", seen=lambda: statuses)
    return [s for s in statuses if s.name == "plant" + TIMING_SUFFIX]


@pytest.mark.ros
@pytest.mark.parametrize(("thresholds", "level", "reason"), [
    ({"diagnostics.execution_time.warn_us": 100.0}, DiagnosticLevel.WARN,
     "above diagnostics.execution_time.warn_us = 100 µs"),
    ({"diagnostics.execution_time.warn_us": 100.0, "diagnostics.execution_time.error_us": 200.0},
     DiagnosticLevel.ERROR, "above diagnostics.execution_time.error_us = 200 µs"),
    ({"diagnostics.period.warn_us": 1.0}, DiagnosticLevel.WARN,
     "periods off 1000 µs by more than diagnostics.period.warn_us = 1 µs"),
    ({"diagnostics.period.warn_us": 1.0, "diagnostics.period.error_us": 1.0}, DiagnosticLevel.ERROR,
     "ticks missed their deadline"),
], ids=["execution-warn", "execution-error", "period-warn", "period-error"])
def test_a_slow_free_run_plant_is_reported_at_warn_and_error(
        ros_context: Any, ros_executor: Any, monkeypatch: pytest.MonkeyPatch, thresholds: dict[str, float],
        level: DiagnosticLevel, reason: str) -> None:
    statuses = _free_run_plant(ros_context, ros_executor, monkeypatch, **thresholds)
    first, *periodic = [s for s in statuses if "exec_count" in s.values]
    assert (first.values["exec_count"], first.level) == ("0", DiagnosticLevel.OK)  # nothing measured at t = 0
    status = periodic[0]
    assert status.level == level, status
    assert reason in status.message
    values = status.values
    assert int(values["exec_count"]) > 500  # the ticks of the second, less the first (start-up)
    assert SLOW_NS / 1000 <= float(values["exec_mean_us"]) <= float(values["exec_max_us"])
    assert 900.0 < float(values["period_mean_us"]) <= float(values["period_max_us"])
    assert float(values["period_error_max_us"]) >= 0.0
    assert int(values["deadline_misses"]) == int(values["deadline_misses_total"])
    if "execution_time.error_us = 200" in reason:
        assert int(values["deadline_misses"]) == int(values["exec_count"])  # every step over its budget


@pytest.mark.ros
def test_a_warn_threshold_above_the_error_threshold_stops_the_node(ros_context: Any) -> None:
    from empact_plant.nodes.plant_node import PlantNode

    overrides: dict[str, Any] = {"diagnostics.execution_time.warn_us": 2000.0}
    with pytest.raises(TimingError, match=r"^plant\.diagnostics\.execution_time\.warn_us = 2000 µs: above "
                                          r"diagnostics\.execution_time\.error_us = 1000 µs"):
        PlantNode(ros_context, **overrides)


def _status(name: str, values: dict[str, str] | None = None,
            level: DiagnosticLevel = DiagnosticLevel.OK) -> DiagnosticStatus:
    return DiagnosticStatus(name=name, level=level, message="ok", values={"mode": "on", **(values or {})})


def _timing(count: int, mean: float, worst: float, misses: int, total: int, **period: str) -> dict[str, str]:
    return {"exec_count": str(count), "exec_mean_us": f"{mean:.1f}", "exec_max_us": f"{worst:.1f}",
            "deadline_misses": str(misses), "deadline_misses_total": str(total), **period}


def _bag(path: Path, statuses: dict[int, list[DiagnosticStatus]]) -> Path:
    with BagWriter(path, custom_data={"empact.config": "rig-p2"}) as bag:
        bag.add_topic("/empact/measurement")
        bag.add_topic("/diagnostics")
        for k in range(2001):
            bag.write_message("/empact/measurement", measurement(k))
            for status in statuses.get(k, ()):
                bag.write_message("/diagnostics", Diagnostics(stamp_ns=k * MS, status=(status,)))
    return path


def _analyze(bag: Path, capsys: pytest.CaptureFixture[str], *flags: str) -> str:
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    args = parser.parse_args(["analyze", str(bag), *flags])
    assert args.func(args) == 0
    return capsys.readouterr().out


def test_analyze_sums_up_missed_deadlines_and_the_worst_execution_time(tmp_path: Path,
                                                                       capsys: pytest.CaptureFixture[str]) -> None:
    period = {"period_mean_us": "1000.2", "period_error_max_us": "0.0"}
    bag = _bag(tmp_path / "bag", {
        0: [_status("plant", _timing(0, 0.0, 0.0, 0, 0, period_max_us="0.0", period_late="0", **period)),
            _status("ratio_controller", _timing(0, 0.0, 0.0, 0, 0)),
            _status("scenario")],  # a status without timing (a bag of before): not listed
        1000: [_status("plant", _timing(998, 120.0, 2500.0, 12, 12, period_max_us="3400.0", period_late="40",
                                        **period), DiagnosticLevel.ERROR),
               _status("ratio_controller", _timing(1100, 40.0, 300.0, 0, 0))],
        2000: [_status("plant", _timing(1000, 110.0, 900.0, 1, 13, period_max_us="1300.0", period_late="3",
                                        **period)),
               _status("ratio_controller", _timing(1100, 50.0, 1200.0, 1, 1)),
               _status("ratio_controller", {"rejected /empact/references": "1"}, DiagnosticLevel.WARN)]})
    out = json.loads(_analyze(bag, capsys, "--json"))
    timing = out["timing"]
    assert set(timing) == {"plant", "ratio_controller"}
    plant = timing["plant"]
    assert plant["exec_mean_us"] == pytest.approx((998 * 120.0 + 1000 * 110.0) / 1998)
    assert (plant["exec_max_us"], plant["deadline_misses"], plant["period_max_us"], plant["period_late"]) == (
        2500.0, 13, 3400.0, 43)
    k1 = timing["ratio_controller"]
    assert k1 == {"exec_mean_us": pytest.approx(45.0), "exec_max_us": 1200.0, "deadline_misses": 1}
    text = _analyze(bag, capsys)
    table = text[text.index("timing (wall clock, from /diagnostics)"):].splitlines()
    assert table[1].split() == ["plant", "115.0", "2500.0", "13", "3400.0"]
    assert table[2].split() == ["ratio_controller", "45.0", "1200.0", "1", "-"]


def test_analyze_says_nothing_of_timing_for_a_bag_without_it(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    bag = _bag(tmp_path / "bag", {0: [_status("slip_controller")], 1000: [_status("slip_controller")]})
    assert json.loads(_analyze(bag, capsys, "--json"))["timing"] == {}
    assert "timing" not in _analyze(bag, capsys)
