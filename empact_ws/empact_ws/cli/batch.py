"""``empact batch``: run a scenario with the plant core and the controllers, no ROS (:mod:`empact_ws.run.batch`)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from empact_msgs_py.strict_json import dumps as json_dumps
from empact_ws.errors import ConfigError
from empact_ws.run.batch import run_scenario
from empact_ws.scenario import check_duration

__all__ = ["format_case", "register"]


def _cmd_batch(args: argparse.Namespace) -> int:
    duration = check_duration(args.duration, "--duration", ConfigError)
    out = Path(args.out) if args.out else Path("out") / "batch" / Path(args.scenario).stem
    result = run_scenario(args.scenario, out, progress=not args.no_progress, cases=args.case or None,
                          duration_s=duration, bag=Path(args.bag) if args.bag else None)
    if args.json:
        print(json_dumps(result))
        return 0
    print(f"scenario {result['scenario']}: {len(result['cases'])} case(s), written to {out}")
    for name, s in result["cases"].items():
        for line in format_case(name, s):
            print(line)
    return 0


def format_case(name: str, s: Mapping[str, Any]) -> list[str]:
    """The text lines of one case's summary (``empact batch``, and ``empact run`` for a rig script)."""
    if "phases" not in s:  # a drive cycle
        return [f"  {name}: speed within 2 km/h {s['speed_within_2kmh_pct']:.1f} % of the time, engine torque "
                f"p95 {s['engine_torque_p95_Nm']:.0f} N·m, mean P_mp {s['mean_P_mp_W']:.1f} W, mean P_ms "
                f"{s['mean_P_ms_W']:.1f} W, max |e_θmp| {s['max_abs_e_theta_mp_rad']:.2f} rad "
                f"({s['wall_s']:.0f} s wall)"]
    lines = [f"  {name}: slip peak {s['slip_peak'] * 100:.2f} %, max |e_θmp| "
             f"{s['max_abs_e_theta_mp_rad']:.3f} rad, servo power peak {s['P_servo_peak_W']:.0f} W"]
    for p in s["phases"]:
        if p["kind"] == "load":
            back = p["time_back_0p5pct_s"]
            back_text = f"in {back:.3f} s" if math.isfinite(back) else "not by the end of its window"
            lines.append(f"    {p['label']}: peak {p['slip_peak'] * 100:.2f} %, back within 0.5 % {back_text}, "
                         f"below 3 % after {p['time_below_3pct_s']:.3f} s")
        else:
            lines.append(f"    {p['label']}: max |e_θmp| {p['max_abs_e_theta_mp_rad']:.3f} rad, "
                         f"slip peak {p['slip_peak'] * 100:.2f} %, power peak {p['P_servo_peak_W']:.0f} W")
    return lines


def register(subparsers: Any) -> None:
    """Add ``batch <name|file> [--json] [--out DIR] [--case C] [--duration S] [--bag B]``."""
    p = subparsers.add_parser(
        "batch", help="run a scenario with the plant core and controllers (no ROS)",
        description="Run every case of a scenario at 1 kHz with the plant core, K1, K2, K3 and the scenario's "
        "source, in the graph's lockstep order but without ROS; write summary.json (the figures of every case) "
        "and one PNG figure per case to --out.")
    p.add_argument("scenario", help="scenario name (disturbance, shift, shift-rig, switching, ...) or YAML file")
    p.add_argument("--json", action="store_true", help="print the JSON summary on stdout")
    p.add_argument("--out", metavar="DIR", help="output directory: summary.json (every case's figures) and one "
                   "PNG figure per case, <case>.png (default out/batch/<name>)")
    p.add_argument("--case", action="append", help="run only this case (repeatable)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--duration", type=float, metavar="S",
                   help="run every case for S seconds of sim time, as `empact run --duration` does (default: the "
                   "scenario's duration_s, or until its source is done)")
    p.add_argument("--bag", help="also write the run as a bag (one per case under it if several)")
    p.set_defaults(func=_cmd_batch)
