"""The belt does not slip grossly where K3 does not regulate slip (standstill, launch, low-torque coasting)."""

from __future__ import annotations

import numpy as np
import pytest

from empact_plant.params import load_params
from empact_ws.batch import load_scenario, run_case


@pytest.mark.slow
def test_ftp72_first_450_s_has_no_sustained_gross_slip() -> None:
    """FTP72 on rig-p2-3rd, 0–450 s (stops with the TC open at 130–430 s, a long idle at 428–447 s):
    with the conventional safety clamping of ClampingFeedforward.safe the belt slips by more than 10 %
    (with ω_p > 30 rad/s) for 0.24 s in all; with the bare slip feedforward it was 18.9 s, 18 of them at
    one standstill with ν = 1 (primary at 64 rad/s, wheels held). Bound: 1 s."""
    sc = load_scenario("ftp72")
    case = {**sc["cases"][0], "duration_s": 450.0}
    log, _ = run_case(load_params(sc["config"]), case, seed=int(sc.get("seed") or 0), progress=False)
    nu = np.asarray(log["/empact/ground_truth"]["nu"])
    omega_p = np.asarray(log["/empact/measurement"]["omega_p"])
    gross = (omega_p > 30.0) & (np.abs(nu) > 0.10)
    assert gross.sum() * 1e-3 < 1.0
    # and the clamping is not simply maxed out: the mean secondary force while driving stays ≈ 8 kN
    F_s = np.asarray(log["/empact/ground_truth"]["F_s"])
    assert F_s[omega_p > 30.0].mean() < 9000.0


@pytest.mark.slow
def test_k3_gain_follows_the_primary_speed_so_a_launch_does_not_run_away() -> None:
    """FTP72's first 650 s (launches at ω_p 25–40 rad/s): with K3's gain scaled by |ω_p| / 150 rad/s below
    150 rad/s (App. B.2: the slip dynamics scale with 1/ω_p) the slip stays below 10 % (measured on the
    2026-12-17 plant with K1's 5 / 60 Hz lead, end-stop release, push limit and mass feedforward and the 30 N·m
    ``safe_margin``: 6.7 % over the whole cycle); with the gain designed at 150–200 rad/s unscaled the launch
    at 124.6 s runs away to 97 % (over the whole cycle six bursts above 10 %, the largest 115 % at 956.0 s).
    Which launch runs away first is marginal: with a 50 N·m ``safe_margin`` the one at 396.6 s, to 81 %, and
    the one at 504.2 s to 134 %; with the push limit's first version the one at 619.8 s, to 138 %; without
    ``k1_stop_push`` the one at 124.6 s, to 94 %; with K1's earlier 3 / 48 Hz lead the one at 332.3 s, to
    153 %; with the release's first stop detection the one at 428.6 s, to 129 %; before the mass feedforward
    the one at 124.6 s, to 107 %; before the release the one at 332.2 s, to 108 %; with K2 / K3 gains rounded
    to 4 digits the one at 124.7 s, to 142 %; on the earlier plant (a 21 Hz driveshaft) the one at 551.9 s,
    to 123 %."""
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
