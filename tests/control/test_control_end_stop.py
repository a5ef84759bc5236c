"""K1 at the mechanical end stops: the integrator's push into a stop fades out when the reference leaves it, and
is held to ``k1_stop_push`` × |T_p,est| while the reference stays there."""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path

import control
import pytest

from empact_control.config import ControllerConfig
from empact_control.controllers import STOP_RELEASE_WINDOW_S, RatioController
from empact_control.errors import ConfigError
from empact_control.ident.design import export_controller
from empact_msgs_py.layouts import MEASUREMENT
from empact_msgs_py.types import Measurement, References, ShiftMode
from empact_plant.params import load_params
from empact_strategy.reference import PulleySpeedReference

P = load_params("rig-p2")
CFG = ControllerConfig()
FADE = round(CFG.fade_s / CFG.dt)


def _generator_at(r_g: float) -> float:
    """θ_mp,ref [rad] that the strategy's reference generator publishes, parked at ratio r_g."""
    gen = PulleySpeedReference(P.geometry, P.actuation.r_p, 100.0)
    gen.reset(r_g)
    return gen.update(0.01, r_g, ShiftMode.NORMAL).theta_mp_ref


LOW = _generator_at(P.geometry.r_g_min)  # θ_mp,ref parked at the LOW stop [rad]
OD = _generator_at(P.geometry.r_g_max)


def _meas(theta_mp: float) -> Measurement:
    return Measurement(stamp_ns=0, **{**dict.fromkeys(MEASUREMENT.names, 0.0), "theta_mp": theta_mp,
                                      "omega_p": 200.0, "omega_s": 100.0, "omega_d": 200.0})


TP_FULL = 500.0
"""T_p,est [N·m] of the release tests: k1_stop_push × this lies above the push they wind up, so the limit is
not what they see."""


def _refs(theta_mp_ref: float, stamp_ns: int = 0, T_p_est: float = TP_FULL) -> References:
    return References(stamp_ns=stamp_ns, r_g_ref=0.5, x_p_dot_ref=0.0, theta_mp_ref=theta_mp_ref, nu_ref=0.018,
                      T_p_est=T_p_est, T_ice=50.0, tc_locked=True, shift_mode=ShiftMode.NORMAL)


def _wound_at(stop: float, short: float, cfg: ControllerConfig = CFG) -> RatioController:
    """K1 after 3 s with its reference at ``stop`` and the servo ``short`` rad from it (as under clamping)."""
    k1 = RatioController(P, cfg)
    k1.set_reference(_refs(stop))
    for _ in range(3000):
        k1.update(0.0, _meas(stop + short))
    return k1


def _run(k1: RatioController, ref: float, n: int, stamp_ns: int = 3_000_000_000) -> list[float]:
    """n samples at reference ``ref`` with the servo exactly there (zero error): the outputs."""
    k1.set_reference(_refs(ref, stamp_ns))
    return [k1.update(0.0, _meas(ref)) for _ in range(n)]


def test_a_reference_parked_at_the_stop_from_the_start_is_at_the_stop() -> None:
    """θ_mp,ref as the reference generator computes it at r_g_min / r_g_max, exactly (no ringing below it)."""
    for stop, side in ((LOW, -1), (OD, 1)):
        k1 = RatioController(P, CFG)
        k1.set_reference(_refs(stop))
        assert k1.end_stop == side


def test_push_into_the_low_stop_fades_out_when_the_reference_leaves() -> None:
    k1 = _wound_at(LOW, 0.1)
    pushed = k1.ctrl.x_i
    assert pushed < -0.3  # wound up against the stop
    assert k1.snapshot()["end_stop"] == -1
    # the reference generator's ringing at the stop (less than k1_stop_release) does not release it
    _run(k1, LOW + 0.5 * CFG.k1_stop_release, 10, 3_000_000_000)
    assert k1.end_stop == -1
    assert k1.ctrl.x_i == pytest.approx(pushed)  # zero error: the integrator holds its value
    # leaving the stop by more than k1_stop_release: the push fades to zero over fade_s, as a ramp on top of
    # what K1 does without the release (the same run with k1_stop_release 0), so the output never steps
    plain = _wound_at(LOW, 0.1, dataclasses.replace(CFG, k1_stop_release=0.0))
    _run(plain, LOW + 0.5 * CFG.k1_stop_release, 10, 3_000_000_000)
    away = LOW + 1.5 * CFG.k1_stop_release
    out, ref = _run(k1, away, FADE + 20, 3_010_000_000), _run(plain, away, FADE + 20, 3_010_000_000)
    assert k1.end_stop == 0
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


