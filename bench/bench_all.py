"""All speed figures of SPEC §10 in one run, for this machine, with the messaging floor beside them (issue 8).

In order (each can be skipped or shortened):

1. plant core: one 1 ms ``Plant.step`` (command in, Measurement + GroundTruth out), median and p99;
2. batch runner: wall time of the FTP72 cycle through :func:`empact_ws.batch.run_case` (plant core, K1–K3,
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
    from empact_ws.batch import load_scenario, run_case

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


def bench_floor(ticks: int = 3000, warmup: int = 200) -> dict[str, dict[str, float]]:
    """The messaging floor (bare wait-set loop) and the lean executor on the same pattern [µs per tick]."""
    from bench_messaging import run_variant, summarize, tick_durations_us

    out = {}
    for variant in ("floor", "lean"):
        run = run_variant(variant, ticks, _domain())
        out[variant] = summarize(tick_durations_us(run["stamps_ns"], warmup))
    return out


def bench_graph(duration_s: float, scenario: str = "ftp72") -> dict[str, float]:
    """``empact run <scenario> --duration S`` in lockstep with recording, timed from outside and per sample."""
    from empact_plant import runner as runner_mod
    from empact_ws.graph import GraphOptions, run_graph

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
        res = run_graph(GraphOptions(scenario=scenario, bag=tmp / "bag", duration_s=duration_s, progress=False))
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


def bench_freerun(duration_s: float = 60.0) -> dict[str, float]:
    """Free-run 1 kHz timer under the lean executor with ``empact run --realtime``'s busy-wait margin,
    publishing the graph's per-tick messages: period p50/p99/max, p99 error [ms]; and the same figures of
    a bare sleep loop (the machine's floor) as ``floor_*``."""
    from bench_freerun import run, sleep_floor, summarize

    from empact_ws.graph import FREE_RUN_TIMER_SPIN_US

    out = summarize(run(duration_s, executor_kind="lean", graph=True, domain_id=_domain(),
                        timer_spin_us=FREE_RUN_TIMER_SPIN_US))
    out["timer_spin_us"] = FREE_RUN_TIMER_SPIN_US
    out.update({f"floor_{k}": v for k, v in summarize(sleep_floor(duration_s)).items()})
    return out


def _row(name: str, value: str, target: str, ok: bool | None) -> str:
    verdict = "" if ok is None else ("met" if ok else "NOT MET")
    return f"{name:<44} {value:>22}  {target:<16} {verdict}"


def main(argv: list[str] | None = None) -> int:
    """Run the parts and print the table and one JSON line."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--batch-duration", type=float, default=None, help="batch slice [s] (default: the whole cycle)")
    ap.add_argument("--graph-duration", type=float, default=120.0, help="graph slice [s] (default 120)")
    ap.add_argument("--graph-full", action="store_true", help="also run the graph over the whole cycle")
    ap.add_argument("--freerun-duration", type=float, default=60.0, help="free-run seconds (default 60)")
    ap.add_argument("--floor-ticks", type=int, default=3000, help="lockstep ticks of the floor (default 3000)")
    ap.add_argument("--plant-steps", type=int, default=20000, help="plant steps timed (default 20000)")
    ap.add_argument("--skip", default="", help=f"comma list of parts to skip: {', '.join(PARTS)}")
    ap.add_argument("--json-only", action="store_true", help="print only the JSON line")
    args = ap.parse_args(argv)
    skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    unknown = sorted(skip - set(PARTS))
    if unknown:
        ap.error(f"unknown part(s) {unknown}; parts: {', '.join(PARTS)}")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(_domain()))
    out: dict[str, Any] = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                                       "load_avg_start": os.getloadavg()[0]},
                           "command": " ".join(["bench/bench_all.py", *(argv if argv is not None else sys.argv[1:])])}
    log = (lambda *a: None) if args.json_only else (lambda *a: print(*a, file=sys.stderr, flush=True))
    if "plant" not in skip:
        log("plant core step ...")
        out["plant"] = bench_plant(args.plant_steps)
    if "batch" not in skip:
        log(f"batch ftp72 ({args.batch_duration or FTP72_S:g} s) ...")
        out["batch"] = bench_batch(args.batch_duration)
    if "floor" not in skip:
        log("messaging floor ...")
        out["floor"] = bench_floor(args.floor_ticks)
    if "graph" not in skip:
        log(f"graph lockstep ftp72 ({args.graph_duration:g} s, recording) ...")
        out["graph"] = bench_graph(args.graph_duration)
        if args.graph_full:
            log("graph lockstep ftp72 (whole cycle) ...")
            out["graph_full"] = bench_graph(FTP72_S)
        if "floor" in out:
            out["graph"]["ratio_to_floor"] = out["graph"]["mean_tick_us"] / out["floor"]["floor"]["mean_us"]
    if "freerun" not in skip:
        log(f"free-run 1 kHz ({args.freerun_duration:g} s) ...")
        out["freerun"] = bench_freerun(args.freerun_duration)
    out["machine"]["load_avg_end"] = os.getloadavg()[0]
    if not args.json_only:
        print(f"SPEC §10 speed figures on this machine ({out['machine']['cpus']} CPUs, load average "
              f"{out['machine']['load_avg_start']:.1f} → {out['machine']['load_avg_end']:.1f})")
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
            print(_row("  per simulated 1 ms step", f"{b['us_per_step']:.1f} µs", "≤ 43.8 µs", None))
        if "floor" in out:
            f = out["floor"]
            print(_row("messaging floor (bare loop, mean / median)",
                       f"{f['floor']['mean_us']:.0f} / {f['floor']['median_us']:.0f} µs", "per tick", None))
            print(_row("  same pattern, lean executor (mean)", f"{f['lean']['mean_us']:.0f} µs", "per tick", None))
        for key, label in (("graph", "graph lockstep FTP72 slice"), ("graph_full", "graph lockstep FTP72 cycle")):
            if key in out:
                g = out[key]
                print(_row(f"{label} ({g['sim_s']:g} s), RTF stepping", f"{g['rtf_stepping']:.2f}", "≥ 2 (goal ≥ 3)",
                           g["rtf_stepping"] >= 2.0))
                print(_row("  RTF incl. bring-up / bring-up", f"{g['rtf_run']:.2f} / {g['bring_up_s']:.1f} s", "",
                           None))
                ratio = g.get("ratio_to_floor")
                print(_row("  mean tick / floor tick", f"{g['mean_tick_us']:.0f} µs" +
                           (f" / {ratio:.1f}×" if ratio else ""), "≤ ~2× floor",
                           None if ratio is None else ratio <= 2.0))
        if "freerun" in out:
            r = out["freerun"]
            print(_row("free-run 1 kHz period p50 / p99 / max",
                       f"{r['p50_ms']:.3f} / {r['p99_ms']:.3f} / {r['max_ms']:.2f} ms", "", None))
            print(_row("  p99 period error", f"{r['err_p99_ms']:.3f} ms", "≤ 0.2 ms", r["err_p99_ms"] <= 0.2))
            print(_row("  floor (bare sleep loop) p99 error", f"{r['floor_err_p99_ms']:.3f} ms", "", None))
    print(json.dumps(out, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
