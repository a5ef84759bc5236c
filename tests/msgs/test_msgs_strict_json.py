"""``empact_msgs_py.strict_json``: the one strict-JSON writer of every ``--json`` output and summary file."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest

from empact_msgs_py.strict_json import dumps, json_safe


def _refuse(constant: str) -> Any:
    raise AssertionError(f"non-strict JSON constant {constant}")


def test_non_finite_figures_become_null_at_any_depth() -> None:
    value = {"gm": math.inf, "pm": -math.inf, "f": math.nan, "ok": 1.5,
             "loops": [{"x": np.float64("inf")}, (np.float32(2.0), np.int64(3))], "s": "inf", "b": True}
    out = json.loads(dumps(value), parse_constant=_refuse)
    assert out == {"gm": None, "pm": None, "f": None, "ok": 1.5, "loops": [{"x": None}, [2.0, 3]], "s": "inf",
                   "b": True}


def test_numpy_arrays_are_lists() -> None:
    assert json_safe({"a": np.array([1.0, np.nan, 3.0])}) == {"a": [1.0, None, 3.0]}
    assert isinstance(json_safe(np.int32(7)), int)


def test_what_json_cannot_write_still_fails_loudly() -> None:
    with pytest.raises(TypeError):
        dumps({"when": object()})


def test_plant_cli_json_is_strict(capsys: pytest.CaptureFixture[str]) -> None:
    from empact_ws.cli import main

    assert main(["plant", "modes", "--json"]) == 0
    data = json.loads(capsys.readouterr().out, parse_constant=_refuse)
    assert data
