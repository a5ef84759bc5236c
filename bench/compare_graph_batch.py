"""Graph run vs batch run of the same case: timing and message-for-message equality (issue 8 guard).

Runs a scenario's first case for ``duration`` seconds through the batch runner (no ROS) and through the
graph in lockstep with recording (``empact run``), reads the bag back, and prints per topic the message
counts and the largest absolute difference of any field. A speed change must leave every difference at
exactly 0.0; the exit status is 1 otherwise.

    .venv/bin/python bench/compare_graph_batch.py ftp72 10
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from empact_plant.params import load_params
from empact_ws.bag import read_bag
from empact_ws.run.batch import run_case
from empact_ws.run.graph import GraphOptions, run_graph
from empact_ws.scenario import load_scenario


def main(argv: list[str] | None = None) -> int:
    """Run both, compare, print."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("scenario")
    ap.add_argument("duration", type=float)
    args = ap.parse_args(argv)
    sc = load_scenario(args.scenario)
    case = dict(sc["cases"][0])
    case["duration_s"] = args.duration
    params = load_params(sc["config"])
    t0 = time.perf_counter()
    log, _ = run_case(params, case, seed=int(sc.get("seed") or 0), progress=False)
    t_batch = time.perf_counter() - t0
    tmp = Path(tempfile.mkdtemp(prefix="empact_cmp_"))
    try:
        t0 = time.perf_counter()
        res = run_graph(GraphOptions(scenario=args.scenario, bag=tmp / "bag", duration_s=args.duration,
                                     progress=False))
        t_graph = time.perf_counter() - t0
        bag = read_bag(tmp / "bag")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"batch wall {t_batch:.2f} s, graph wall {t_graph:.2f} s (RTF {res.real_time_factor:.2f})")
    bad = 0
    for topic, cols in log.items():
        other = bag.get(topic)
        if other is None:
            print(f"{topic}: missing in the bag")
            bad += 1
            continue
        n_a, n_b = len(cols["stamp_ns"]), len(other["stamp_ns"])
        diff = max(float(np.max(np.abs(np.asarray(cols[k], float) - np.asarray(other[k], float)), initial=0.0))
                   for k in cols if k in other) if n_a == n_b else float("nan")
        ok = n_a == n_b and diff == 0.0
        bad += not ok
        print(f"{topic:<40} batch {n_a:>8} graph {n_b:>8} max |diff| {diff}  {'ok' if ok else 'DIFFERENT'}")
    print("graph == batch, bit for bit" if not bad else f"{bad} topic(s) differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