def test_a_reference_creeping_away_slower_than_the_window_is_not_released() -> None:
    """Off the stop's band but not yet ``k1_stop_release`` away after STOP_RELEASE_WINDOW_S: no longer at the
    stop, so reaching 1 rad later does not fade out what the integrator then holds."""
    k1 = _wound_at(LOW, 0.1)
    window_ns = round(STOP_RELEASE_WINDOW_S * 1e9)
    _run(k1, LOW + 0.5 * CFG.k1_stop_release, 1, 3_000_000_000)
    assert k1.end_stop == -1
    _run(k1, LOW + 0.6 * CFG.k1_stop_release, 1, 3_000_000_000 + window_ns + 10_000_000)
    assert k1.end_stop == 0
    held = k1.ctrl.x_i
    _run(k1, LOW + 1.5 * CFG.k1_stop_release, FADE + 1, 3_000_000_000 + window_ns + 20_000_000)
    assert k1.ctrl.x_i == pytest.approx(held)
    assert k1.snapshot()["stop_release_left"] == 0


def test_safe_state_during_a_release_and_bumpless_re_entry() -> None:
    k1 = _wound_at(LOW, 0.1)
    _run(k1, LOW + 1.5 * CFG.k1_stop_release, 5)
    assert k1.snapshot()["stop_release_left"] == FADE - 5
    assert k1.safe(0.0) == 0.0
    assert k1.snapshot()["stop_release_left"] == 0
    # back from the safe state while shifting (feedforward ≠ 0): the first output is the last one, 0
    refs = References(stamp_ns=4_000_000_000, r_g_ref=0.5, x_p_dot_ref=0.004, theta_mp_ref=LOW + 2.0, nu_ref=0.018,
                      T_p_est=50.0, T_ice=50.0, tc_locked=True, shift_mode=ShiftMode.NORMAL)
    k1.set_reference(refs)
    assert abs(k1.ff) > 0.5
    assert abs(k1.update(0.0, _meas(LOW + 2.0))) < 1e-9


def test_references_handed_over_every_sample_run_as_once_per_reference() -> None:
    """The nodes hand K1 the latest references every sample, the batch runner once per reference: the same
    outputs."""
    a, b = RatioController(P, CFG), RatioController(P, CFG)
    out_a, out_b = [], []
    for k in range(600):
        ref = LOW + (0.0 if k < 200 else 0.02 * (k - 200))
        if k % 10 == 0:
            refs = References(stamp_ns=k * 1_000_000, r_g_ref=0.5, x_p_dot_ref=1e-3 if k >= 200 else 0.0,
                              theta_mp_ref=ref, nu_ref=0.018, T_p_est=50.0, T_ice=50.0, tc_locked=True,
                              shift_mode=ShiftMode.NORMAL)
            b.set_reference(refs)
        a.set_reference(refs)
        out_a.append(a.update(0.0, _meas(LOW + 0.1)))
        out_b.append(b.update(0.0, _meas(LOW + 0.1)))
    assert out_a == out_b


def test_a_design_without_an_integrator_state_has_no_release(tmp_path: Path) -> None:
    """An exported K1 (``k1_model``) keeps its integral action in its own states, not in ``x_i``: nothing to fade."""
    s = control.tf("s")
    path = export_controller(control.ss(0.2 * (s / 30 + 1) / (s / 200 + 1)), tmp_path / "k1.yaml")
    k1 = RatioController(P, dataclasses.replace(CFG, k1_model=str(path)))
    assert k1.realization.k_i == 0.0
    k1.set_reference(_refs(LOW))
    assert k1.end_stop == 0


STOPS = pytest.mark.parametrize(("name", "short", "side"), [("LOW", 0.1, -1), ("OD", -0.1, 1)])
"""Both stops: the servo ``short`` rad inside the stop's reference, ``side`` the direction into the stop."""


def _stop(name: str) -> float:
    return LOW if name == "LOW" else OD


@STOPS
def test_push_into_a_parked_stop_is_held_to_the_torque_it_serves(name: str, short: float, side: int) -> None:
    """At T_p,est 50 N·m the push settles at k1_stop_push × 50 and the integrator winds no further; at 500 N·m
    it is not limited (it winds on, 0.39 N·m after 3 s against a 0.1 rad shortfall)."""
    assert CFG.k1_stop_push * TP_FULL > 1.5
    stop = _stop(name)
    k1, free = RatioController(P, CFG), RatioController(P, CFG)
    k1.set_reference(_refs(stop, T_p_est=50.0))
    free.set_reference(_refs(stop))
    for _ in range(3000):
        k1.update(0.0, _meas(stop + short))
        free.update(0.0, _meas(stop + short))
    assert k1.end_stop == free.end_stop == side
    assert k1.push_limit == pytest.approx(CFG.k1_stop_push * 50.0)
    assert side * k1.ctrl.x_i == pytest.approx(k1.push_limit, rel=1e-9)  # it does not integrate beyond it
    assert side * free.ctrl.x_i > 1.5 * k1.push_limit
    assert k1.snapshot()["stop_push_limit"] == pytest.approx(k1.push_limit)


