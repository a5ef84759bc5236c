"""All speed figures of SPEC §10 in one run, for this machine, with the messaging floor beside them (issue 8).

In order (each can be skipped or shortened):

1. plant core: one 1 ms ``Plant.step`` (command in, Measurement + GroundTruth out), median and p99;
2. batch runner: wall time of the FTP72 cycle through :func:`empact_ws.run.batch.run_case` (plant core, K1–K3,
   strategy + driver, recording into a RunLog; no ROS), the whole 1369 s cycle unless ``--batch-duration``;
3. the messaging floor: the graph's per-tick message pattern with no work attached through a bare
   wait-set loop, and through the lean executor (``bench_messaging.py``), measured in this same run;
4. the full graph in lockstep with recording (``empact run ftp72 --duration 120``: plant, K1, K2, K3,
   source and recorder on the lean executor in one process, bag written): real-time factor of the whole
   run (bring-up included) and of the stepping alone (first to last sample), its mean tick, and the ratio
   graph tick / floor tick; ``--graph-full`` adds the whole cycle;
5. free-run: a 1 kHz steady-clock timer under the lean executor with ``empact run --realtime``'s busy-wait
   margin, publishing the graph's messages (``bench_freerun.py``): period p50 / p99 / max and p99 period
   error over ``--freerun-duration`` s (default 60), beside a bare sleep loop's (the machine's floor).

Prints a table with the targets and one JSON line (``--json-only`` prints just the JSON line).

    .venv/bin/python bench/bench_all.py [--batch-duration S] [--graph-duration 120] [--graph-full]
        [--freerun-duration 60] [--floor-ticks 3000] [--plant-steps 20000] [--skip plant,batch,floor,graph,freerun]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

__all__ = ["bench_batch", "bench_floor", "bench_freerun", "bench_graph", "bench_plant", "main"]

FTP72_S = 1369.0
"""Length of the FTP72 cycle [s] (the ftp72 scenario's duration_s)."""

PARTS = ("plant", "batch", "floor", "graph", "freerun")


def _domain() -> int:
    env = os.environ.get("EMPACT_TEST_DOMAIN") or os.environ.get("ROS_DOMAIN_ID")
    return int(env) if env else 1 + os.getpid() % 100


def _pct(values: list[float], q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, int(q * len(s)))]


def bench_plant(steps: int = 20000, config: str = "rig-p2") -> dict[str, float]:
    """Median and p99 [µs] of one ``Plant.step`` on a slow shift (bench_plant_step.py's run)."""
    from bench_plant_step import _run

    from empact_plant.model import OperatingPoint, Plant
    from empact_plant.params import load_params

    plant = Plant(load_params(config), seed=0)
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    _run(plant, hold, 500, arrays=False)  # JIT warm-up
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    t = list(_run(plant, hold, steps, arrays=False))
    return {"steps": float(steps), "median_us": statistics.median(t), "p99_us": _pct(t, 0.99)}


def bench_batch(duration_s: float | None = None, scenario: str = "ftp72") -> dict[str, float]:
    """Wall and CPU time [s] of one batch case (setup included), µs per simulated 1 ms step (setup left
    out), and the full-cycle wall time that gives (setup + steps × 1 369 000), exact when the slice is the cycle."""
    from empact_plant.params import load_params
    from empact_ws.run.batch import run_case
    from empact_ws.scenario import load_scenario

    sc = load_scenario(scenario)
    case = dict(sc["cases"][0])
    if duration_s is not None:
        case["duration_s"] = float(duration_s)
    params = load_params(sc["config"])
    seed = int(sc.get("seed") or 0)
    run_case(params, {**case, "duration_s": 0.002}, seed=seed, progress=False)  # imports and JIT warm-up
    w0 = time.perf_counter()
    run_case(params, {**case, "duration_s": 0.002}, seed=seed, progress=False)  # setup alone (settle, tables)
    setup = time.perf_counter() - w0
    w0, c0 = time.perf_counter(), time.process_time()
    log, _ = run_case(params, case, seed=seed, progress=False)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    sim = float(log["/empact/measurement"]["stamp_ns"].size) * 1e-3
    per_step = (wall - setup) / sim * 1e-3 if sim else 0.0
    return {"sim_s": sim, "wall_s": wall, "cpu_s": cpu, "setup_s": setup, "us_per_step": per_step * 1e6,
            "full_cycle_wall_s_est": setup + per_step * FTP72_S * 1e3 if sim else 0.0}


