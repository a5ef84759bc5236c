"""The scenario summary of a recorded run: the batch runner's ``summary.json`` and figure, from a bag.

``empact batch`` summarizes the RunLog it builds in memory; ``empact run`` records the same messages to a
bag (bit for bit, see ``tests/ros/test_ros_graph.py``), so reading the bag back with
:func:`empact_ws.bag.read_bag` and handing it to the same :func:`empact_ws.batch.summarize` and
:func:`empact_ws.batch.plot_case` gives the batch runner's figures for the same case and duration.

Rig scripts (``source.kind: rig-script``) only: drive cycles are summarized from their bags by
``empact analyze`` (``--report`` for the figures).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from empact_ws.analysis import json_safe
from empact_ws.errors import ScenarioError

__all__ = ["RIG_SCRIPT", "format_case", "summarize_bag"]

RIG_SCRIPT = "rig-script"
"""The ``source.kind`` of the scenarios summarized here."""

_NEEDED = ("/empact/measurement", "/empact/ground_truth", "/empact/references")
"""Topics :func:`empact_ws.batch.summarize` reads."""


def summarize_bag(bag: Path | str, scenario: Mapping[str, Any], case: Mapping[str, Any], *, config: str,
                  out_dir: Path | None = None, wall_s: float | None = None) -> dict[str, Any]:
    """The summary of one recorded case, laid out as ``empact batch`` lays out its ``summary.json``.

    ``scenario`` and ``case`` are as :func:`empact_ws.batch.load_scenario` expands them (a rig-script
    case), ``config`` the plant parameter set the run used. Returns ``{"scenario", "description",
    "config", "bag", "cases": {case name: summary}}``; a figure that is undefined (a slip that never
    comes back within the band in the window: ``inf``) stays a float here. With ``out_dir``, writes
    ``out_dir/summary.json`` (strict JSON: such figures are ``null``) and ``out_dir/<case>.png``.
    """
    from empact_plant.params import load_params
    from empact_ws.bag import read_bag
    from empact_ws.batch import plot_case, summarize
    from empact_ws.sources import make_source

    if case["source"].get("kind") != RIG_SCRIPT:
        raise ScenarioError(f"case {case['name']}: source.kind {case['source'].get('kind')!r}: only {RIG_SCRIPT} "
                            "cases have a scenario summary (drive cycles: `empact analyze`)")
    params = load_params(config)
    source = make_source(params, case)
    phases = source.phases() if hasattr(source, "phases") else []
    log = read_bag(bag, topics=_NEEDED, require=_NEEDED)
    summary = summarize(log, params, phases)
    if wall_s is not None:
        summary["wall_s"] = float(wall_s)
    summary["controller"] = dict(case.get("controller") or {})
    result: dict[str, Any] = {"scenario": scenario["name"], "description": scenario.get("description", ""),
                              "config": config, "bag": str(bag), "cases": {case["name"]: summary}}
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        plot_case(log, params, f"{scenario['name']} / {case['name']}", out_dir / f"{case['name']}.png")
        text = json.dumps(json_safe(result), indent=2, allow_nan=False)
        (out_dir / "summary.json").write_text(text + "\n")
    return result


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


def _s(value: Any, scale: float = 1.0, fmt: str = ".3f") -> str:
    """A figure for a text line: ``value * scale`` in ``fmt`` (``n/a`` for an undefined one)."""
    return format(float(value) * scale, fmt) if _finite(value) else "n/a"


def format_case(name: str, summary: Mapping[str, Any]) -> list[str]:
    """The text lines ``empact batch`` prints for a rig-script case (``summary`` as :func:`summarize_bag`)."""
    lines = [f"  {name}: slip peak {_s(summary['slip_peak'], 100, '.2f')} %, max |e_θmp| "
             f"{_s(summary['max_abs_e_theta_mp_rad'])} rad, servo power peak "
             f"{_s(summary['P_servo_peak_W'], 1, '.0f')} W"]
    for p in summary["phases"]:
        if p["kind"] == "load":
            back = p["time_back_0p5pct_s"]
            back_text = (f"back within 0.5 % in {_s(back)} s" if _finite(back)
                         else "not back within 0.5 % in the window")
            lines.append(f"    {p['label']}: peak {_s(p['slip_peak'], 100, '.2f')} %, {back_text}, "
                         f"below 3 % after {_s(p['time_below_3pct_s'])} s")
        else:
            lines.append(f"    {p['label']}: max |e_θmp| {_s(p['max_abs_e_theta_mp_rad'])} rad, "
                         f"slip peak {_s(p['slip_peak'], 100, '.2f')} %, power peak "
                         f"{_s(p['P_servo_peak_W'], 1, '.0f')} W")
    return lines