@STOPS
def test_a_falling_limit_decays_the_push_without_a_torque_step(name: str, short: float, side: int) -> None:
    """T_p,est 500 → 20 N·m at the stop (a throttle lift-off): the excess decays with the time constant fade_s,
    so no sample's torque moves by more than the excess × dt / fade_s."""
    stop = _stop(name)
    k1 = _wound_at(stop, short)
    pushed = side * k1.ctrl.x_i
    k1.set_reference(_refs(stop, 3_000_000_000, T_p_est=20.0))
    limit = CFG.k1_stop_push * 20.0
    assert pushed > 3.0 * limit
    out = [k1.update(0.0, _meas(stop + short)) for _ in range(10 * FADE)]
    steps = [abs(b - a) for a, b in itertools.pairwise(out)]
    assert max(steps) <= 1.05 * (pushed - limit) * CFG.dt / CFG.fade_s
    assert side * k1.ctrl.x_i == pytest.approx(limit, rel=1e-3)  # 10 time constants later: e^-10 of the excess
    # after 1 time constant, 1/e of the excess is left
    k2 = _wound_at(stop, short)
    k2.set_reference(_refs(stop, 3_000_000_000, T_p_est=20.0))
    for _ in range(FADE):
        k2.update(0.0, _meas(stop + short))
    assert side * k2.ctrl.x_i - limit == pytest.approx((pushed - limit) / math.e, rel=0.01)


@STOPS
def test_no_limit_once_the_reference_leaves_the_stop(name: str, short: float, side: int) -> None:
    """Off the stop's band (here 0.5 rad, below the release) K1 tracks with its own integrator: a servo lagging
    the reference is not held back by the limit, although the stop flag lasts for the release window."""
    stop = _stop(name)
    k1, free = _wound_at(stop, short), _wound_at(stop, short, dataclasses.replace(CFG, k1_stop_push=0.0))
    ref = stop - side * 0.5 * CFG.k1_stop_release
    for c in (k1, free):
        c.set_reference(_refs(ref, 3_000_000_000, T_p_est=20.0))
        for _ in range(200):
            c.update(0.0, _meas(ref + 2.0 * short))
    assert k1.end_stop == side  # still within the release window
    assert k1.ctrl.x_i == pytest.approx(free.ctrl.x_i, rel=1e-12)


def test_no_limit_when_off_and_away_from_the_stops() -> None:
    for cfg in (dataclasses.replace(CFG, k1_stop_push=0.0), dataclasses.replace(CFG, k1_stop_release=0.0)):
        k1 = _wound_at(LOW, 0.1, cfg)
        k1.set_reference(_refs(LOW, 3_000_000_000, T_p_est=20.0))
        held = k1.ctrl.x_i
        k1.update(0.0, _meas(LOW))  # zero error: the integrator holds
        assert k1.push_limit == math.inf  # off, or no stop detection without the release
        assert k1.ctrl.x_i == pytest.approx(held)
    # away from the stops the integrator is K1's own, whatever the torque estimate
    k1 = RatioController(P, CFG)
    k1.set_reference(_refs(LOW + 20.0, T_p_est=0.0))
    for _ in range(1000):
        k1.update(0.0, _meas(LOW + 20.1))
    assert k1.end_stop == 0
    assert -k1.ctrl.x_i > 0.1  # T_p,est 0 would allow none at a stop
    for bad in (-0.001, math.nan, math.inf):
        with pytest.raises(ConfigError, match="k1_stop_push"):
            ControllerConfig(k1_stop_push=bad)


def test_safe_state_at_the_stop_re_enters_without_a_step_and_the_limit_holds() -> None:
    """Safe state while parked at the stop, then back: the first output is the safe 0 and the integrator is
    held to the limit from there on."""
    k1 = _wound_at(LOW, 0.1)
    k1.set_reference(_refs(LOW, 3_000_000_000, T_p_est=20.0))
    assert k1.safe(0.0) == 0.0
    out = [k1.update(0.0, _meas(LOW + 0.1)) for _ in range(10 * FADE)]
    assert abs(out[0]) < 1e-9
    assert max(abs(b - a) for a, b in itertools.pairwise(out)) < 0.02
    assert -k1.ctrl.x_i <= k1.push_limit + 1e-12
