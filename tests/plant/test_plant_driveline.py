"""Driveline (§3.1, §A.2–A.3): motor limits, open TC (eq. 3.1), road load."""

from __future__ import annotations

import numpy as np
import pytest

from empact_plant.driveline import road_load_torque, s1_limit, tc_open_torques
from empact_plant.params import load_params


def test_rig_motor_limit() -> None:
    d = load_params("rig-p2").driveline
    w, t = np.asarray(d.S1_speed), np.asarray(d.S1_torque)
    assert s1_limit(w, t, 100.0) == pytest.approx(267.0)
    rpm = 4000.0 * 2 * np.pi / 60.0
    assert s1_limit(w, t, rpm) * rpm == pytest.approx(78e3, rel=0.02)  # constant power to 5000 rpm
    assert s1_limit(w, t, 600.0) == 0.0  # beyond 5000 rpm


def test_engine_full_load_points() -> None:
    d = load_params("audi-a3").driveline
    w, t = np.asarray(d.S1_speed), np.asarray(d.S1_torque)
    assert s1_limit(w, t, 3500 * 2 * np.pi / 60) == pytest.approx(210.0, rel=0.01)
    w6000 = 6000 * 2 * np.pi / 60
    assert s1_limit(w, t, w6000) * w6000 == pytest.approx(110e3, rel=0.01)


def test_open_tc_eq_3_1() -> None:
    d = load_params("rig-p2").driveline
    r, a, b = np.asarray(d.tc_r), np.asarray(d.tc_alpha), np.asarray(d.tc_b)
    T_imp, T_tur = tc_open_torques(r, a, b, 200.0, 0.0)  # stall
    assert T_imp == pytest.approx(b[0] * 200.0**2)
    assert T_tur == pytest.approx(a[0] * T_imp)
    T_imp, T_tur = tc_open_torques(r, a, b, 200.0, 200.0)  # r_tc = 1: no torque
    assert T_imp == pytest.approx(0.0)


def test_road_load() -> None:
    v = 20.0
    torque = road_load_torque(v, 1360.0, 0.012, 1.2, 0.7, 0.31)
    assert torque == pytest.approx((1360 * 9.81 * 0.012 * np.tanh(200.0) + 0.5 * 1.2 * 0.7 * 400.0) * 0.31)
    assert road_load_torque(-v, 1360.0, 0.012, 1.2, 0.7, 0.31) == pytest.approx(-torque)
