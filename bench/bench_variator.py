"""Cost of the variator kernels per call (thesis §3.2; SPEC §10 step budget), a script, not a test.

Times, over states spread across the operating range (r_g 0.4–2.26, belt stretch for ~3–35 kN,
slip −1…+4 %, ω_p 50–400 rad/s, ẋ_p ±4 mm/s):

* ``variator_kernel`` called from an njit loop over scattered states (cold start every call),
* ``variator_kernel_warm`` along a smooth run sampled every 0.1 ms, warm-started with the previous
  T_p,i, as the plant's sub-steps call it (the number that counts), and the cold kernel on that run,
* ``clamping_kernel`` alone from an njit loop (one clamping evaluation; the variator needs 2–8),
* ``variator_kernel`` called from Python (includes the dispatcher overhead),
* ``clamping_exact`` (the scipy reference) for scale.

Per-call times are batch means over blocks of calls (timer resolution); the script prints the median
and p99 over blocks, in µs.

    .venv/bin/python bench/bench_variator.py [--states 2000] [--blocks 200] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import numpy.typing as npt
from numba import njit

from empact_plant.clamping import CL_N, clamping_exact, clamping_kernel, pack_clamping_params
from empact_plant.geometry import positions_from_ratio, radii
from empact_plant.params import load_params
from empact_plant.variator import (
    VO_LOOP_SLOPE,
    VO_N,
    VO_T_P_I,
    pack_variator_params,
    variator_kernel,
    variator_kernel_warm,
)


@njit(cache=True)
def _loop_variator(vp: npt.NDArray[np.float64], states: npt.NDArray[np.float64],
                   out: npt.NDArray[np.float64]) -> float:
    acc = 0.0
    for i in range(states.shape[0]):
        s = states[i]
        variator_kernel(vp, s[0], s[1], s[2], s[3], s[4], out)
        acc += out[0]
    return acc


@njit(cache=True)
def _loop_warm(vp: npt.NDArray[np.float64], states: npt.NDArray[np.float64],
               out: npt.NDArray[np.float64]) -> float:
    acc = 0.0
    for i in range(states.shape[0]):
        s = states[i]
        variator_kernel_warm(vp, s[0], s[1], s[2], s[3], s[4], out[3], out[21], out)   # VO_T_P_I, VO_LOOP_SLOPE
        acc += out[0]
    return acc


@njit(cache=True)
def _loop_clamping(cp: npt.NDArray[np.float64], states: npt.NDArray[np.float64],
                   out: npt.NDArray[np.float64]) -> float:
    acc = 0.0
    for i in range(states.shape[0]):
        s = states[i]
        clamping_kernel(cp, s[0], s[1], s[5], s[3], out)
        acc += out[0]
    return acc


def _states(n: int, seed: int) -> npt.NDArray[np.float64]:
    """Rows [x_p, x_s, ẋ_p, ω_p, ω_s, T_p,i] across the operating range."""
    g = load_params("rig-p2").geometry
    rng = np.random.default_rng(seed)
    r_g = rng.uniform(0.4, 2.26, n)
    x_p, x_s = positions_from_ratio(g, r_g)
    x_s = np.asarray(x_s) - rng.uniform(5e-6, 5e-5, n)
    R_p, R_s = radii(g, x_p, x_s)
    nu = rng.uniform(-0.01, 0.04, n)
    omega_p = rng.uniform(50.0, 400.0, n)
    omega_s = (1.0 - nu) * R_p * omega_p / R_s
    return np.column_stack([x_p, x_s, rng.uniform(-4e-3, 4e-3, n), omega_p, omega_s,
                            rng.uniform(-50.0, 200.0, n)])


def _trajectory(n: int) -> npt.NDArray[np.float64]:
    """Rows as in :func:`_states` along a smooth run sampled every 0.1 ms (10 sub-steps per 1 ms step)."""
    g = load_params("rig-p2").geometry
    t = np.arange(n) * 1e-4
    r_g = 1.33 + 0.9 * np.sin(2 * np.pi * t / 0.5)
    x_p, x_s = positions_from_ratio(g, r_g)
    x_s = np.asarray(x_s) - (2.5e-5 + 1.5e-5 * np.sin(2 * np.pi * t / 0.13))
    R_p, R_s = radii(g, x_p, x_s)
    nu = 0.012 + 0.015 * np.sin(2 * np.pi * t / 0.07)
    omega_p = 200.0 + 100.0 * np.sin(2 * np.pi * t / 0.3)
    omega_s = (1.0 - nu) * R_p * omega_p / R_s
    return np.column_stack([x_p, x_s, 2e-3 * np.cos(2 * np.pi * t / 0.5), omega_p, omega_s, 0.0 * t])


def _blocks(fn: object, blocks: int, calls: int) -> npt.NDArray[np.float64]:
    times = np.empty(blocks)
    for b in range(blocks):
        t0 = time.perf_counter_ns()
        fn()  # type: ignore[operator]
        times[b] = (time.perf_counter_ns() - t0) / 1e3 / calls
    return times


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=2000)
    ap.add_argument("--blocks", type=int, default=200)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    p = load_params("rig-p2")
    vp = pack_variator_params(p.geometry, p.belt, p.traction)
    cp = pack_clamping_params(p.geometry, p.belt)
    states = _states(args.states, seed=0)
    vout = np.empty(VO_N)
    cout = np.empty(CL_N)
    _loop_variator(vp, states[:2], vout)   # compile
    _loop_clamping(cp, states[:2], cout)
    assert (VO_T_P_I, VO_LOOP_SLOPE) == (3, 21)
    traj = _trajectory(args.states)
    _loop_warm(vp, traj[:2], vout)
    n = states.shape[0]

    def py_loop() -> None:
        for s in states[:200]:
            variator_kernel(vp, s[0], s[1], s[2], s[3], s[4], vout)

    def exact_loop() -> None:
        for s in states[:5]:
            clamping_exact(p.geometry, p.belt, s[0], s[1], s[5], s[3])

    results = {
        "variator_kernel_njit_us": _blocks(lambda: _loop_variator(vp, states, vout), args.blocks, n),
        "variator_kernel_warm_njit_us": _blocks(lambda: _loop_warm(vp, traj, vout), args.blocks, n),
        "variator_kernel_cold_same_run_us": _blocks(lambda: _loop_variator(vp, traj, vout), args.blocks, n),
        "clamping_kernel_njit_us": _blocks(lambda: _loop_clamping(cp, states, cout), args.blocks, n),
        "variator_kernel_from_python_us": _blocks(py_loop, max(args.blocks // 4, 5), 200),
        "clamping_exact_us": _blocks(exact_loop, 5, 5),
    }
    summary = {k: {"median": float(np.median(v)), "p99": float(np.percentile(v, 99))} for k, v in results.items()}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{'per call':34s} {'median µs':>10s} {'p99 µs':>10s}")
        for k, v in summary.items():
            print(f"{k:34s} {v['median']:10.3f} {v['p99']:10.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
