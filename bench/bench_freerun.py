"""Free-run timing: a 1 kHz wall-clock timer under the lean executor (SPEC §10: p99 period error ≤ 0.2 ms).

A node's steady-clock timer of period 1 ms runs for ``--duration`` seconds under
:class:`empact_msgs_py.executor.LeanExecutor` (or ``--executor single``). Each callback notes the steady time;
the achieved periods (differences of consecutive callback times) are summarized as p50 / p99 / max, and
the period error |period − 1 ms| as p99 / max. With ``--graph`` the callback also publishes the graph's
per-tick measurement and ground truth, which the three controllers answer and the raw recorder takes,
as the plant does in free-run (it uses the latest command and never waits for the answers).

``--timerslack-us`` sets the thread's Linux timer slack (``prctl(PR_SET_TIMERSLACK)``, default 50 µs)
before spinning: every timed wait may end late by up to the slack, so it bounds the jitter floor.

``--timer-spin-us`` is the lean executor's busy-wait margin (default: ``empact run --realtime``'s 600 µs):
the wait blocks until that long before the deadline and polls the rest.

    .venv/bin/python bench/bench_freerun.py [--duration 60] [--graph] [--timer-spin-us 600] [--json]
"""

from __future__ import annotations

import argparse
import ctypes
import itertools
import json
import os
import sys
import time
from pathlib import Path

import rclpy
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.context import Context
from rclpy.node import Node
from rclpy.task import Future

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_messaging import GraphPattern

from empact_msgs_py.executor import DEFAULT_EXECUTOR, EXECUTOR_KINDS, make_executor
from empact_ws.run.graph import FREE_RUN_TIMER_SPIN_US

__all__ = ["main", "run", "summarize"]

PERIOD_NS = 1_000_000
"""Free-run period [ns]: the 1 kHz control rate."""

PR_SET_TIMERSLACK = 29
"""``prctl`` option number (linux/prctl.h)."""


