"""``empact batch`` on short runs: strict JSON, the run length, and bad input (one line, exit 2)."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from empact_msgs_py.strict_json import dumps as to_json
from empact_plant.params import load_params
from empact_ws.cli import build_parser, main
from empact_ws.run.batch import run_case, run_scenario
from empact_ws.scenario import load_scenario
from empact_ws.testing import cli_fails as _fails

# A short rig script at r_g = 1: a −50 N·m pulse from 0.1 s that is still on when the run ends.
SCENARIO: dict[str, Any] = {
    "name": "short",
    "config": "rig-p2",
    "duration_s": 0.3,
    "seed": 0,
    "initial": {"r_g": 1.0, "omega_p": 200.0, "T_ms": "auto", "T_load": -50.0, "tc_locked": True},
    "source": {"kind": "rig-script", "omega_p": 200.0, "T_S2": -50.0, "duration_s": 0.3,
               "slip_ref": {"r_g": [0.5, 1.0, 2.0], "nu": [0.018, 0.008, 0.008]},
               "load": [{"t": 0.1, "duration": 0.1, "T": -50.0, "label": "pulse-50"}]},
    "controller": {"strategy": "integrator"},
}


def _scenario(tmp_path: Path, file_name: str = "short.yaml", **changes: Any) -> Path:
    """A copy of :data:`SCENARIO` with top-level ``changes`` (``None`` deletes a key), written to ``tmp_path``."""
    data = copy.deepcopy(SCENARIO)
    for key, value in changes.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    path = tmp_path / file_name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _strict(text: str) -> Any:
    """``text`` parsed as strict JSON: a bare ``NaN`` / ``Infinity`` fails."""

    def refuse(constant: str) -> Any:
        raise AssertionError(f"non-strict JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


# -- strict JSON ------------------------------------------------------------------------------------


def test_to_json_writes_non_finite_figures_as_null() -> None:
    text = to_json({"a": math.inf, "b": [math.nan, 1.5], "c": np.float64(-np.inf), "d": (np.float32(2.0),),
                    "e": {"f": np.int64(3)}})
    assert _strict(text) == {"a": None, "b": [None, 1.5], "c": None, "d": [2.0], "e": {"f": 3}}


def test_a_pulse_that_never_recovers_is_null_in_the_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The run ends 0.02 s into the pulse: time back within 0.5 % is inf in memory, null in the JSON text."""
    path = _scenario(tmp_path)
    out = tmp_path / "out"
    assert main(["batch", str(path), "--json", "--no-progress", "--out", str(out), "--duration", "0.12"]) == 0
    printed = _strict(capsys.readouterr().out)
    written = _strict((out / "summary.json").read_text())
    assert printed == written
    phase = printed["cases"]["short"]["phases"][0]
    assert phase["label"] == "pulse-50"
    assert phase["time_back_0p5pct_s"] is None
    assert (out / "short.png").is_file()
    # in memory it stays inf (the tests of tests/control compare against it)
    result = run_scenario(str(path), None, progress=False, duration_s=0.12)
    assert math.isinf(result["cases"]["short"]["phases"][0]["time_back_0p5pct_s"])