def bench_floor(ticks: int = 3000, warmup: int = 200, kinds: tuple[str, ...] = ("lean",)
                ) -> dict[str, dict[str, float]]:
    """The messaging floor (bare wait-set loop) and each executor of ``kinds`` on the same pattern [µs per tick],
    the floor first, in one sitting."""
    from bench_messaging import run_variant, summarize, tick_durations_us

    out = {}
    for variant in ("floor", *kinds):
        run = run_variant(variant, ticks, _domain())
        out[variant] = summarize(tick_durations_us(run["stamps_ns"], warmup))
    return out


def bench_graph(duration_s: float, scenario: str = "ftp72", executor: str = "lean") -> dict[str, float]:
    """``empact run <scenario> --duration S --executor K`` in lockstep with recording, timed from outside and
    per sample."""
    from empact_plant import runner as runner_mod
    from empact_ws.run.graph import GraphOptions, run_graph

    marks: list[float] = []
    first, advance = runner_mod.PlantRunner.first, runner_mod.PlantRunner.advance

    def timed_first(self: Any) -> Any:
        marks.append(time.perf_counter())
        return first(self)

    def timed_advance(self: Any) -> Any:
        out = advance(self)
        marks.append(time.perf_counter())
        return out

    tmp = Path(tempfile.mkdtemp(prefix="empact_bench_"))
    runner_mod.PlantRunner.first, runner_mod.PlantRunner.advance = timed_first, timed_advance  # type: ignore[method-assign]
    try:
        w0, c0 = time.perf_counter(), time.process_time()
        res = run_graph(GraphOptions(scenario=scenario, bag=tmp / "bag", duration_s=duration_s, progress=False,
                                     executor=executor))
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        bag_bytes = sum(f.stat().st_size for f in (tmp / "bag").rglob("*") if f.is_file())
    finally:
        runner_mod.PlantRunner.first, runner_mod.PlantRunner.advance = first, advance  # type: ignore[method-assign]
        shutil.rmtree(tmp, ignore_errors=True)
    steps = len(marks) - 1
    stepping = marks[-1] - marks[0] if steps > 0 else float("nan")
    recorded = res.recorded.get("/empact/measurement", 0)
    if recorded != res.samples:
        raise RuntimeError(f"graph: recorder took {recorded} measurements of {res.samples} published")
    return {"sim_s": res.sim_s, "wall_s": wall, "cpu_s": cpu, "rtf_run": res.sim_s / wall,
            "rtf_stepping": steps * 1e-3 / stepping, "mean_tick_us": stepping / steps * 1e6,
            "bring_up_s": marks[0] - w0 if marks else float("nan"), "bag_bytes": float(bag_bytes),
            "recorded_messages": float(sum(res.recorded.values()))}


def bench_freerun(duration_s: float = 60.0, executor: str = "lean", *, floor: bool = True) -> dict[str, float]:
    """Free-run 1 kHz timer under ``executor`` (the lean one with ``empact run --realtime``'s busy-wait margin),
    publishing the graph's per-tick messages: period p50/p99/max, p99 error [ms]; with ``floor`` also the
    same figures of a bare sleep loop (the machine's floor) as ``floor_*``."""
    from bench_freerun import run, sleep_floor, summarize

    from empact_ws.run.graph import FREE_RUN_TIMER_SPIN_US

    spin = FREE_RUN_TIMER_SPIN_US if executor == "lean" else 0.0
    out = summarize(run(duration_s, executor_kind=executor, graph=True, domain_id=_domain(), timer_spin_us=spin))
    out["timer_spin_us"] = spin
    if floor:
        out.update({f"floor_{k}": v for k, v in summarize(sleep_floor(duration_s)).items()})
    return out


def _pooled(runs: list[dict[str, float]]) -> dict[str, float]:
    """The median of each figure over ``runs`` (the rounds of one executor), and the rounds' spread."""
    out = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    out["rounds"] = float(len(runs))
    return out


def _row(name: str, value: str, target: str, ok: bool | None) -> str:
    verdict = "" if ok is None else ("met" if ok else "NOT MET")
    return f"{name:<44} {value:>22}  {target:<18} {verdict}"


GOAL_TICK_RATIO = 1.3
"""SPEC §10's goal for the whole graph's lockstep tick, as a ratio to the messaging floor of the same run."""


