"""K1 at the mechanical end stops: the integrator's push into a stop fades out when the reference leaves it."""

from __future__ import annotations

import dataclasses

import pytest

from empact_control.config import ControllerConfig
from empact_control.controllers import RatioController
from empact_control.errors import ConfigError
from empact_control.estimator import Estimator
from empact_msgs_py.types import Measurement, References, ShiftMode
from empact_plant.params import load_params

P = load_params("rig-p2")
CFG = ControllerConfig()
EST = Estimator(P)
LOW = EST.theta_mp_ref(P.geometry.r_g_min)  # θ_mp,ref at the LOW stop [rad]
OD = EST.theta_mp_ref(P.geometry.r_g_max)
FADE = round(CFG.fade_s / CFG.dt)


def _meas(theta_mp: float) -> Measurement:
    return Measurement(stamp_ns=0, theta_mp=theta_mp, omega_mp=0.0, T_mp=0.0, theta_ms=0.0, omega_ms=0.0,
                       T_ms=0.0, theta_p=0.0, omega_p=200.0, T_p=0.0, theta_s=0.0, omega_s=100.0, T_d=0.0,
                       theta_d=0.0, omega_d=200.0, T_S1=0.0, theta_l=0.0, omega_l=0.0, T_S2=0.0)


def _refs(theta_mp_ref: float) -> References:
    return References(stamp_ns=0, r_g_ref=0.5, x_p_dot_ref=0.0, theta_mp_ref=theta_mp_ref, nu_ref=0.018,
                      T_p_est=50.0, T_ice=50.0, tc_locked=True, shift_mode=ShiftMode.NORMAL)


def _wound_at(stop: float, short: float, cfg: ControllerConfig = CFG) -> RatioController:
    """K1 after 3 s with its reference at ``stop`` and the servo ``short`` rad from it (as under clamping)."""
    k1 = RatioController(P, cfg)
    k1.set_reference(_refs(stop))
    for _ in range(3000):
        k1.update(0.0, _meas(stop + short))
    return k1


def _run(k1: RatioController, ref: float, n: int) -> list[float]:
    """n samples at reference ``ref`` with the servo exactly there (zero error): the outputs."""
    k1.set_reference(_refs(ref))
    return [k1.update(0.0, _meas(ref)) for _ in range(n)]


def test_push_into_the_low_stop_fades_out_when_the_reference_leaves() -> None:
    k1 = _wound_at(LOW, 0.1)
    pushed = k1.ctrl.x_i
    assert pushed < -0.3  # wound up against the stop (−1.2 N·m after a few seconds on the rig)
    assert k1.snapshot()["end_stop"] == -1
    # the reference generator's ringing at the stop (≈ 0.15 rad) does not release it
    _run(k1, LOW + 0.5 * CFG.k1_stop_release, 10)
    assert k1.end_stop == -1
    assert k1.ctrl.x_i == pytest.approx(pushed)  # zero error: the integrator holds its value
    # leaving the stop by more than k1_stop_release: the push fades to zero over fade_s, as a ramp on top of
    # what K1 does without the release (the same run with k1_stop_release 0), so the output never steps
    plain = _wound_at(LOW, 0.1, dataclasses.replace(CFG, k1_stop_release=0.0))
    _run(plain, LOW + 0.5 * CFG.k1_stop_release, 10)
    away = LOW + 1.5 * CFG.k1_stop_release
    out, ref = _run(k1, away, FADE + 20), _run(plain, away, FADE + 20)
    assert k1.end_stop == 0
    assert abs(k1.ctrl.x_i) < 1e-9
    ramp = [a - b for a, b in zip(out, ref, strict=True)]
    for n, d in enumerate(ramp, start=1):
        assert d == pytest.approx(-pushed * min(n, FADE) / FADE, abs=1e-9)

def test_push_into_the_od_stop_fades_out_too() -> None:
    k1 = _wound_at(OD, -0.1)
    assert k1.ctrl.x_i > 0.3
    assert k1.end_stop == 1
    _run(k1, OD - 1.5 * CFG.k1_stop_release, FADE + 1)
    assert abs(k1.ctrl.x_i) < 1e-9


def test_integrator_pulling_away_from_the_stop_is_kept() -> None:
    """Only the push into the stop is windup: torque away from it (the servo beyond the reference) stays."""
    k1 = _wound_at(LOW, -0.1)
    held = k1.ctrl.x_i
    assert held > 0.3
    _run(k1, LOW + 1.5 * CFG.k1_stop_release, FADE + 1)
    assert k1.ctrl.x_i == pytest.approx(held)


def test_release_off_and_a_fresh_controller() -> None:
    k1 = _wound_at(LOW, 0.1, dataclasses.replace(CFG, k1_stop_release=0.0))
    pushed = k1.ctrl.x_i
    _run(k1, LOW + 10.0, FADE + 1)
    assert k1.ctrl.x_i == pytest.approx(pushed)
    assert k1.end_stop == 0  # not tracked at all
    # away from the stops nothing is released, and reset forgets the stop
    k1 = _wound_at(LOW, 0.1)
    k1.reset()
    assert k1.end_stop == 0
    with pytest.raises(ConfigError, match="k1_stop_release"):
        ControllerConfig(k1_stop_release=-1.0)
