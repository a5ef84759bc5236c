"""``empact analyze``: the chapter 7 figures of a recorded bag, printed or as JSON, with the report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from empact_msgs_py.strict_json import dumps as json_dumps
from empact_ws.analysis import analyze_bag, format_summary
from empact_ws.analysis.report import write_report
from empact_ws.bag import recover

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add ``analyze`` to the ``empact`` command (api.md §6)."""
    p = subparsers.add_parser("analyze", help="efficiency, power and tracking figures of a recorded bag (§7.3)",
                              description="Read a rosbag2/MCAP bag and print the chapter 7 figures: servo and "
                              "actuation power, η_Empact, tracking errors, CK2 comparison.")
    p.add_argument("bag", type=Path, help="bag directory (or its .mcap file)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    p.add_argument("--report", type=Path, metavar="DIR", help="write PNG panels and index.html into DIR")
    p.add_argument("--config", help="plant parameter set (default: the one named in the bag, else rig-p2)")
    p.add_argument("--recover", action="store_true",
                   help="first check the bag and rebuild it if its recorder was killed or a chunk is corrupt")
    p.set_defaults(func=_cmd_analyze)



def _cmd_analyze(args: argparse.Namespace) -> int:
    if args.recover:  # checks every CRC; rebuilds an unclosed, truncated or corrupt bag from its good chunks
        print(recover(args.bag).summary(), file=sys.stderr)
    summary, series, log = analyze_bag(args.bag, config=args.config)
    if args.report is not None:
        write_report(log, summary, args.report, series=series)
    if args.json:
        print(json_dumps(summary))
    else:
        print(format_summary(summary))
    return 0
