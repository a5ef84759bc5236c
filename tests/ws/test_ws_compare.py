"""``empact compare``: two bags' figures side by side, message counts, signal differences, bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from empact_plant.params import load_params
from empact_ws.analysis import AnalysisConfig, analyze
from empact_ws.analysis.compare import compare, format_comparison
from empact_ws.bag import bag_info, read_bag, write_runlog
from empact_ws.cli import main
from empact_ws.errors import BagError
from empact_ws.run.batch import run_case
from empact_ws.run.replay import rerun
from empact_ws.scenario import load_scenario


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A 0.5 s FTP72 recording, its re-run with a detuned slip controller, and a 0.3 s recording."""
    root = tmp_path_factory.mktemp("cmp")
    scen = load_scenario("ftp72")
    params = load_params(scen["config"])
    custom = {"empact.config": "rig-p2", "empact.scenario": "ftp72", "empact.case": "ftp72"}
    out = {}
    for name, duration in (("base", 0.5), ("short", 0.3)):
        log, _ = run_case(params, dict(scen["cases"][0], duration_s=duration), progress=False)
        write_runlog(root / name, log, custom_data=custom)
        out[name] = root / name
    rerun(out["base"], out=root / "detuned", controller={"k3_gain": 2.0 * 71.14, "k1_gain": 0.5 * 0.1763},
          batch=True, progress=False)
    out["detuned"] = root / "detuned"
    return out


def test_a_bag_compared_with_itself_differs_nowhere(bags: dict[str, Path]) -> None:
    result = compare(bags["base"], bags["base"])
    numeric = {k: f for k, f in result["figures"].items() if "abs_diff" in f}
    assert "mean_P_act_W" in numeric
    assert "eta_distribution.90-95" in numeric  # nested figures flattened
    for key, f in numeric.items():
        if math.isfinite(f["a"]):
            assert f["abs_diff"] == 0.0, key
            assert f["rel_diff"] == 0.0, key
    assert all(f["same"] for f in result["figures"].values() if "same" in f)
    for topic, s in result["signals"].items():
        assert s["common_samples"] == len(read_bag(bags["base"])[topic]["stamp_ns"])
        assert all(v == 0.0 for v in s["max_abs_diff"].values()), topic


def test_figures_and_signal_differences_match_the_two_analyses(bags: dict[str, Path]) -> None:
    result = compare(bags["base"], bags["detuned"])
    cfg = AnalysisConfig.load("rig-p2")
    la, lb = read_bag(bags["base"]), read_bag(bags["detuned"])
    sa, _ = analyze(la, cfg)
    sb, _ = analyze(lb, cfg)
    for key in ("mean_P_ms_W", "max_P_act_W", "rms_e_theta_mp_rad"):
        f = result["figures"][key]
        assert f["a"] == sa[key]
        assert f["b"] == sb[key]
        assert f["abs_diff"] == pytest.approx(sb[key] - sa[key], rel=1e-12)
        assert f["rel_diff"] == pytest.approx((sb[key] - sa[key]) / abs(sa[key]), rel=1e-12)
    assert result["figures"]["mean_P_ms_W"]["abs_diff"] != 0.0  # a doubled K3 gain costs other servo power
    meas = "/empact/measurement"
    expected = float(np.max(np.abs(lb[meas]["T_ms"] - la[meas]["T_ms"])))
    assert expected > 0.0
    assert result["signals"][meas]["max_abs_diff"]["T_ms"] == expected
    assert result["signals"]["/empact/references"]["max_abs_diff"]["nu_ref"] == 0.0  # replayed inputs
    assert result["messages"][meas] == {"a": 500, "b": 500}


def test_bags_of_different_length_compare_on_their_common_stamps(bags: dict[str, Path]) -> None:
    result = compare(bags["base"], bags["short"])
    assert result["messages"]["/empact/measurement"] == {"a": 500, "b": 300}
    assert result["messages"]["/empact/references"] == {"a": 50, "b": 30}
    assert result["signals"]["/empact/measurement"]["common_samples"] == 300
    assert result["signals"]["/empact/references"]["common_samples"] == 30
    # the first 0.3 s of the same deterministic run are the same samples
    assert all(v == 0.0 for v in result["signals"]["/empact/measurement"]["max_abs_diff"].values())
    assert result["figures"]["duration_s"]["abs_diff"] == pytest.approx(-0.2)
    text = format_comparison(result)
    assert "(differs)" in text
    assert "300 common samples, identical" in text


def test_cli_prints_a_table_or_strict_json(bags: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", str(bags["base"]), str(bags["detuned"])]) == 0
    text = capsys.readouterr().out
    assert "figure" in text
    assert "(B-A)/|A|" in text
    assert "mean_P_ms_W" in text
    assert main(["compare", str(bags["base"]), str(bags["detuned"]), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)  # strict JSON: undefined figures are null
    assert data["figures"]["mean_P_ms_W"]["a"] > 0.0
    assert set(data) == {"a", "b", "figures", "messages", "signals"}


def test_bad_bags_are_one_line_errors(bags: dict[str, Path], tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "missing"
    assert main(["compare", str(bags["base"]), str(missing)]) == 2
    err = capsys.readouterr().err.strip()
    assert str(missing) in err
    assert len(err.splitlines()) == 1
    log = read_bag(bags["base"])
    write_runlog(tmp_path / "nomeas", {"/empact/references": log["/empact/references"]},
                 custom_data=bag_info(bags["base"]).custom_data)
    assert main(["compare", str(tmp_path / "nomeas"), str(bags["base"])]) == 2
    err = capsys.readouterr().err.strip()
    assert "/empact/measurement" in err
    assert len(err.splitlines()) == 1
    assert "Traceback" not in err
    with pytest.raises(BagError, match="/empact/measurement"):
        compare(bags["base"], tmp_path / "nomeas")
