"""``empact run``: a scenario through the full ROS graph, recorded to an MCAP bag.

A rig-script scenario (disturbance, shift, shift-rig, switching) is then read back from the bag and
summarized as ``empact batch`` summarizes it (:mod:`empact_ws.analysis.bag_summary`): ``summary.json`` and
``<case>.png`` in ``--out`` (default ``<bag>-summary`` beside the bag).

ROS-free like every module the ``empact`` command imports for its ``--help``: the graph
(:mod:`empact_ws.run.graph`, rclpy and the nodes) is imported when ``empact run`` runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from empact_msgs_py.strict_json import dumps as json_dumps
from empact_msgs_py.topics import MEASUREMENT
from empact_plant.params import PARAMETER_SETS
from empact_ws.analysis.bag_summary import RIG_SCRIPT, summarize_bag
from empact_ws.cli.batch import format_case
from empact_ws.errors import ConfigError
from empact_ws.scenario import shipped_scenarios

__all__ = ["register"]


def _summary_dir(args: argparse.Namespace, bag: Path) -> Path:
    """Where the summary goes: ``--out``, else ``<bag>-summary`` beside the bag."""
    return Path(args.out) if args.out is not None else bag.with_name(f"{bag.name}-summary")


def _cmd_run(args: argparse.Namespace) -> int:
    from empact_ws.run.graph import GraphOptions, run_graph, scenario_case  # noqa: PLC0415 — rclpy and the nodes are heavy: a run needs them, --help and the ROS-free commands do not

    opts = GraphOptions(
        scenario=args.scenario, case=args.case, config=args.config, bag=args.bag, duration_s=args.duration,
        seed=args.seed, lockstep=not args.realtime, processes=args.processes, executor=args.executor,
        timer_spin_us=args.timer_spin_us,
        domain_id=args.domain, discovery=args.discovery, progress=not args.no_progress,
        lockstep_timeout_s=args.lockstep_timeout, input_policy=args.input_policy,
    )
    # what to summarize is known before the run, so a bad --out fails before anything is recorded
    scenario, case = scenario_case(opts)
    kind = case["source"].get("kind")
    if args.out is not None and kind != RIG_SCRIPT:
        raise ConfigError(f"--out {args.out}: summaries are written for {RIG_SCRIPT} scenarios; scenario "
                          f"{scenario['name']} is a {kind}: use `empact analyze BAG --report DIR`")
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        raise ConfigError(f"--out {args.out}: exists and is not a directory")
    result = run_graph(opts)
    if result.bag is None:  # a graph run always records; this keeps the types honest
        raise ConfigError(f"scenario {scenario['name']}: the run recorded no bag")
    summary: dict[str, Any] | None = None
    out: Path | None = None
    notes: list[str] = []
    if kind != RIG_SCRIPT:
        notes.append(f"drive cycle: its figures come from `empact analyze {result.bag}` (--report DIR for the panels)")
    elif result.interrupted or not result.samples:
        notes.append(f"interrupted: no summary written (the bag is valid: `empact analyze {result.bag}`)")
    else:
        out = _summary_dir(args, result.bag)
        summary = summarize_bag(result.bag, scenario, case, config=str(opts.config or scenario["config"]),
                                out_dir=out, wall_s=result.wall_s)
    # every sample the plant published should be in the bag; a recorder that fell behind (or was stopped)
    # is said so, not left for the analysis to discover
    lost = max(0, result.samples - result.recorded.get(MEASUREMENT, 0)) if result.recorded else 0
    if lost:
        notes.append(f"warning: the bag lacks {lost} of the {result.samples} measurements "
                     f"the plant published (the recorder fell behind or was stopped)")
    if result.samples_skipped:
        notes.append(f"free-run: the plant could not step in {result.samples_skipped} of "
                     f"its 1 ms periods (a late timer): its sim time fell "
                     f"{result.samples_skipped} ms behind the wall clock")
    if result.kept_out:
        notes.append(f"warning: another graph publishes on this domain; kept out of the "
                     f"bag: {result.kept_out}")
    figures = {"bag": str(result.bag), "sim_s": round(result.sim_s, 6), "wall_s": round(result.wall_s, 3),
               "real_time_factor": round(result.real_time_factor, 3), "samples": result.samples,
               "recorded_messages": result.recorded, "out": None if out is None else str(out),
               "summary": summary, "interrupted": result.interrupted, "measurements_not_recorded": lost,
               "samples_skipped": result.samples_skipped,
               "kept_out": result.kept_out}
    # a run stopped by a signal exits as the shell reports one (128 + signal number), after its bag is closed
    status = 128 + result.signal if result.interrupted else 0
    if args.json:
        print(json_dumps(figures))
        return status
    print(f"{args.scenario}: {result.sim_s:.3f} s sim in {result.wall_s:.1f} s wall "
          f"(real-time factor {result.real_time_factor:.2f}); bag {result.bag}", file=sys.stderr)
    if summary is not None:
        print(f"summary.json and {case['name']}.png written to {out}", file=sys.stderr)
        for line in format_case(case["name"], summary["cases"][case["name"]]):
            print(line, file=sys.stderr)
    for note in notes:
        print(note, file=sys.stderr)
    return status


def register(subparsers: Any) -> None:
    """Add ``run``."""
    p = subparsers.add_parser(
        "run", help="run a scenario through the ROS graph and record a bag",
        description="Bring up plant, K1, K2, K3, the scenario's source (scenario script, or strategy + driver "
        "of a drive cycle) and the recorder; run in lockstep (deterministic, as fast as the graph allows) or "
        "free-run at 1 kHz wall clock; record every topic to a rosbag2/MCAP bag. A rig-script scenario is then read "
        "back from the bag and summarized as `empact batch` summarizes it: summary.json and <case>.png in --out. "
        "Ctrl-C or SIGTERM stops the run "
        "cleanly (every node stopped, the bag closed) and exits with 130 or 143.",
        epilog=f"Scenarios: the names shipped in empact_ws/scenarios ({', '.join(shipped_scenarios())}) or a YAML "
        "file of the same format. Drive cycles (source.kind drive-cycle) get no summary here: "
        "empact analyze BAG [--report DIR]. The open-loop validation run of §3.5 commands the servo torques "
        "directly, without K1-K3, so it runs on the plant core: empact plant validate.")
    p.add_argument("scenario", help="scenario name or YAML file")
    p.add_argument("--case", help="case of a multi-case scenario (default: the first); the summary is of this case")
    p.add_argument("--config", help=f"plant parameter set ({', '.join(PARAMETER_SETS)}) or YAML; "
                   "default: the scenario's")
    p.add_argument("--bag", type=Path, help="bag directory to create (default: bags/<scenario>_<time>)")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="rig-script scenarios: directory for summary.json and <case>.png, the figures of "
                   "`empact batch` (default: <bag>-summary, beside the bag)")
    p.add_argument("--duration", type=float, metavar="S",
                   help="sim time to run [s], finite, at least 1 ms (default: the scenario's)")
    p.add_argument("--seed", type=int, help="sensor-noise seed (default: the scenario's)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--lockstep", action="store_true", default=True,
                      help="plant waits for every answer each sample (default)")
    mode.add_argument("--realtime", action="store_true", help="free-run: plant steps on a 1 kHz wall-clock timer")
    p.add_argument("--processes", action="store_true", help="one process per node over DDS (default: one process)")
    p.add_argument("--executor", choices=("lean", "events", "single"), default="lean",
                   help="executor of every node (default: lean, the project's, which names each message's "
                   "publisher and so keeps a second run on the same domain out; events: rclpy's EventsExecutor, "
                   "faster, for a domain of one run)")
    p.add_argument("--timer-spin-us", type=float, metavar="US",
                   help="lean executor: busy-wait this long before a timer is due, for punctual 1 kHz ticks "
                   "(default: 600 with --realtime, 0 in lockstep)")
    p.add_argument("--domain", type=int, help="ROS domain id (default: $ROS_DOMAIN_ID or 0)")
    p.add_argument("--discovery", choices=("localhost", "subnet"), default="localhost",
                   help="DDS discovery range (default: localhost)")
    p.add_argument("--lockstep-timeout", type=float, default=30.0, metavar="S",
                   help="wall time an answer may take before the run fails (default: 30)")
    p.add_argument("--input-policy", choices=("hold", "stop"), default="hold",
                   help="a node's answer to a bad input message (non-finite, misnamed, out of range, a duplicate): "
                   "hold the last good value, count it and report topic and sender on /diagnostics (default), or "
                   "stop the run with one line naming them (lockstep; free-run always holds)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the run's figures, and the summary, as JSON")
    p.set_defaults(func=_cmd_run)