def test_text_output_says_when_a_pulse_never_recovers(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _scenario(tmp_path)
    assert main(["batch", str(path), "--no-progress", "--out", str(tmp_path / "out"), "--duration", "0.12"]) == 0
    out = capsys.readouterr().out
    assert "back within 0.5 % not by the end of its window" in out
    assert "inf s" not in out


# -- the run length: --duration, then the scenario's duration_s, as in the graph runner ---------------


def test_duration_runs_past_the_sources_own_duration(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``source.duration_s`` 0.1 s, scenario 0.2 s, ``--duration`` 0.3 s: the run is 0.3 s."""
    source = {**SCENARIO["source"], "duration_s": 0.1, "load": []}
    path = _scenario(tmp_path, duration_s=0.2, source=source)
    assert main(["batch", str(path), "--json", "--no-progress", "--out", str(tmp_path / "a"),
                 "--duration", "0.3"]) == 0
    assert _strict(capsys.readouterr().out)["cases"]["short"]["duration_s"] == pytest.approx(0.3)
    assert main(["batch", str(path), "--json", "--no-progress", "--out", str(tmp_path / "b")]) == 0
    assert _strict(capsys.readouterr().out)["cases"]["short"]["duration_s"] == pytest.approx(0.2)


def test_run_case_source_keeps_producing_to_the_end(tmp_path: Path) -> None:
    source = {**SCENARIO["source"], "duration_s": 0.1, "load": []}
    case = dict(load_scenario(str(_scenario(tmp_path, source=source)))["cases"][0], duration_s=0.25)
    log, src = run_case(load_params("rig-p2"), case, progress=False)
    for topic in ("/empact/measurement", "/empact/references", "/empact/motor_command"):
        stamps = log[topic]["stamp_ns"]
        assert len(stamps) == 250, topic
        assert np.all(np.diff(stamps) == 1_000_000), topic
    assert src.duration_s == pytest.approx(0.25)
    assert case["source"]["duration_s"] == 0.1  # the caller's case is not changed


# -- bad durations ------------------------------------------------------------------------------------


@pytest.mark.parametrize("value", ["-1", "0", "0.0", "0.0005", "nan", "inf", "-inf"])
def test_bad_duration_option_is_one_line(value: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fails(["batch", "shift", f"--duration={value}", "--no-progress", "--out", str(tmp_path / "out")], capsys,
           "--duration", "at least 0.001 s")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("changes", "needle"), [
    ({"duration_s": -5}, "duration_s = -5"),
    ({"duration_s": 0}, "duration_s = 0"),
    ({"duration_s": "ten"}, "duration_s = 'ten': must be a number"),
    ({"duration_s": float("inf")}, "duration_s = inf"),
    ({"cases": [{"name": "a", "duration_s": -1.0}]}, "cases[0].duration_s = -1.0"),
    ({"source": {**SCENARIO["source"], "duration_s": "long"}}, "source.duration_s = 'long'"),
])
def test_bad_duration_in_the_scenario_is_one_line(changes: dict[str, Any], needle: str, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    path = _scenario(tmp_path, **changes)
    _fails(["batch", str(path), "--no-progress", "--out", str(tmp_path / "out")], capsys, str(path), needle)


# -- malformed scenarios ------------------------------------------------------------------------------


@pytest.mark.parametrize(("changes", "needles"), [
    ({"controller": [1, 2]}, ("controller must be a mapping", "[1, 2]")),
    ({"initial": [1.0, 200.0]}, ("initial must be a mapping",)),
    ({"source": "rig-script"}, ("source must be a mapping",)),
    ({"cases": {"a": 1}}, ("cases must be a list",)),
    ({"cases": [{"name": "a", "source": [1]}]}, ("cases[0].source must be a mapping",)),
    ({"seed": "abc"}, ("seed = 'abc'",)),
    ({"name": ["x"]}, ("name must be a non-empty string",)),
    ({"source": {**SCENARIO["source"], "slip_ref": {"r_g": [0.5, "a", 2.0], "nu": [0.018, 0.008, 0.008]}}},
     ("case short: source.slip_ref = ", "r_g and nu must be lists of numbers")),
    ({"source": {**SCENARIO["source"], "ratio": [{"t": 0.1, "r_g": 9.0, "x_p_dot": 0.004}]}},
     ("case short: source.ratio[0] = ", "r_g outside the end stops")),
    ({"source": {**SCENARIO["source"], "omega_p": "fast"}}, ("source.omega_p = 'fast': must be a finite number",)),
    ({"controller": {"k1_gain": -1.0}}, ("case short: controller.k1_gain = -1.0: must be > 0",)),
    ({"controller": {"colour": 1}}, ("controller.colour = 1: unknown controller parameter",)),
    ({"initial": {"r_g": "abc", "omega_p": 200.0, "T_ms": "auto", "T_load": -50.0}}, ("bad initial",)),
])
def test_malformed_scenario_is_one_line(changes: dict[str, Any], needles: tuple[str, ...], tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    path = _scenario(tmp_path, **changes)
    err = _fails(["batch", str(path), "--no-progress", "--out", str(tmp_path / "out")], capsys, str(path), *needles)
    # a scenario key is named as the scenario spells it, not as "controller parameter source.ratio[0]"
    assert "controller parameter" not in err.replace("unknown controller parameter", "")


def test_unknown_parameter_set_is_named_once(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _scenario(tmp_path, config="nosuch")
    err = _fails(["batch", str(path), "--no-progress"], capsys, f"{path}: config = 'nosuch': unknown parameter set")
    assert err.count("nosuch") == 1


@pytest.mark.parametrize(("text", "line"), [
    ("name: x\nconfig: rig-p2\ninitial: {r_g: 1.0\nsource: {kind: rig-script}\n", 4),
    ("name: x\nconfig: rig-p2\n  bad: 1\n", 3),
    ("name: x\nconfig: [rig-p2\n", 3),
])
def test_yaml_syntax_error_is_file_colon_line(text: str, line: int, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    _fails(["batch", str(path), "--no-progress"], capsys, f"{path}:{line}: not valid YAML: ")


# -- the bag is checked before anything runs ------------------------------------------------------------


def test_existing_bag_is_refused_before_simulating(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "bag"
    bag.mkdir()
    out = tmp_path / "out"
    _fails(["batch", str(_scenario(tmp_path)), "--duration", "1", "--bag", str(bag), "--out", str(out),
            "--no-progress"], capsys, f"bag {bag}: already exists")
    assert not out.exists()


def test_existing_case_bag_of_several_is_refused_before_simulating(tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    path = _scenario(tmp_path, cases=[{"name": "a"}, {"name": "b"}])
    (tmp_path / "bags" / "b").mkdir(parents=True)
    out = tmp_path / "out"
    _fails(["batch", str(path), "--bag", str(tmp_path / "bags"), "--out", str(out), "--no-progress"], capsys,
           "bags/b: already exists")
    assert not out.exists()
    assert not (tmp_path / "bags" / "a").exists()


# -- help -------------------------------------------------------------------------------------------------


def test_help_says_what_out_gets(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        build_parser().parse_args(["batch", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "summary.json" in text
    assert "one PNG figure per case" in text
