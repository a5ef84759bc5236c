"""Messaging floor of the 1 kHz graph: lockstep round trips with no work attached (SPEC §10, issue 8).

The graph's per-tick message pattern, with the real contract messages and topics of
:mod:`empact_msgs_py`, all nodes in one process:

* ``plant`` publishes one :class:`Measurement` (6-joint ``JointState``) and one :class:`GroundTruth`
  (8 joints) stamped t_k, and publishes t_{k+1} only when all three controller answers stamped t_k are in;
* ``ratio_controller``, ``velocity_controller``, ``slip_controller`` each answer the measurement with their
  one-joint servo command, carrying its stamp;
* ``recorder`` takes all five topics through *raw* (serialized) subscriptions, as a bag writer does.

The callbacks do no work besides restamping a prebuilt carrier message and counting. Run with

  (a) rclpy's ``SingleThreadedExecutor``,
  (b) :class:`empact_msgs_py.executor.LeanExecutor`,
  (c) the floor: one hand-written wait-set loop over the same subscriptions (wait set built once; per
      iteration: re-arm, wait, take every ready message, call the same handlers),

and print, for each, µs per tick (median, p99, mean) and the real-time factor 1 ms / mean tick, plus the
ratio lean/floor. Each variant gets a fresh context and fresh nodes on the same (isolated) domain.

    .venv/bin/python bench/bench_messaging.py [--ticks 5000] [--repeat 1] [--warmup 200] [--only lean,floor] [--json]
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import fields
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.subscription import Subscription
from rclpy.task import Future

from empact_msgs_py.executor import make_executor
from empact_msgs_py.ros import qos_profile, stamp_from_ns, stamp_to_ns, to_msg
from empact_msgs_py.topics import spec_for_topic
from empact_msgs_py.types import GroundTruth, Measurement, PrimaryServoCommand, SecondaryServoCommand

__all__ = ["GraphPattern", "main", "run_variant"]

DT_NS = 1_000_000
"""Tick period of the graph [ns]: the thesis' 1 kHz control rate."""

MEAS = "/empact/measurement"
TRUTH = "/empact/ground_truth"
COMMANDS = ("/empact/ratio_controller/command", "/empact/velocity_controller/command",
            "/empact/slip_controller/command")
CONTROLLERS = ("ratio_controller", "velocity_controller", "slip_controller")
VARIANTS = ("single", "lean", "events", "floor")


def _zero(cls: type[Measurement] | type[GroundTruth]) -> Any:
    """A message of ``cls`` with every field 0 (the values do not matter to the transport)."""
    names = [f.name for f in fields(cls) if f.name != "stamp_ns"]
    return cls(stamp_ns=0, **dict.fromkeys(names, 0.0))


