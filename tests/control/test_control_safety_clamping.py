"""The belt does not slip grossly where K3 does not regulate slip (standstill, launch, low-torque coasting)."""

from __future__ import annotations

import numpy as np
import pytest

from empact_plant.params import load_params
from empact_ws.run.batch import run_case
from empact_ws.scenario import load_scenario


@pytest.mark.slow
def test_ftp72_first_450_s_has_no_sustained_gross_slip() -> None:
    """FTP72 on rig-p2-3rd, 0–450 s (stops with the TC open at 130–430 s, a long idle at 428–447 s):
    with the conventional safety clamping of ClampingFeedforward.safe (thesis §1.3) the belt slips by more than
    10 % (with ω_p > 30 rad/s) for less than 1 s in all, where the bare slip feedforward lets it slip grossly at
    a standstill with the TC open."""
    sc = load_scenario("ftp72")
    case = {**sc["cases"][0], "duration_s": 450.0}
    log, _ = run_case(load_params(sc["config"]), case, seed=int(sc.get("seed") or 0), progress=False)
    nu = np.asarray(log["/empact/ground_truth"]["nu"])
    omega_p = np.asarray(log["/empact/measurement"]["omega_p"])
    gross = (omega_p > 30.0) & (np.abs(nu) > 0.10)
    assert gross.sum() * 1e-3 < 1.0
    # and the clamping is not simply maxed out: the mean secondary force while driving stays below 9 kN
    F_s = np.asarray(log["/empact/ground_truth"]["F_s"])
    assert F_s[omega_p > 30.0].mean() < 9000.0


@pytest.mark.slow
def test_k3_gain_follows_the_primary_speed_so_a_launch_does_not_run_away() -> None:
    """FTP72's first 650 s (launches at ω_p 25–40 rad/s): with K3's gain scaled by |ω_p| / 150 rad/s below
    150 rad/s (App. B.2: the slip dynamics scale with 1/ω_p) the slip stays below 10 %; with the gain designed
    at 150–200 rad/s unscaled a launch runs away beyond 50 %. Which launch runs away first is marginal (small
    changes elsewhere in the controller move it), so the test bounds the peak over all 650 s."""
    sc = load_scenario("ftp72")
    params = load_params(sc["config"])
    peaks = {}
    for scale in (150.0, 0.0):
        base = sc["cases"][0]
        case = {**base, "duration_s": 650.0,
                "controller": {**(base.get("controller") or {}), "k3_speed_scale_omega_p": scale}}
        log, _ = run_case(params, case, seed=int(sc.get("seed") or 0), progress=False)
        nu = np.abs(np.asarray(log["/empact/ground_truth"]["nu"]))
        moving = np.asarray(log["/empact/measurement"]["omega_p"]) > 30.0
        peaks[scale] = float(nu[moving].max())
    assert peaks[150.0] < 0.10, peaks
    assert peaks[0.0] > 0.5, peaks
