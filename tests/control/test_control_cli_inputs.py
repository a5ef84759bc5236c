"""``empact control loops|tune``: bad options are one line naming the option and the value (exit 2), and
``--json`` is strict JSON."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from empact_control.errors import ConfigError, OptionError
from empact_ws.cli import main
from empact_ws.testing import cli_fails as _fails


@pytest.mark.parametrize("command", ["loops", "tune"])
def test_unknown_plant_set_names_the_config_option_once(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    err = _fails(["control", command, "--config", "nosuch"], capsys,
                 "empact control: --config 'nosuch': unknown parameter set; known: [")
    assert err.count("nosuch") == 1
    assert "controller parameter" not in err  # --config is the plant's parameter set


def test_bad_plant_file_names_the_config_option(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "plant.yaml"
    path.write_text("[1, 2]\n")
    _fails(["control", "loops", "--config", str(path)], capsys, f"--config '{path}': ")


def test_missing_controller_file_names_the_controller_option(capsys: pytest.CaptureFixture[str]) -> None:
    err = _fails(["control", "loops", "--controller", "nope.yaml"], capsys,
                 "empact control: --controller 'nope.yaml': no such controller parameter file")
    assert err.count("nope.yaml") == 1


def test_bad_controller_file_names_the_option_and_the_key(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("k1_gain: -1\n")
    err = _fails(["control", "loops", "--controller", str(path)], capsys,
                 f"--controller '{path}': k1_gain = -1.0: must be > 0")
    assert "controller parameter" not in err


def test_controller_file_syntax_error_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("k1_gain: [1.0,\n")
    _fails(["control", "loops", "--controller", str(path)], capsys, f"--controller '{path}': line 2: not valid YAML")


@pytest.mark.parametrize("ratio", ["0", "nan", "-1", "inf", "0.3", "2.5"])
def test_ratio_outside_the_plants_range_is_one_line(ratio: str, capsys: pytest.CaptureFixture[str]) -> None:
    _fails(["control", "loops", "--ratios", "1.0", ratio], capsys,
           "empact control: --ratios ", "must be a ratio r_g within 0.4..2.26")


def test_option_error_is_a_config_error() -> None:
    """Callers that catch the package's ConfigError still catch a bad option."""
    exc = OptionError("--ratios", 0.0, "must be > 0")
    assert isinstance(exc, ConfigError)
    assert str(exc) == "--ratios 0.0: must be > 0"
    assert (exc.name, exc.value, exc.problem) == ("--ratios", 0.0, "must be > 0")


def test_loops_json_is_strict_with_null_for_infinite_margins(capsys: pytest.CaptureFixture[str]) -> None:
    def refuse(constant: str) -> Any:
        raise AssertionError(f"non-strict JSON constant {constant}")

    assert main(["control", "loops", "--json"]) == 0
    text = capsys.readouterr().out
    data = json.loads(text, parse_constant=refuse)
    assert set(data) == {"LOW", "MED", "OD"}
    assert '"inf"' not in text
    assert '"-inf"' not in text
    margins = [data[r][loop]["gain_margin_db"] for r in data for loop in ("ratio", "velocity", "slip")]
    assert None in margins  # the velocity loop's phase never crosses −180°: no gain margin
    assert all(m is None or isinstance(m, float) for m in margins)
