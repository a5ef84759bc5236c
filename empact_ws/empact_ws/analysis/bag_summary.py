"""The scenario summary of a recorded run: the batch runner's ``summary.json`` and figure, from a bag.

``empact batch`` summarizes the RunLog it builds in memory; ``empact run`` records the same messages to a
bag (bit for bit, see ``tests/ros/test_ros_graph.py``), so reading the bag back with
:func:`empact_ws.bag.read_bag` and handing it to the same :func:`empact_ws.analysis.rig.summarize` and
:func:`empact_ws.analysis.plots.plot_case` gives the batch runner's figures for the same case and duration.

Rig scripts (``source.kind: rig-script``) only: drive cycles are summarized from their bags by
``empact analyze`` (``--report`` for the figures).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from empact_msgs_py.strict_json import dumps as json_dumps
from empact_msgs_py.topics import GROUND_TRUTH, MEASUREMENT, REFERENCES
from empact_plant.params import load_params
from empact_ws.analysis.plots import plot_case
from empact_ws.analysis.rig import summarize
from empact_ws.bag import read_bag
from empact_ws.errors import BagError, ScenarioError
from empact_ws.scenario.sources import make_source

__all__ = ["RIG_SCRIPT", "summarize_bag"]

RIG_SCRIPT = "rig-script"
"""The ``source.kind`` of the scenarios summarized here."""

_NEEDED = (MEASUREMENT, GROUND_TRUTH, REFERENCES)
"""Topics :func:`empact_ws.analysis.rig.summarize` reads."""


def on_common_stamps(log: Mapping[str, Mapping[str, Any]], topics: tuple[str, ...] = _NEEDED
                     ) -> tuple[dict[str, dict[str, Any]], dict[str, int]]:
    """``topics`` of ``log`` cut to the samples every one of them has, and how many samples each lacks.

    A lockstep bag has every topic at every sample; a free-run bag can lack a few (a sample the plant
    skipped has no answers, an answer can come after the run stopped), and the summary pairs topics
    sample by sample.
    """
    stamps = [np.asarray(log[t]["stamp_ns"], dtype=np.int64) for t in topics]
    every = stamps[0]
    for st in stamps[1:]:
        every = np.union1d(every, st)
    common = stamps[0]
    for st in stamps[1:]:
        common = np.intersect1d(common, st)
    if common.size == 0:
        raise BagError(f"topics {', '.join(topics)} share no sample stamp")
    out: dict[str, dict[str, Any]] = {}
    for topic, st in zip(topics, stamps, strict=True):
        keep = np.isin(st, common)
        out[topic] = {k: np.asarray(v)[keep] for k, v in log[topic].items()}
    return out, {t: int(every.size - st.size) for t, st in zip(topics, stamps, strict=True) if st.size < every.size}


def summarize_bag(bag: Path | str, scenario: Mapping[str, Any], case: Mapping[str, Any], *, config: str,
                  out_dir: Path | None = None, wall_s: float | None = None) -> dict[str, Any]:
    """The summary of one recorded case, laid out as ``empact batch`` lays out its ``summary.json``.

    ``scenario`` and ``case`` are as :func:`empact_ws.scenario.load_scenario` expands them (a rig-script
    case), ``config`` the plant parameter set the run used. Returns ``{"scenario", "description",
    "config", "bag", "cases": {case name: summary}}``; a figure that is undefined (a slip that never
    comes back within the band in the window: ``inf``) stays a float here. With ``out_dir``, writes
    ``out_dir/summary.json`` (strict JSON: such figures are ``null``) and ``out_dir/<case>.png``.
    """
    if case["source"].get("kind") != RIG_SCRIPT:
        raise ScenarioError(f"case {case['name']}: source.kind {case['source'].get('kind')!r}: only {RIG_SCRIPT} "
                            "cases have a scenario summary (drive cycles: `empact analyze`)")
    params = load_params(config)
    source = make_source(params, case)
    phases = source.phases() if hasattr(source, "phases") else []
    log, missing = on_common_stamps(read_bag(bag, topics=_NEEDED, require=_NEEDED))
    summary = summarize(log, params, phases)
    if missing:
        summary["samples_missing"] = missing
    if wall_s is not None:
        summary["wall_s"] = float(wall_s)
    summary["controller"] = dict(case.get("controller") or {})
    result: dict[str, Any] = {"scenario": scenario["name"], "description": scenario.get("description", ""),
                              "config": config, "bag": str(bag), "cases": {case["name"]: summary}}
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        plot_case(log, params, f"{scenario['name']} / {case['name']}", out_dir / f"{case['name']}.png")
        text = json_dumps(result)
        (out_dir / "summary.json").write_text(text + "\n")
    return result
