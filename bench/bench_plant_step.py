"""Benchmark: one 1 ms plant step (SPEC §10: ≤ 50 µs median on the 2-core machine).

Prints the median and p99 of ``Plant.step`` (command in, Measurement + GroundTruth out) and of the
array path ``Plant.step_arrays``, over a shifting run at 150 rad/s (the validation-3.9 conditions).

    .venv/bin/python bench/bench_plant_step.py [--steps N] [--config rig-p2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from empact_plant.model import OperatingPoint, Plant, PlantCommand
from empact_plant.params import load_params


def _run(plant: Plant, hold: PlantCommand, steps: int, *, arrays: bool) -> np.ndarray:
    times = np.empty(steps)
    for k in range(steps):
        # A slow shift back and forth so that friction, slip and clamping all move.
        T_mp = hold.T_mp + 1.0 * np.sin(2 * np.pi * 0.5 * k * 1e-3)
        t0 = time.perf_counter_ns()
        if arrays:
            plant.step_arrays(T_mp, hold.T_ms, hold.T_S1, hold.T_S2, True)
        else:
            plant.step(PlantCommand(T_mp=T_mp, T_ms=hold.T_ms, T_S1=hold.T_S1, T_S2=hold.T_S2))
        times[k] = (time.perf_counter_ns() - t0) * 1e-3
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--config", default="rig-p2")
    args = parser.parse_args()
    plant = Plant(load_params(args.config), seed=0)
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    _run(plant, hold, 500, arrays=False)  # JIT warm-up (numba cache)
    for label, arrays in (("Plant.step (messages)", False), ("Plant.step_arrays", True)):
        hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
        t = _run(plant, hold, args.steps, arrays=arrays)
        print(f"{label:24s} median {np.median(t):6.1f} us   p99 {np.percentile(t, 99):6.1f} us   "
              f"({args.steps} steps of 1 ms, n_sub = {plant.n_sub})")


if __name__ == "__main__":
    main()
