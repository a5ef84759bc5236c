"""Gross speed regressions: short runs of the bench/ measurements, as ratios to the messaging floor measured
in the same test, against bench/baseline.json.

Not a speed target (those live in bench/bench_all.py, which prints them): a ratio fails only when it is
``FACTOR`` times the recorded one, which no machine or load explains — both sides of a ratio slow down
together — but a lost JIT in the plant, a debug executor or an accidental O(n²) does. Every figure is
printed, pass or fail.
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
"""How many times the baseline ratio a figure may be before the test fails."""
BASELINE: dict[str, Any] = json.loads((BENCH / "baseline.json").read_text())

pytestmark = pytest.mark.ros


def _check(capsys: pytest.CaptureFixture[str], name: str, value: float, floor_us: float) -> None:
    base = float(BASELINE["ratios"][name])
    limit = base * FACTOR
    ok = value <= limit
    with capsys.disabled():
        print(f"\nbench {name}: {value:.3g}× the floor ({floor_us:.0f} µs per tick in this test; baseline "
              f"{base:.3g}×, fails above {limit:.3g}×) {'ok' if ok else 'REGRESSION'}")
    assert ok, f"{name} = {value:.3g}× the floor: more than {FACTOR:g}× the baseline {base:.3g}× (bench/baseline.json)"


def test_executors_on_the_bare_pattern(ros_domain: int, capsys: pytest.CaptureFixture[str]) -> None:
    from bench_all import bench_floor

    ticks = bench_floor(ticks=1500, kinds=("lean", "events"))
    floor = ticks["floor"]["median_us"]
    for kind in ("lean", "events"):
        _check(capsys, f"{kind}_pattern_tick", ticks[kind]["median_us"] / floor, floor)


def test_graph_lockstep_with_recording(ros_domain: int, capsys: pytest.CaptureFixture[str]) -> None:
    from bench_all import bench_floor, bench_graph

    floor = bench_floor(ticks=1500, kinds=())["floor"]["mean_us"]
    _check(capsys, "graph_tick", bench_graph(10.0)["mean_tick_us"] / floor, floor)