def _messaging_rounds(args: argparse.Namespace, kinds: list[str], skip: set[str], log: Any) -> dict[str, Any]:
    """Interleaved rounds: in each, the floor and every executor on the bare pattern, then the graph slice on
    every executor (so a change of machine load hits every kind alike); each graph tick is divided by the
    floor of its own round."""
    floors: list[dict[str, float]] = []
    pattern: dict[str, list[dict[str, float]]] = {k: [] for k in kinds}
    graph: dict[str, list[dict[str, float]]] = {k: [] for k in kinds}
    for r in range(args.rounds):
        order = kinds if r % 2 == 0 else kinds[::-1]
        log(f"round {r + 1}/{args.rounds}: messaging floor and {', '.join(order)} on the bare pattern ...")
        fl = bench_floor(args.floor_ticks, kinds=tuple(order))
        floors.append(fl["floor"])
        for k in order:
            pattern[k].append(fl[k] | {"ratio_to_floor": fl[k]["mean_us"] / fl["floor"]["mean_us"]})
        if "graph" in skip:
            continue
        for k in order:
            log(f"round {r + 1}/{args.rounds}: graph lockstep ftp72 ({args.graph_duration:g} s, recording), {k} ...")
            g = bench_graph(args.graph_duration, executor=k)
            g["floor_mean_us"] = fl["floor"]["mean_us"]
            g["ratio_to_floor"] = g["mean_tick_us"] / fl["floor"]["mean_us"]
            graph[k].append(g)
    out: dict[str, Any] = {"floor": _pooled(floors), "pattern": {k: _pooled(v) for k, v in pattern.items()}}
    if "graph" not in skip:
        out["graph"] = {k: _pooled(v) for k, v in graph.items()}
    if args.graph_full and "graph" not in skip:
        out["graph_full"] = {}
        for k in kinds:
            log(f"graph lockstep ftp72 (whole cycle), {k}, with the floor just before ...")
            floor_us = bench_floor(args.floor_ticks, kinds=())["floor"]["mean_us"]
            g = bench_graph(FTP72_S, executor=k)
            g["floor_mean_us"] = floor_us
            g["ratio_to_floor"] = g["mean_tick_us"] / floor_us
            out["graph_full"][k] = g
    return out


def _freerun_rounds(args: argparse.Namespace, kinds: list[str], log: Any) -> dict[str, Any]:
    """Free-run on every executor, interleaved over the rounds, with the bare sleep loop once per round."""
    runs: dict[str, list[dict[str, float]]] = {k: [] for k in kinds}
    floors: list[dict[str, float]] = []
    for r in range(args.rounds):
        for k in kinds if r % 2 == 0 else kinds[::-1]:
            log(f"round {r + 1}/{args.rounds}: free-run 1 kHz ({args.freerun_duration:g} s), {k} ...")
            runs[k].append(bench_freerun(args.freerun_duration, k, floor=False))
        log(f"round {r + 1}/{args.rounds}: free-run floor (bare sleep loop) ...")
        from bench_freerun import sleep_floor, summarize

        floors.append(summarize(sleep_floor(args.freerun_duration)))
    return {"floor": _pooled(floors), **{k: _pooled(v) for k, v in runs.items()}}


def _print_table(out: dict[str, Any], kinds: list[str]) -> None:
    m = out["machine"]
    print(f"SPEC §10 speed figures on this machine ({m['cpus']} CPUs, load average {m['load_avg_start']:.1f} → "
          f"{m['load_avg_end']:.1f}); medians over {out.get('rounds', 1)} interleaved round(s)")
    print(_row("figure", "measured", "target", None))
    if "plant" in out:
        p = out["plant"]
        print(_row("plant core step (median / p99)", f"{p['median_us']:.1f} / {p['p99_us']:.1f} µs",
                   "≤ 50 µs median", p["median_us"] <= 50.0))
    if "batch" in out:
        b = out["batch"]
        full = b["sim_s"] >= FTP72_S - 1.0
        label = "batch FTP72 wall" if full else f"batch FTP72, {b['sim_s']:g} s slice → full cycle"
        value = f"{b['wall_s']:.1f} s" if full else f"{b['wall_s']:.1f} s → {b['full_cycle_wall_s_est']:.0f} s"
        print(_row(label, value, "≤ 60 s", b["full_cycle_wall_s_est"] <= 60.0))
    msg = out.get("messaging")
    if msg:
        fl = msg["floor"]
        print(_row("messaging floor (bare loop, mean / median)", f"{fl['mean_us']:.0f} / {fl['median_us']:.0f} µs",
                   "per tick", None))
        for k in kinds:
            pt = msg["pattern"][k]
            print(_row(f"  bare pattern, {k} executor", f"{pt['mean_us']:.0f} µs / {pt['ratio_to_floor']:.2f}×",
                       "× floor", None))
        for key, label in (("graph", "graph lockstep ftp72 slice"), ("graph_full", "graph lockstep ftp72 cycle")):
            for k in kinds:
                g = msg.get(key, {}).get(k)
                if g is None:
                    continue
                print(_row(f"{label} ({g['sim_s']:g} s), {k}", f"{g['mean_tick_us']:.0f} µs / "
                           f"{g['ratio_to_floor']:.2f}×", f"≤ {GOAL_TICK_RATIO:g}× floor",
                           g["ratio_to_floor"] <= GOAL_TICK_RATIO))
                print(_row("  RTF stepping / incl. bring-up", f"{g['rtf_stepping']:.2f} / {g['rtf_run']:.2f}",
                           "(this machine)", None))
    if "freerun" in out:
        fr = out["freerun"]
        for k in kinds:
            r = fr[k]
            print(_row(f"free-run 1 kHz, {k}: p99 period error", f"{r['err_p99_ms']:.3f} ms", "≤ 0.2 ms",
                       r["err_p99_ms"] <= 0.2))
        print(_row("  floor (bare sleep loop) p99 error", f"{fr['floor']['err_p99_ms']:.3f} ms", "", None))


