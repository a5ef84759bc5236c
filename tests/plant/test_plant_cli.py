"""``empact plant`` handlers called through argparse (the integrator wires register() into empact)."""

from __future__ import annotations

import argparse
import json

import pytest

from empact_plant.cli import parse_ratio, register
from empact_plant.errors import ParameterError


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    parser = argparse.ArgumentParser(prog="empact")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    code = args.func(args)
    return code, capsys.readouterr().out


def test_modes_json_matches_table_b1(capsys: pytest.CaptureFixture[str]) -> None:
    code, out = _run(["plant", "modes", "--ratio", "MED", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    f = data["frequencies_hz"]
    assert f == sorted(f)
    assert data["rigid_body_modes"] == 3
    # each mode names its spring (Figure B.1): Table B.1's #1, #3, #4, #5; the §4.1 worm above 100 Hz
    assert data["springs"] == ["belt", "TC", "driveshaft", "chain", "worm"]
    for got, want in zip(f[:4], (7.7, 24.9, 49.0, 76.8), strict=True):
        assert abs(got / want - 1.0) < 0.03
    assert 100.0 < f[4] < 150.0
    assert all(abs(sum(share.values()) - 1.0) < 1e-9 for share in data["energy_shares"])


def test_modes_f_max_limits_the_list(capsys: pytest.CaptureFixture[str]) -> None:
    code, out = _run(["plant", "modes", "--f-max", "100", "--json"], capsys)
    assert code == 0
    assert len(json.loads(out)["frequencies_hz"]) == 4


def test_static_json_keys_and_figures(capsys: pytest.CaptureFixture[str]) -> None:
    code, out = _run(["plant", "static", "--t-ms", "0.6", "--ratio", "OD", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    for key in ("F_p_N", "F_s_N", "kappa", "T_mp_hold_Nm"):
        assert key in data
    assert data["F_s_N"] == pytest.approx(30e3, rel=0.15)
    assert 0.5 < data["kappa"] < 2.0
    # B.1: |T_mp| <= 2 N·m holds a ratio at T_ms = 0.6 N·m for κ in 0.5…2.
    assert abs(data["T_mp_drive_Nm"]) <= 2.0


def test_static_text_output(capsys: pytest.CaptureFixture[str]) -> None:
    code, out = _run(["plant", "static", "--t-ms", "0.2"], capsys)
    assert code == 0
    assert "F_s =" in out


@pytest.mark.parametrize("argv", [
    ["plant", "static", "--t-ms", "nan"],
    ["plant", "static", "--t-ms", "5.0"],
    ["plant", "static", "--t-ms", "0.2", "--ratio", "FAST"],
    ["plant", "modes", "--ratio", "9"],
    ["plant", "modes", "--config", "no-such-set"],
    ["plant", "modes", "--f-max", "0"],
    ["plant", "modes", "--f-max", "nan"],
])
def test_bad_input_is_a_parameter_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ParameterError) as info:
        _run(argv, capsys)
    assert "\n" not in str(info.value)


def test_parse_ratio_names() -> None:
    assert parse_ratio("low") == 0.5
    assert parse_ratio("OD") == 2.0
    assert parse_ratio("1.3") == 1.3


def test_validate_short_run_writes_data(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out = _run(["plant", "validate", "--out", str(tmp_path), "--duration", "1.0"], capsys)
    assert code == 0
    assert (tmp_path / "validation-3.9.npz").is_file()
    assert (tmp_path / "validation-3.9.csv").is_file()
    assert (tmp_path / "validation-3.9.png").is_file()
    assert "validation-3.9" in out
