"""``empact run``: a scenario through the full ROS graph, recorded to an MCAP bag."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

__all__ = ["register"]


def _cmd_run(args: argparse.Namespace) -> int:
    from empact_ws.graph import GraphOptions, run_graph

    opts = GraphOptions(
        scenario=args.scenario, case=args.case, config=args.config, bag=args.bag, duration_s=args.duration,
        seed=args.seed, lockstep=not args.realtime, processes=args.processes, executor=args.executor,
        timer_spin_us=args.timer_spin_us,
        domain_id=args.domain, discovery=args.discovery, progress=not args.no_progress,
        lockstep_timeout_s=args.lockstep_timeout,
    )
    result = run_graph(opts)
    figures = {"bag": str(result.bag), "sim_s": round(result.sim_s, 6), "wall_s": round(result.wall_s, 3),
               "real_time_factor": round(result.real_time_factor, 3), "samples": result.samples,
               "recorded_messages": result.recorded}
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        print(f"{args.scenario}: {result.sim_s:.3f} s sim in {result.wall_s:.1f} s wall "
              f"(real-time factor {result.real_time_factor:.2f}); bag {result.bag}", file=sys.stderr)
    return 0


def register(subparsers: Any) -> None:
    """Add ``run``."""
    p = subparsers.add_parser(
        "run", help="run a scenario through the ROS graph and record a bag",
        description="Bring up plant, K1, K2, K3, the scenario's source (scenario script, or strategy + driver "
        "of a drive cycle) and the recorder; run in lockstep (deterministic, as fast as the graph allows) or "
        "free-run at 1 kHz wall clock; record every topic to a rosbag2/MCAP bag. Ctrl-C stops cleanly and "
        "leaves a valid bag.",
        epilog="Scenarios: the names shipped in empact_ws/scenarios (ftp72, audi-a3, disturbance, shift, "
        "shift-rig, switching) or a YAML file of the same format. The open-loop validation run of §3.5 commands "
        "the servo torques directly, without K1-K3, so it runs on the plant core: empact plant validate.")
    p.add_argument("scenario", help="scenario name or YAML file")
    p.add_argument("--case", help="case of a multi-case scenario (default: the first)")
    p.add_argument("--config", help="plant parameter set (rig-p2, rig-p1, audi-a3) or YAML; default: the scenario's")
    p.add_argument("--bag", type=Path, help="bag directory to create (default: bags/<scenario>_<time>)")
    p.add_argument("--duration", type=float, metavar="S", help="sim time to run [s] (default: the scenario's)")
    p.add_argument("--seed", type=int, help="sensor-noise seed (default: the scenario's)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--lockstep", action="store_true", default=True,
                      help="plant waits for every answer each sample (default)")
    mode.add_argument("--realtime", action="store_true", help="free-run: plant steps on a 1 kHz wall-clock timer")
    p.add_argument("--processes", action="store_true", help="one process per node over DDS (default: one process)")
    p.add_argument("--executor", choices=("lean", "single"), default="lean",
                   help="executor of the in-process graph (default: lean)")
    p.add_argument("--timer-spin-us", type=float, metavar="US",
                   help="lean executor: busy-wait this long before a timer is due, for punctual 1 kHz ticks "
                   "(default: 600 with --realtime, 0 in lockstep)")
    p.add_argument("--domain", type=int, help="ROS domain id (default: $ROS_DOMAIN_ID or 0)")
    p.add_argument("--discovery", choices=("localhost", "subnet"), default="localhost",
                   help="DDS discovery range (default: localhost)")
    p.add_argument("--lockstep-timeout", type=float, default=30.0, metavar="S",
                   help="wall time an answer may take before the run fails (default: 30)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the run's figures as JSON")
    p.set_defaults(func=_cmd_run)