class GraphPattern:
    """The five nodes of the per-tick pattern on ``context``; the plant counts ticks and times them."""

    def __init__(self, context: Context, ticks: int, *, lockstep: bool = True) -> None:
        self.ticks = ticks
        self.lockstep = lockstep
        self.tick = 0
        self.answers = 0
        self.recorded = 0
        self.recorded_bytes = 0
        self.stamps_ns: list[int] = []
        self.done = False
        self.on_done: Callable[[], None] = lambda: None
        stream = qos_profile(spec_for_topic(MEAS).qos)
        self.plant = Node("plant", context=context)
        self.controllers = [Node(name, context=context) for name in CONTROLLERS]
        self.recorder = Node("recorder", context=context)
        self.nodes = [self.plant, *self.controllers, self.recorder]

        self._meas_msg = to_msg(_zero(Measurement))
        self._truth_msg = to_msg(_zero(GroundTruth))
        meas_type = type(self._meas_msg)
        self.pub_meas = self.plant.create_publisher(meas_type, MEAS, stream)
        self.pub_truth = self.plant.create_publisher(meas_type, TRUTH, stream)
        for topic in COMMANDS:
            self.plant.create_subscription(meas_type, topic, self._on_answer, stream)

        commands = (PrimaryServoCommand(stamp_ns=0, T=0.0), SecondaryServoCommand(stamp_ns=0, T=0.0),
                    SecondaryServoCommand(stamp_ns=0, T=0.0))
        self.cmd_pubs = []
        for node, topic, cmd in zip(self.controllers, COMMANDS, commands, strict=True):
            pub = node.create_publisher(meas_type, topic, stream)
            self.cmd_pubs.append(pub)
            node.create_subscription(meas_type, MEAS, self._make_controller(pub, to_msg(cmd)), stream)

        for topic in (MEAS, TRUTH, *COMMANDS):
            self.recorder.create_subscription(meas_type, topic, self._on_raw, stream, raw=True)

    def _make_controller(self, pub: Any, msg: Any) -> Callable[[Any], None]:
        def answer(meas: Any) -> None:
            msg.header.stamp = meas.header.stamp
            pub.publish(msg)
        return answer

    def _on_answer(self, msg: Any) -> None:
        if not self.lockstep:  # free-run: the plant's timer publishes; answers are only counted
            self.answers += 1
            return
        if stamp_to_ns(msg.header.stamp) != self.tick * DT_NS:
            raise RuntimeError(f"answer stamped {stamp_to_ns(msg.header.stamp)} ns at tick {self.tick}")
        self.answers += 1
        if self.answers == len(COMMANDS):
            self.tick += 1
            if self.tick > self.ticks:
                self.done = True
                self.on_done()
                return
            self.publish_tick()

    def _on_raw(self, data: bytes) -> None:
        self.recorded += 1
        self.recorded_bytes += len(data)

    def publish_tick(self) -> None:
        """Publish measurement and ground truth of the current tick and note the wall time."""
        if self.lockstep:
            self.answers = 0
        stamp = stamp_from_ns(self.tick * DT_NS)
        self._meas_msg.header.stamp = stamp
        self._truth_msg.header.stamp = stamp
        self.stamps_ns.append(time.perf_counter_ns())
        self.pub_meas.publish(self._meas_msg)
        self.pub_truth.publish(self._truth_msg)

    def wait_matched(self, timeout_s: float = 10.0) -> None:
        """Block until every publisher sees all its subscribers (discovery), or fail."""
        want = [(self.pub_meas, 4), (self.pub_truth, 1)] + [(p, 2) for p in self.cmd_pubs]
        deadline = time.monotonic() + timeout_s
        while any(p.get_subscription_count() < n for p, n in want):
            if time.monotonic() > deadline:
                seen = [(p.topic_name, p.get_subscription_count(), n) for p, n in want]
                raise RuntimeError(f"discovery incomplete after {timeout_s} s: (topic, seen, want) {seen}")
            time.sleep(0.01)

    def destroy(self) -> None:
        for node in self.nodes:
            node.destroy_node()


def _floor_loop(graph: GraphPattern, context: Context) -> None:
    """The floor: one wait set over the same subscriptions, built once; take every ready message."""
    subs: list[Subscription] = [s for n in graph.nodes for s in n.subscriptions]
    entries = {s.handle.pointer: (s.handle, s.msg_type, s.raw, s.callback) for s in subs}
    handles = [s.handle for s in subs]
    ws = _rclpy.WaitSet(len(handles), 0, 0, 0, 0, 0, context.handle)
    graph.publish_tick()
    expected = 5 * (graph.ticks + 1)
    while not graph.done or graph.recorded < expected:  # the recorder may take the last answers last
        ws.clear_entities()
        for h in handles:
            ws.add_subscription(h)
        ws.wait(-1 if not graph.done else 1_000_000_000)
        if graph.done and not ws.get_ready_entities("subscription"):
            break
        for ptr in ws.get_ready_entities("subscription"):
            handle, msg_type, raw, callback = entries[ptr]
            while True:
                got = handle.take_message(msg_type, raw)
                if got is None:
                    break
                callback(got[0])