def main(argv: list[str] | None = None) -> int:
    """Run the parts and print the table and one JSON line."""
    from empact_msgs_py.executor import EXECUTOR_KINDS

    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--executors", default="events,lean",
                    help=f"comma list of executor kinds to compare ({', '.join(EXECUTOR_KINDS)}; default events,lean)")
    ap.add_argument("--rounds", type=int, default=2, help="interleaved rounds of floor, graph and free-run (default 2)")
    ap.add_argument("--batch-duration", type=float, default=None, help="batch slice [s] (default: the whole cycle)")
    ap.add_argument("--graph-duration", type=float, default=120.0, help="graph slice [s] (default 120)")
    ap.add_argument("--graph-full", action="store_true", help="also run the graph over the whole cycle, per executor")
    ap.add_argument("--freerun-duration", type=float, default=60.0, help="free-run seconds per run (default 60)")
    ap.add_argument("--floor-ticks", type=int, default=3000, help="lockstep ticks of the floor (default 3000)")
    ap.add_argument("--plant-steps", type=int, default=20000, help="plant steps timed (default 20000)")
    ap.add_argument("--skip", default="", help=f"comma list of parts to skip: {', '.join(PARTS)}")
    ap.add_argument("--json-only", action="store_true", help="print only the JSON line")
    args = ap.parse_args(argv)
    skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    unknown = sorted(skip - set(PARTS))
    if unknown:
        ap.error(f"unknown part(s) {unknown}; parts: {', '.join(PARTS)}")
    kinds = [k.strip() for k in args.executors.split(",") if k.strip()]
    bad = sorted(set(kinds) - set(EXECUTOR_KINDS))
    if bad or not kinds:
        ap.error(f"--executors {args.executors!r}: choose from {', '.join(EXECUTOR_KINDS)}")
    if args.rounds < 1:
        ap.error(f"--rounds {args.rounds}: must be >= 1")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(_domain()))
    out: dict[str, Any] = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                                       "load_avg_start": os.getloadavg()[0]},
                           "command": " ".join(["bench/bench_all.py", *(argv if argv is not None else sys.argv[1:])]),
                           "executors": kinds, "rounds": args.rounds}
    log = (lambda *a: None) if args.json_only else (lambda *a: print(*a, file=sys.stderr, flush=True))
    if "plant" not in skip:
        log("plant core step ...")
        out["plant"] = bench_plant(args.plant_steps)
    if "batch" not in skip:
        log(f"batch ftp72 ({args.batch_duration or FTP72_S:g} s) ...")
        out["batch"] = bench_batch(args.batch_duration)
    if "floor" not in skip:
        out["messaging"] = _messaging_rounds(args, kinds, skip, log)
    elif "graph" not in skip:
        ap.error("the graph's figures are ratios to the floor of the same run: do not skip floor without graph")
    if "freerun" not in skip:
        out["freerun"] = _freerun_rounds(args, kinds, log)
    out["machine"]["load_avg_end"] = os.getloadavg()[0]
    if not args.json_only:
        _print_table(out, kinds)
    print(json.dumps(out, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
