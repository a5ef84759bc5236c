"""``empact compare``: the figures of two bags side by side, with their differences (SPEC §7).

:func:`compare` analyses both bags (:func:`empact_ws.analysis.analyze_bag`) and lists their figures side by
side with absolute and relative differences, their message counts, and the largest difference of every
common signal on the stamps both bags share; :func:`format_comparison` prints that as tables. ROS-free:
it reads the bags from disk.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from empact_msgs_py.runlog import RunLog
from empact_msgs_py.topics import DIAGNOSTICS, MEASUREMENT, REFERENCES
from empact_ws.analysis import KEYS, analyze_bag

__all__ = ["compare", "format_comparison"]


def _flatten(summary: Mapping[str, Any]) -> dict[str, Any]:
    """Scalar figures of an analysis summary, nested dicts as dotted keys (``eta_distribution.90-95``)."""
    out: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, Mapping):
            for k, v in value.items():
                walk(f"{prefix}.{k}", v)
        elif isinstance(value, (int, float, str)) and not isinstance(value, bool):
            out[prefix] = value

    for key, value in summary.items():
        if key not in ("samples", "mode_changes"):
            walk(key, value)
    return out


def _relative(a: float, b: float) -> float:
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.nan
    if a == 0.0:
        return 0.0 if b == 0.0 else math.inf
    return (b - a) / abs(a)


def _signal_diffs(la: RunLog, lb: RunLog) -> dict[str, dict[str, Any]]:
    """Per common topic: samples at common stamps and the max |b − a| of every common numeric field."""
    out: dict[str, dict[str, Any]] = {}
    for topic in sorted(set(la) & set(lb)):
        if topic == DIAGNOSTICS:
            continue
        ta = np.asarray(la[topic]["stamp_ns"], dtype=np.int64)
        tb = np.asarray(lb[topic]["stamp_ns"], dtype=np.int64)
        common, ia, ib = np.intersect1d(ta, tb, assume_unique=False, return_indices=True)
        diffs: dict[str, float] = {}
        for name in la[topic]:
            if name == "stamp_ns" or name not in lb[topic] or la[topic][name].dtype.kind != "f":
                continue
            d = np.abs(np.asarray(lb[topic][name])[ib] - np.asarray(la[topic][name])[ia])
            diffs[name] = float(np.max(d)) if d.size else math.nan
        out[topic] = {"common_samples": int(common.size), "max_abs_diff": diffs}
    return out


def compare(path_a: Path | str, path_b: Path | str, *, config: str | None = None) -> dict[str, Any]:
    """Figures of two bags side by side (``a``, ``b``, ``abs_diff`` = b − a, ``rel_diff`` = (b − a)/|a|), message
    counts per topic, and the max |b − a| of every common signal on their common stamps."""
    sa, _, la = analyze_bag(Path(path_a), config=config)
    sb, _, lb = analyze_bag(Path(path_b), config=config)
    fa, fb = _flatten(sa), _flatten(sb)
    figures: dict[str, dict[str, Any]] = {}
    for key in list(fa) + [k for k in fb if k not in fa]:
        va, vb = fa.get(key), fb.get(key)
        unit = KEYS.get(key.split(".")[0], ("", "-"))[1]
        if isinstance(va, (int, float)) and isinstance(vb, (int, float)):
            a, b = float(va), float(vb)
            figures[key] = {"a": a, "b": b, "abs_diff": b - a, "rel_diff": _relative(a, b), "unit": unit}
        else:
            figures[key] = {"a": va, "b": vb, "same": va == vb, "unit": unit}
    counts = {t: {"a": sa["samples"].get(t, 0), "b": sb["samples"].get(t, 0)}
              for t in sorted(set(sa["samples"]) | set(sb["samples"]))}
    return {"a": str(path_a), "b": str(path_b), "figures": figures, "messages": counts,
            "signals": _signal_diffs(la, lb)}


_DETAIL = (MEASUREMENT, REFERENCES)
"""Topics whose every field's max |B-A| the table lists (the others: only their largest)."""


def format_comparison(result: Mapping[str, Any]) -> str:
    """Human-readable tables of :func:`compare`."""
    lines = [f"A: {result['a']}", f"B: {result['b']}", "",
             f"{'figure':34s} {'A':>12s} {'B':>12s} {'B-A':>12s} {'(B-A)/|A|':>10s}  unit"]
    for key, f in result["figures"].items():
        if "abs_diff" in f:
            rel = f["rel_diff"]
            rel_s = f"{100 * rel:9.3g}%" if math.isfinite(rel) else f"{rel!s:>10s}"
            lines.append(f"{key:34s} {f['a']:12.5g} {f['b']:12.5g} {f['abs_diff']:12.4g} {rel_s:>10s}  {f['unit']}")
        else:
            mark = "" if f["same"] else "  (differs)"
            lines.append(f"{key:34s} {f['a']!s:>12s} {f['b']!s:>12s}{mark}")
    lines += ["", f"{'messages per topic':40s} {'A':>9s} {'B':>9s}"]
    for topic, c in result["messages"].items():
        lines.append(f"{topic:40s} {c['a']:9d} {c['b']:9d}" + ("" if c["a"] == c["b"] else "  (differs)"))
    lines += ["", "signals on the common stamps: max |B-A| (largest field)"]
    detail: list[str] = []
    for topic, s in result["signals"].items():
        diffs = {k: v for k, v in s["max_abs_diff"].items() if math.isfinite(v)}
        if not diffs:
            lines.append(f"{topic:40s} {s['common_samples']:9d} common samples, nothing to compare")
            continue
        worst = max(diffs, key=lambda k: diffs[k])
        text = "identical" if diffs[worst] == 0.0 else f"{diffs[worst]:.4g} ({worst})"
        lines.append(f"{topic:40s} {s['common_samples']:9d} common samples, {text}")
        if topic in _DETAIL and diffs[worst] > 0.0:
            detail.append(f"{topic}: " + ", ".join(f"{k} {v:.4g}" for k, v in diffs.items()))
    return "\n".join(lines + (["", *detail] if detail else []))
