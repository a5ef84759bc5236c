"""``empact run``: the batch runner's summary and figure from the recorded bag, bad durations, --help."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from empact_plant.params import PARAMETER_SETS, load_params
from empact_ws.analysis import json_safe
from empact_ws.analysis.bag_summary import summarize_bag
from empact_ws.bag import write_runlog
from empact_ws.cli import main
from empact_ws.run.batch import run_case, run_scenario
from empact_ws.scenario import load_scenario
from empact_ws.testing import cli_fails as _fails

DURATION_S = 1.5
SCENARIOS = Path(__file__).resolve().parents[2] / "empact_ws" / "empact_ws" / "scenarios"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _strict(text: str) -> Any:
    """``text`` parsed as strict JSON: a bare ``Infinity`` / ``NaN`` token fails the test."""

    def refuse(token: str) -> None:
        pytest.fail(f"summary holds the non-JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def _early_disturbance(tmp_path: Path) -> Path:
    """The disturbance scenario with its first load pulse at 0.5 s, so a 1.5 s run sees it and recovers."""
    text = (SCENARIOS / "disturbance.yaml").read_text()
    old = "- {t: 1.0, duration: 0.1, T: -50.0, label: pulse-50}"
    assert old in text
    path = tmp_path / "disturbance-early.yaml"
    path.write_text(text.replace(old, "- {t: 0.5, duration: 0.1, T: -50.0, label: pulse-50}"))
    return path


def _batch_case(scenario: str, case: str, duration_s: float) -> dict[str, Any]:
    """The case's summary as ``empact batch --duration`` computes it, as its summary.json holds it."""
    result = run_scenario(scenario, None, progress=False, cases=[case], duration_s=duration_s)
    summary = dict(json_safe(result)["cases"][case])
    summary.pop("wall_s")
    return summary


# --------------------------------------------------------------------------------------------------
# The summary of a graph run equals the batch runner's


