"""``empact reproduce``: measure the results registry and write ``docs/results.md`` (:mod:`empact_ws.results`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from empact_ws.results.registry import REGISTRY
from empact_ws.results.reproduce import ROOT, main_reproduce, measured_text

__all__ = ["register"]


def _cmd(args: argparse.Namespace) -> int:
    only = [k for k in (args.only or "").split(",") if k]
    measured, differs = main_reproduce(Path(args.out), quick=args.quick, only=only, figures=not args.no_figures,
                                       progress=not args.no_progress)
    ran = [r for r in REGISTRY if r.key in measured and (not only or r.key in only)
           and not (args.quick and r.cost == "cycle")]
    met = sum(1 for r in ran if measured[r.key].met)
    print(f"{len(ran)} rows measured, {met} met, {len(ran) - met} missed; {Path(args.out) / 'results.md'} written")
    for key in differs:
        r = next(x for x in REGISTRY if x.key == key)
        m = measured[key]
        print(f"  {key}: {'met' if m.met else 'missed'} although the registry says "
              f"{'met' if r.expect_met else 'missed'} ({measured_text(r, m)}; tolerance {r.check.text})")
    return 1 if args.check and differs else 0


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "reproduce", help="measure every thesis comparison and write docs/results.md",
        description="Run the results registry (empact_ws/results/registry.py): every figure the thesis states "
        "beside the project's measurement of it, its tolerance and whether it is a calibration target or a prediction. "
        "Writes OUT/results.md, OUT/results.json and OUT/figures/.")
    p.add_argument("--out", default=str(ROOT / "docs"), help="output directory (default: the repository's docs/)")
    p.add_argument("--quick", action="store_true",
                   help="only the rows of seconds (plant, loops, rig scripts); drive-cycle rows are carried over "
                   "from OUT/results.json with the commit they were measured on")
    p.add_argument("--only", metavar="KEYS", help="comma list of row keys to measure (others carried over)")
    p.add_argument("--check", action="store_true",
                   help="exit 1 if a row is met that the registry says is missed, or the other way round")
    p.add_argument("--no-figures", action="store_true", help="write no figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=_cmd)
