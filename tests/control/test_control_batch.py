"""Batch runner acceptance (SPEC §9 rows of issue 4) on short runs; the full scenarios are in the report."""

from __future__ import annotations

import copy
import subprocess
import sys
from typing import Any

import numpy as np
import pytest

from empact_control.config import SLIP_TABLE_6_3
from empact_plant.params import load_params
from empact_ws.analysis.rig import summarize
from empact_ws.run.batch import run_case
from empact_ws.scenario import load_scenario

P = load_params("rig-p2")


def _run(name: str, case: int, duration: float, **source: Any) -> tuple[dict[str, Any], Any]:
    c = copy.deepcopy(load_scenario(name)["cases"][case])
    c["duration_s"] = duration
    c["source"].update(source)
    log, src = run_case(P, c, progress=False)
    return {"log": log, "summary": summarize(log, P, src.phases())}, src


@pytest.fixture(scope="module")
def pulse_med() -> dict[str, Any]:
    out, _ = _run("disturbance", 1, 2.0, load=[{"t": 0.5, "duration": 0.1, "T": -50.0, "label": "pulse-50"}])
    return out


def test_runlog_has_every_topic_at_1khz(pulse_med: dict[str, Any]) -> None:
    log = pulse_med["log"]
    for topic in ("/empact/measurement", "/empact/ground_truth", "/empact/references",
                  "/empact/ratio_controller/command", "/empact/velocity_controller/command",
                  "/empact/slip_controller/command", "/empact/motor_command", "/empact/disturbance"):
        stamps = log[topic]["stamp_ns"]
        assert stamps.dtype == np.int64
        assert len(stamps) == 2000
        assert np.all(np.diff(stamps) == 1_000_000)
    assert np.all(np.isfinite(log["/empact/ground_truth"]["nu"]))


def test_pulse_50_recovers_below_3pct_quickly(pulse_med: dict[str, Any]) -> None:
    ph = pulse_med["summary"]["phases"][0]
    assert ph["time_below_3pct_s"] <= 0.15
    assert ph["time_back_0p5pct_s"] <= 1.5


def test_pulse_50_peak_within_1_to_4pct(pulse_med: dict[str, Any]) -> None:
    """§6.4.1 / SPEC §9 at r_g = 1: the thesis' −50 N·m pulse peaks at ≈ 2.5 % slip and is back at the
    reference within 0.5 s."""
    ph = pulse_med["summary"]["phases"][0]
    assert 0.01 <= ph["slip_peak"] <= 0.04
    assert ph["time_back_0p5pct_s"] <= 0.5


def test_slip_guard_lowers_the_pulse_peak() -> None:
    """The −50 N·m pulse at r_g 1 on §6.3's fixed 0.8 % slip reference: the linear K3 alone peaks higher and
    takes longer back than with the guard. The shipped scenario's §7.2 reference lies further from the
    traction peak at this load, and there the two peak alike: the guard is for a slip near the peak."""
    out = {}
    for guard in (False, True):
        c = copy.deepcopy(load_scenario("disturbance")["cases"][1])
        c["duration_s"] = 1.3
        c["source"]["slip_ref"] = SLIP_TABLE_6_3
        c["source"]["load"] = [{"t": 0.5, "duration": 0.1, "T": -50.0, "label": "pulse-50"}]
        if not guard:
            c["controller"] = {**(c.get("controller") or {}), "slip_guard_gain": 0.0, "slip_guard_integral": 0.0}
        log, src = run_case(P, c, progress=False)
        out[guard] = summarize(log, P, src.phases())["phases"][0]
    assert out[False]["slip_peak"] > out[True]["slip_peak"] + 0.005
    assert out[False]["time_back_0p5pct_s"] > out[True]["time_back_0p5pct_s"] + 0.05


def test_integrator_switching_has_the_smallest_slip_peak() -> None:
    """§6.3: OD → LOW at −4 mm/s (shortened: from r_g 1.2), T_S2 = −50 N·m, the four strategies."""
    peaks = {}
    for i, name in enumerate(("none", "off-tp20", "off-tp30", "integrator")):
        c = copy.deepcopy(load_scenario("switching")["cases"][i])
        c["duration_s"] = 2.5
        c["initial"]["r_g"] = 1.2
        c["source"]["ratio"] = [{"t": 0.3, "r_g": 0.5, "x_p_dot": 0.004}]
        log, src = run_case(P, c, progress=False)
        peaks[name] = summarize(log, P, src.phases())["slip_peak"]
    assert peaks["integrator"] == min(peaks.values()), peaks


def test_unknown_scenario_is_one_line_and_exit_2() -> None:
    out = subprocess.run([sys.executable, "-m", "empact_ws.cli", "batch", "no-such-scenario"],
                         check=False, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert "no-such-scenario" in out.stderr
    assert "Traceback" not in out.stderr