@pytest.mark.ros
def test_run_writes_the_batch_summary_and_figure_beside_the_bag(tmp_path: Path, ros_domain: int,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    """One case of a multi-case scenario, default --out (<bag>-summary), --json."""
    scenario = _early_disturbance(tmp_path)
    bag = tmp_path / "bags" / "run"
    code = main(["run", str(scenario), "--case", "r_g-1.0", "--duration", str(DURATION_S), "--bag", str(bag),
                 "--no-progress", "--json", "--domain", str(ros_domain)])
    stdout = capsys.readouterr().out
    assert code == 0
    figures = _strict(stdout)
    out = tmp_path / "bags" / "run-summary"
    assert figures["out"] == str(out)
    assert (out / "r_g-1.0.png").read_bytes()[:8] == PNG_MAGIC
    written = _strict((out / "summary.json").read_text())
    assert figures["summary"] == written  # --json prints what summary.json holds
    assert written["scenario"] == "disturbance"
    assert written["config"] == "rig-p2"
    assert written["bag"] == str(bag)
    assert list(written["cases"]) == ["r_g-1.0"]  # the case that ran, not the scenario's first
    case = written["cases"]["r_g-1.0"]
    assert case.pop("wall_s") > 0
    assert [p["label"] for p in case["phases"]] == ["pulse-50"]
    assert case == _batch_case(str(scenario), "r_g-1.0", DURATION_S)


@pytest.mark.ros
def test_run_of_shift_with_out_prints_the_batch_figures(tmp_path: Path, ros_domain: int,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "summary"
    code = main(["run", "shift", "--duration", str(DURATION_S), "--bag", str(tmp_path / "bag"), "--out", str(out),
                 "--no-progress", "--domain", str(ros_domain)])
    err = capsys.readouterr().err
    assert code == 0, err
    assert (out / "shift.png").read_bytes()[:8] == PNG_MAGIC
    case = _strict((out / "summary.json").read_text())["cases"]["shift"]
    case.pop("wall_s")
    assert [p["kind"] for p in case["phases"]] == ["ratio"]  # the up-shift at 1 s
    assert case == _batch_case("shift", "shift", DURATION_S)
    assert f"summary.json and shift.png written to {out}" in err
    assert f"shift: slip peak {case['slip_peak'] * 100:.2f} %" in err
    assert "shift->2@4mm/s: max |e_θmp|" in err


def test_summary_of_a_batch_bag_is_the_batch_summary_and_strict_json(tmp_path: Path,
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """The bag → RunLog → summary path without ROS: a bag of a batch RunLog gives the batch figures, and a
    figure that is undefined (inf, nan) is written as null."""
    scenario = load_scenario(str(_early_disturbance(tmp_path)))
    case = dict(scenario["cases"][1], duration_s=0.8)
    params = load_params(scenario["config"])
    log, _ = run_case(params, case, seed=0, progress=False)
    write_runlog(tmp_path / "bag", log)
    result = summarize_bag(tmp_path / "bag", scenario, case, config="rig-p2", out_dir=tmp_path / "out")
    assert _strict((tmp_path / "out" / "summary.json").read_text()) == json_safe(result)
    assert json_safe(result)["cases"]["r_g-1.0"] == _batch_case(scenario["path"], "r_g-1.0", 0.8)

    import empact_ws.analysis.bag_summary

    monkeypatch.setattr(empact_ws.analysis.bag_summary, "summarize",
                        lambda *_: {"slip_peak": math.inf, "P_servo_stationary_W": math.nan, "phases": []})
    result = summarize_bag(tmp_path / "bag", scenario, case, config="rig-p2", out_dir=tmp_path / "out")
    assert math.isinf(result["cases"]["r_g-1.0"]["slip_peak"])  # the figure itself stays a float
    written = _strict((tmp_path / "out" / "summary.json").read_text())["cases"]["r_g-1.0"]
    assert written["slip_peak"] is None
    assert written["P_servo_stationary_W"] is None


@pytest.mark.ros
@pytest.mark.slow
def test_processes_json_reports_the_recorded_messages(tmp_path: Path, ros_domain: int,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", "shift", "--duration", "0.3", "--processes", "--bag", str(tmp_path / "bag"),
                 "--no-progress", "--json", "--domain", str(ros_domain)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    figures = _strict(captured.out)
    recorded = figures["recorded_messages"]
    for topic in ("/empact/measurement", "/empact/ground_truth", "/empact/references",
                  "/empact/ratio_controller/command", "/empact/velocity_controller/command",
                  "/empact/slip_controller/command", "/empact/motor_command", "/empact/tc_command",
                  "/empact/disturbance"):
        assert recorded[topic] == 300, topic
    assert figures["summary"]["cases"]["shift"]["duration_s"] == pytest.approx(0.3, abs=1e-12)


# --------------------------------------------------------------------------------------------------
# Bad input: one line, exit code 2, nothing left behind


@pytest.mark.parametrize("duration", [["--duration", "-1"], ["--duration", "0"], ["--duration=nan"],
                                      ["--duration=inf"], ["--duration=-inf"], ["--duration=0.0004"],
                                      ["--duration=2e6"]], ids=lambda d: d[-1].removeprefix("--duration="))
def test_a_bad_duration_is_one_line_and_leaves_no_bag(duration: list[str], tmp_path: Path, ros_domain: int,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    bag, out = tmp_path / "bag", tmp_path / "out"
    err = _fails(["run", "shift", *duration, "--bag", str(bag), "--out", str(out), "--no-progress",
                  "--domain", str(ros_domain)], capsys, "--duration")
    assert "give --duration" not in err
    assert not bag.exists()
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value", ["-5", "ten", "0", ".inf", ".nan", "true"])
def test_a_bad_duration_in_the_scenario_file_is_one_line(value: str, tmp_path: Path, ros_domain: int,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    text = (SCENARIOS / "shift.yaml").read_text()
    assert "\nduration_s: 17.0\n" in text
    scenario = tmp_path / "shift-bad.yaml"
    scenario.write_text(text.replace("\nduration_s: 17.0\n", f"\nduration_s: {value}\n"))
    bag = tmp_path / "bag"
    _fails(["run", str(scenario), "--bag", str(bag), "--no-progress", "--domain", str(ros_domain)], capsys,
           str(scenario), "duration_s")
    assert not bag.exists()


def test_out_is_refused_for_a_drive_cycle_before_anything_runs(tmp_path: Path, ros_domain: int,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "bag"
    _fails(["run", "ftp72", "--out", str(tmp_path / "out"), "--bag", str(bag), "--domain", str(ros_domain)],
           capsys, "--out", "empact analyze")
    assert list(tmp_path.iterdir()) == []


def test_out_that_is_a_file_is_refused_before_anything_runs(tmp_path: Path, ros_domain: int,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "out").write_text("")
    _fails(["run", "shift", "--out", str(tmp_path / "out"), "--bag", str(tmp_path / "bag"),
            "--domain", str(ros_domain)], capsys, "not a directory")
    assert not (tmp_path / "bag").exists()


def test_help_lists_every_parameter_set_and_scenario(capsys: pytest.CaptureFixture[str],
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "1000")  # no wrapping inside a hyphenated name
    with pytest.raises(SystemExit) as exc:
        main(["run", "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert "rig-p2-3rd" in text
    for name in PARAMETER_SETS:
        assert name in text
    for path in SCENARIOS.glob("*.yaml"):
        assert path.stem in text
    assert "--out DIR" in text


@pytest.mark.ros
@pytest.mark.slow
def test_free_run_processes_start_clamped_and_never_go_safe_while_running(tmp_path: Path, ros_domain: int,
                                                                           capsys: pytest.CaptureFixture[str]) -> None:
    """Free-run over DDS, one process per node: the plant's clock starts once every controller answered its
    first sample (so it does not step with zero clamping meanwhile), and the controllers' wall-time watchdog
    (0.1 s in free-run, armed from the second sample) does not trip while the plant runs."""
    from empact_ws.bag import read_bag

    bag = tmp_path / "bag"
    code = main(["run", "disturbance", "--case", "r_g-1.0", "--realtime", "--processes", "--duration", "1.5",
                 "--bag", str(bag), "--no-progress", "--json", "--domain", str(ros_domain)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    log = read_bag(bag, topics=("/empact/ground_truth", "/empact/ratio_controller/command"))
    nu = np.abs(log["/empact/ground_truth"]["nu"])
    # before the first load event (t = 1 s): held near the 0.8 % reference
    assert nu[:400].max() < 0.05
    # K1's safe torque is exactly 0; a trip answers ~10 samples with it. None is expected while the plant
    # runs; bounded at two trips so one scheduling stall of a loaded machine passes
    k1 = log["/empact/ratio_controller/command"]["T"]
    assert np.count_nonzero(k1[1:] == 0.0) <= 20
    # nothing the plant published is missing from the bag, and the plant says how often it could not step
    figures = _strict(captured.out)
    assert figures["measurements_not_recorded"] == 0
    assert figures["recorded_messages"]["/empact/measurement"] == figures["samples"] == 1500
    assert isinstance(figures["samples_skipped"], int)
    assert figures["samples_skipped"] >= 0