def set_timerslack(slack_ns: int) -> None:
    """Set the calling thread's timer slack [ns] (Linux only)."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_TIMERSLACK, ctypes.c_ulong(slack_ns), 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), f"prctl(PR_SET_TIMERSLACK, {slack_ns}) failed")


def sleep_floor(duration_s: float) -> list[int]:
    """The machine's floor: a bare loop sleeping to absolute 1 ms deadlines; returns the wake times [ns].

    Like an rcl timer, it skips the deadlines it has already missed instead of catching up on them.
    """
    n_ticks = round(duration_s * 1e9 / PERIOD_NS)
    stamps: list[int] = []
    deadline = time.monotonic_ns()
    for _ in range(n_ticks + 1):
        deadline += PERIOD_NS
        now = time.monotonic_ns()
        if now > deadline:
            deadline += (now - deadline) // PERIOD_NS * PERIOD_NS + PERIOD_NS
        time.sleep((deadline - now) / 1e9)
        stamps.append(time.monotonic_ns())
    return stamps


def run(duration_s: float, *, executor_kind: str, graph: bool, domain_id: int, timer_spin_us: float = 0.0
        ) -> list[int]:
    """Spin a 1 kHz steady timer for ``duration_s``; return the callback times [ns]."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    pattern = GraphPattern(context, ticks=0, lockstep=False) if graph else None
    node = Node("freerun", context=context)
    stamps: list[int] = []
    n_ticks = round(duration_s * 1e9 / PERIOD_NS)
    executor = make_executor(executor_kind, context, timer_spin_us=timer_spin_us)
    done = Future()  # rclpy 7.1 EventsExecutor: its spin() does not stop at a shutdown from a callback

    def tick() -> None:
        stamps.append(time.monotonic_ns())
        if pattern is not None:
            pattern.tick += 1
            pattern.publish_tick()
        if len(stamps) > n_ticks and not done.done():
            done.set_result(True)

    try:
        if pattern is not None:
            pattern.wait_matched()
            for n in pattern.nodes:
                executor.add_node(n)
        node.create_timer(PERIOD_NS / 1e9, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        executor.add_node(node)
        executor.spin_until_future_complete(done, timeout_sec=duration_s + 60.0)  # EventsExecutor: None never returns
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        if pattern is not None:
            pattern.destroy()
        rclpy.try_shutdown(context=context)
    return stamps


def _pct(sorted_values: list[float], q: float) -> float:
    return sorted_values[min(len(sorted_values) - 1, int(q * len(sorted_values)))]


def summarize(stamps_ns: list[int], warmup: int = 100) -> dict[str, float]:
    """Achieved period p50/p99/max and period error p99/max [ms], after ``warmup`` ticks."""
    periods = sorted([(b - a) / 1e6 for a, b in itertools.pairwise(stamps_ns)][warmup:])
    if len(periods) < 100:
        raise RuntimeError(f"only {len(periods)} periods after a warm-up of {warmup}: use a longer --duration")
    errors = sorted(abs(p - PERIOD_NS / 1e6) for p in periods)
    late = (stamps_ns[-1] - stamps_ns[warmup]) / 1e6 - (len(stamps_ns) - 1 - warmup) * PERIOD_NS / 1e6
    return {"periods": float(len(periods)), "p50_ms": _pct(periods, 0.5), "p99_ms": _pct(periods, 0.99),
            "max_ms": periods[-1], "min_ms": periods[0], "err_p99_ms": _pct(errors, 0.99),
            "err_max_ms": errors[-1], "drift_ms": late}


def main(argv: list[str] | None = None) -> int:
    """Run and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--duration", type=float, default=60.0, help="seconds of free-run (default 60)")
    ap.add_argument("--executor", choices=EXECUTOR_KINDS, default=DEFAULT_EXECUTOR,
                    help=f"executor kind (default {DEFAULT_EXECUTOR})")
    ap.add_argument("--timer-spin-us", type=float, default=None, metavar="US",
                    help="lean executor's busy-wait margin before the timer is due (default: empact run "
                    f"--realtime's {FREE_RUN_TIMER_SPIN_US:g} µs with the lean executor; 0 = block in rcl_wait)")
    ap.add_argument("--graph", action="store_true", help="publish the graph's per-tick messages each tick")
    ap.add_argument("--timerslack-us", type=float, default=None, help="set the timer slack [µs] first")
    ap.add_argument("--fifo", type=int, default=None, metavar="PRIO",
                    help="run the spinning thread SCHED_FIFO at this priority (1-99), as a real-time rig would")
    ap.add_argument("--no-floor", action="store_true", help="skip the bare sleep-loop floor")
    ap.add_argument("--domain", type=int, default=None,
                    help="ROS domain id (default: EMPACT_TEST_DOMAIN, ROS_DOMAIN_ID or 1 + pid %% 100)")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    args = ap.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    domain = args.domain
    if domain is None:
        env = os.environ.get("EMPACT_TEST_DOMAIN") or os.environ.get("ROS_DOMAIN_ID")
        domain = int(env) if env else 1 + os.getpid() % 100
    if args.timerslack_us is not None:
        set_timerslack(round(args.timerslack_us * 1e3))
    if args.fifo is not None:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.fifo))
    spin_us = args.timer_spin_us
    if spin_us is None:
        spin_us = FREE_RUN_TIMER_SPIN_US if args.executor == "lean" else 0.0
    results: dict[str, dict[str, float]] = {}
    results[args.executor] = summarize(run(args.duration, executor_kind=args.executor, graph=args.graph,
                                           domain_id=domain, timer_spin_us=spin_us))
    if not args.no_floor:
        results["sleep-floor"] = summarize(sleep_floor(args.duration))
    settings = {"executor": args.executor, "timer_spin_us": spin_us, "graph": args.graph, "duration_s": args.duration,
                "timerslack_us": args.timerslack_us, "fifo": args.fifo}
    if args.json:
        print(json.dumps({"settings": settings, "results": results}))
        return 0
    slack = "default" if args.timerslack_us is None else f"{args.timerslack_us:g} µs"
    sched = "SCHED_OTHER" if args.fifo is None else f"SCHED_FIFO {args.fifo}"
    print(f"free-run 1 kHz, {args.duration:g} s each, graph messages {args.graph}, timer slack {slack}, {sched}, "
          f"timer spin {spin_us:g} µs")
    print(f"{'loop':<12} {'period p50':>10} {'p99':>8} {'max':>8} {'err p99':>8} {'err max':>8} {'drift':>8}  [ms]")
    for name, r in results.items():
        print(f"{name:<12} {r['p50_ms']:>10.4f} {r['p99_ms']:>8.4f} {r['max_ms']:>8.3f} {r['err_p99_ms']:>8.4f} "
              f"{r['err_max_ms']:>8.3f} {r['drift_ms']:>8.2f}")
    err = results[args.executor]["err_p99_ms"]
    print(f"{args.executor}: p99 period error {err:.4f} ms {'meets' if err <= 0.2 else 'MISSES'} the ≤ 0.2 ms "
          f"target; drift = wall time of the run minus its ticks × 1 ms (missed ticks)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
