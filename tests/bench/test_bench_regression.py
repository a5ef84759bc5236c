"""Gross speed regressions (issue 8): short runs of the bench/ measurements against bench/baseline.json.

Not a speed target (those live in bench/bench_all.py, which prints them): a figure fails only when it is
``FACTOR`` times worse than the recorded one, which no load on a shared 2-core machine explains but a
lost JIT, a debug executor or an accidental O(n²) does. Every figure is printed, pass or fail.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench"
sys.path.insert(0, str(BENCH))

FACTOR = 3.0
"""How much worse than the baseline a figure may be before the test fails."""
BASELINE: dict[str, Any] = json.loads((BENCH / "baseline.json").read_text())


def _check(capsys: pytest.CaptureFixture[str], name: str, value: float, *, higher_is_better: bool = False) -> None:
    base = float(BASELINE["figures"][name])
    limit = base / FACTOR if higher_is_better else base * FACTOR
    ok = value >= limit if higher_is_better else value <= limit
    with capsys.disabled():
        print(f"\nbench {name}: {value:.3g} (baseline {base:.3g}, fails {'below' if higher_is_better else 'above'} "
              f"{limit:.3g}) {'ok' if ok else 'REGRESSION'}")
    assert ok, f"{name} = {value:.3g}: more than {FACTOR:g}x worse than the baseline {base:.3g} (bench/baseline.json)"


def test_plant_step(capsys: pytest.CaptureFixture[str]) -> None:
    from bench_all import bench_plant

    _check(capsys, "plant_step_median_us", bench_plant(steps=3000)["median_us"])


def test_batch_runner_step(capsys: pytest.CaptureFixture[str]) -> None:
    from bench_all import bench_batch

    _check(capsys, "batch_ftp72_us_per_step", bench_batch(duration_s=20.0)["us_per_step"])


@pytest.mark.ros
def test_messaging_floor_and_lean_executor(ros_domain: int, capsys: pytest.CaptureFixture[str]) -> None:
    from bench_all import bench_floor

    floor = bench_floor(ticks=1500)
    _check(capsys, "lean_tick_median_us", floor["lean"]["median_us"])
    _check(capsys, "floor_tick_median_us", floor["floor"]["median_us"])


@pytest.mark.ros
def test_graph_lockstep_with_recording(ros_domain: int, capsys: pytest.CaptureFixture[str]) -> None:
    from bench_all import bench_graph

    _check(capsys, "graph_ftp72_rtf_stepping", bench_graph(10.0)["rtf_stepping"], higher_is_better=True)
