"""Where one lockstep tick of the whole graph goes (issue 21): the graph's own work by part, and the rest.

Runs ``empact run <scenario> --duration S --executor K`` in lockstep with recording, in one process, with
a wall-clock timer around each part's entry points (patched on the classes before the nodes exist, so
every subscription calls the timed method). Times are *exclusive*: a part nested in another (rclpy's
``publish`` inside a controller's answer) counts for itself only. What no part covers — the executor,
DDS delivery, taking messages, rclpy's Python layer — is the rest. The messaging floor (the same
per-tick message pattern with no work, a bare wait-set loop: ``bench_messaging.py``) is measured in the
same run, before and after, so every figure is also given as a share of it.

    .venv/bin/python bench/profile_tick.py [--duration 40] [--executor lean] [--scenario ftp72] [--json]

The timers cost about 0.3 µs per call (two ``perf_counter_ns`` and a list append), on some 40 calls a
tick: the tick measured here is a little slower than an untimed one.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

__all__ = ["PARTS", "main", "profile"]

_now = time.perf_counter_ns


def _parts() -> list[tuple[str, Any, str]]:
    """(part, class, method) of every timed entry point."""
    from rclpy.publisher import Publisher

    from empact_control.nodes.controller_node import ControllerNode
    from empact_msgs_py import ros
    from empact_plant.nodes.plant_node import PlantNode
    from empact_plant.runner import PlantRunner
    from empact_strategy.nodes.common import CycleNode
    from empact_ws.bag import BagWriter
    from empact_ws.nodes.source_node import SourceNode

    return [
        ("plant: model step (PlantRunner.advance)", PlantRunner, "advance"),
        ("plant: input callbacks (parse, guard, barrier)", PlantNode, "_make_callback"),
        ("plant: publish measurement + truth", PlantNode, "_publish"),
        ("controllers: measurement in, K1/K2/K3 step, answer", ControllerNode, "_on_measurement"),
        ("controllers: references in", ControllerNode, "_on_references"),
        ("controllers: K3's command in (K2)", ControllerNode, "_on_slip_command"),
        ("sources: measurement in, answer", SourceNode, "_on_raw_measurement"),
        ("sources: driver / strategy in", CycleNode, "_on_raw_measurement"),
        ("sources: driver / strategy partner in", CycleNode, "_on_raw_partner"),
        ("recorder: bag write (mcap)", BagWriter, "write"),
        ("CDR: parse an input (ros.parse_input)", ros, "parse_input"),
        ("CDR: encode (ros.to_cdr)", ros, "to_cdr"),
        ("rclpy: Publisher.publish", Publisher, "publish"),
    ]


PARTS = ("plant", "controllers", "sources", "recorder", "CDR", "rclpy")


class _Timer:
    """Exclusive wall time per part: a stack of open calls; a call's time is taken off its caller's."""

    def __init__(self) -> None:
        self.exclusive: dict[str, int] = {}
        self.calls: dict[str, int] = {}
        self._stack: list[list[int]] = []  # [start, time of the children]

    def wrap(self, part: str, fn: Callable[..., Any], *, factory: bool = False) -> Callable[..., Any]:
        self.exclusive.setdefault(part, 0)
        self.calls.setdefault(part, 0)
        stack, exclusive, calls = self._stack, self.exclusive, self.calls

        def timed(*args: Any, **kwargs: Any) -> Any:
            frame = [_now(), 0]
            stack.append(frame)
            try:
                return fn(*args, **kwargs)
            finally:
                stack.pop()
                spent = _now() - frame[0]
                exclusive[part] += spent - frame[1]
                calls[part] += 1
                if stack:
                    stack[-1][1] += spent

        if not factory:
            return timed

        def make(*args: Any, **kwargs: Any) -> Any:  # a method that returns the callback to time
            return self.wrap(part, fn(*args, **kwargs))

        return make


def _floor(ticks: int) -> float:
    from bench_messaging import run_variant, summarize, tick_durations_us

    env = os.environ.get("EMPACT_TEST_DOMAIN") or os.environ.get("ROS_DOMAIN_ID")
    run = run_variant("floor", ticks, int(env) if env else 1 + os.getpid() % 100)
    return float(summarize(tick_durations_us(run["stamps_ns"], 200))["mean_us"])


def profile(duration_s: float, executor: str, scenario: str = "ftp72", floor_ticks: int = 3000) -> dict[str, Any]:
    """Run the graph with the timers; the per-tick times [µs] of every part, the rest, and the floor."""
    from empact_plant import runner as runner_mod
    from empact_ws.run.graph import GraphOptions, run_graph

    floor_before = _floor(floor_ticks)
    timer = _Timer()
    saved = []
    for part, owner, name in _parts():
        fn = getattr(owner, name)
        saved.append((owner, name, fn))
        setattr(owner, name, timer.wrap(part, fn, factory=name == "_make_callback"))
    marks: list[int] = []
    advance = runner_mod.PlantRunner.advance

    def marked(self: Any) -> Any:
        marks.append(_now())
        return advance(self)

    runner_mod.PlantRunner.advance = marked  # type: ignore[method-assign]
    tmp = Path(tempfile.mkdtemp(prefix="empact_profile_"))
    try:
        res = run_graph(GraphOptions(scenario=scenario, bag=tmp / "bag", duration_s=duration_s, progress=False,
                                     executor=executor))
    finally:
        runner_mod.PlantRunner.advance = advance  # type: ignore[method-assign]
        for owner, name, fn in saved:
            setattr(owner, name, fn)
        shutil.rmtree(tmp, ignore_errors=True)
    floor_after = _floor(floor_ticks)
    ticks = len(marks) - 1
    tick_us = (marks[-1] - marks[0]) / ticks / 1e3
    per_tick = {p: ns / ticks / 1e3 for p, ns in timer.exclusive.items()}
    floor = statistics.fmean([floor_before, floor_after])
    rest = tick_us - sum(per_tick.values())
    return {"scenario": scenario, "sim_s": res.sim_s, "executor": executor, "ticks": ticks, "tick_us": tick_us,
            "floor_us": floor, "floor_before_us": floor_before, "floor_after_us": floor_after,
            "ratio_to_floor": tick_us / floor, "parts_us": per_tick, "calls_per_tick":
            {p: n / ticks for p, n in timer.calls.items()}, "rest_us": rest}


def main(argv: list[str] | None = None) -> int:
    """Profile and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--duration", type=float, default=40.0, help="simulated seconds (default 40)")
    ap.add_argument("--executor", default="lean", help="executor kind (default lean)")
    ap.add_argument("--scenario", default="ftp72", help="scenario (default ftp72)")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    args = ap.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    out = profile(args.duration, args.executor, args.scenario)
    if args.json:
        print(json.dumps(out))
        return 0
    f = out["floor_us"]
    print(f"{out['scenario']} {out['sim_s']:g} s lockstep with recording, {out['executor']} executor: "
          f"{out['tick_us']:.0f} µs per tick = {out['ratio_to_floor']:.2f}× the floor of this run "
          f"({f:.0f} µs: {out['floor_before_us']:.0f} before, {out['floor_after_us']:.0f} after)")
    print(f"{'part (exclusive)':<52} {'µs/tick':>8} {'× floor':>8} {'calls/tick':>10}")
    for part, us in sorted(out["parts_us"].items(), key=lambda kv: -kv[1]):
        print(f"{part:<52} {us:>8.1f} {us / f:>8.3f} {out['calls_per_tick'][part]:>10.2f}")
    print(f"{'rest: executor, DDS, taking messages, rclpy glue':<52} {out['rest_us']:>8.1f} {out['rest_us'] / f:>8.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
