"""Strict JSON for every ``--json`` output and summary file: an undefined figure is ``null``.

``json.dumps`` writes ``NaN`` / ``Infinity`` (not JSON) for non-finite floats and never asks its ``default``
about a float, so figures are cleaned before dumping, and dumped with ``allow_nan=False`` so that one that
slips past fails loudly instead of writing a file other tools cannot read.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["dumps", "json_safe"]


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float replaced by ``None`` and numpy scalars and arrays as Python
    numbers and lists (mappings and sequences recursively)."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def dumps(value: Any, *, indent: int | None = 2) -> str:
    """``json.dumps(json_safe(value), indent=indent, allow_nan=False)``."""
    return json.dumps(json_safe(value), indent=indent, allow_nan=False)