def run_variant(variant: str, ticks: int, domain_id: int) -> dict[str, Any]:
    """Run ``ticks`` lockstep ticks with ``variant`` on a fresh context; return the tick times."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    graph = GraphPattern(context, ticks)
    executor: Executor | None = None
    try:
        graph.wait_matched()
        start = time.perf_counter()
        if variant == "floor":
            _floor_loop(graph, context)
        else:
            executor = make_executor(variant, context)
            for node in graph.nodes:
                executor.add_node(node)
            future = Future()
            graph.on_done = lambda: future.set_result(True)
            executor.spin_once(timeout_sec=0.01)  # let it build its wait set before the clock starts
            graph.publish_tick()
            executor.spin_until_future_complete(future, timeout_sec=max(60.0, ticks * 0.01))
            if not future.done():
                raise RuntimeError(f"{variant}: stopped at tick {graph.tick} of {ticks}")
        wall = time.perf_counter() - start
        expected = 5 * (graph.ticks + 1)
        if executor is not None:  # the plant's last answer may come before the recorder's copies of it
            deadline = time.monotonic() + 2.0
            while graph.recorded < expected and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.01)
        if graph.recorded != expected:
            raise RuntimeError(f"{variant}: recorder took {graph.recorded} messages, expected {expected}")
        return {"stamps_ns": graph.stamps_ns, "wall_s": wall, "recorded": graph.recorded,
                "recorded_bytes": graph.recorded_bytes}
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        graph.destroy()
        rclpy.try_shutdown(context=context)


def tick_durations_us(stamps_ns: list[int], warmup: int) -> list[float]:
    """Durations of the ticks after the first ``warmup`` [µs]."""
    dts = [(b - a) / 1e3 for a, b in itertools.pairwise(stamps_ns)][warmup:]
    if len(dts) < 10:
        raise RuntimeError(f"only {len(dts)} ticks after a warm-up of {warmup}: use more --ticks")
    return dts


def summarize(dts: list[float]) -> dict[str, float]:
    """Median, p99, mean tick [µs] and real-time factor (1 ms / mean tick)."""
    dts_sorted = sorted(dts)
    mean = statistics.fmean(dts)
    return {"ticks": float(len(dts)), "median_us": statistics.median(dts),
            "p99_us": dts_sorted[min(len(dts) - 1, int(0.99 * len(dts)))], "mean_us": mean,
            "rtf": DT_NS / 1e3 / mean}


def main(argv: list[str] | None = None) -> int:
    """Run the variants and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--ticks", type=int, default=5000, help="lockstep ticks per variant (default 5000)")
    ap.add_argument("--repeat", type=int, default=1, help="interleaved runs of every variant, pooled (default 1)")
    ap.add_argument("--warmup", type=int, default=200, help="ticks left out of the statistics (default 200)")
    ap.add_argument("--only", default=",".join(VARIANTS), help=f"comma list of {', '.join(VARIANTS)}")
    ap.add_argument("--domain", type=int, default=None,
                    help="ROS domain id (default: EMPACT_TEST_DOMAIN, ROS_DOMAIN_ID or 1 + pid %% 100)")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    args = ap.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    domain = args.domain
    if domain is None:
        env = os.environ.get("EMPACT_TEST_DOMAIN") or os.environ.get("ROS_DOMAIN_ID")
        domain = int(env) if env else 1 + os.getpid() % 100
    variants = [v.strip() for v in args.only.split(",") if v.strip()]
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown:
        ap.error(f"unknown variant(s) {unknown}; choose from {', '.join(VARIANTS)}")
    pooled: dict[str, list[float]] = {v: [] for v in variants}
    wall: dict[str, float] = dict.fromkeys(variants, 0.0)
    for _ in range(args.repeat):  # interleaved, so a change of machine load hits every variant alike
        for variant in variants:
            run = run_variant(variant, args.ticks, domain)
            pooled[variant] += tick_durations_us(run["stamps_ns"], args.warmup)
            wall[variant] += run["wall_s"]
    results = {v: summarize(d) | {"wall_s": wall[v]} for v, d in pooled.items()}
    ratios = {}
    if "floor" in results:
        for v in ("single", "lean", "events"):
            if v in results:
                for stat in ("median_us", "mean_us"):
                    ratios[f"{v}/floor {stat[:-3]}"] = results[v][stat] / results["floor"][stat]
    if args.json:
        print(json.dumps({"ticks": args.ticks, "repeat": args.repeat, "warmup": args.warmup, "results": results,
                          "ratios": ratios}))
        return 0
    print(f"messaging floor: {args.repeat} × {args.ticks} lockstep ticks per variant (first {args.warmup} of each "
          f"run left out), all nodes in one process, domain {domain}")
    print(f"{'variant':<8} {'median µs':>10} {'p99 µs':>9} {'mean µs':>9} {'RTF':>6} {'wall s':>7}")
    for v, r in results.items():
        print(f"{v:<8} {r['median_us']:>10.1f} {r['p99_us']:>9.1f} {r['mean_us']:>9.1f} {r['rtf']:>6.2f} "
              f"{r['wall_s']:>7.2f}")
    print("RTF = 1 ms / mean tick; " + ", ".join(f"{k} = {x:.2f}" for k, x in ratios.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
