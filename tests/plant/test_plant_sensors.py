"""Sensors (§A.1–A.2): encoder quantization, Hall speed estimation (slip error ≤ ±0.2 %), seeded noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from empact_plant.model import OperatingPoint, Plant
from empact_plant.params import load_params

P = load_params("rig-p2")


@pytest.fixture(scope="module")
def plant() -> Plant:
    return Plant(P, seed=11)


def test_encoder_quantization(plant: Plant) -> None:
    hold = plant.settle(OperatingPoint(r_g=1.3, omega_p=150.0, T_ms=0.25, T_load=-20.0))
    q = 2 * math.pi / (4 * 2048)
    for _ in range(20):
        meas, _ = plant.step(hold)
        for angle in (meas.theta_mp, meas.theta_ms):
            assert angle / q == pytest.approx(round(angle / q), abs=1e-6)
    # Drive motor: 1024 counts per revolution.
    q_d = 2 * math.pi / 1024
    assert meas.theta_d / q_d == pytest.approx(round(meas.theta_d / q_d), abs=1e-6)


@pytest.mark.parametrize("omega_p", [80.0, 150.0, 400.0])
def test_hall_speed_ratio_error_within_0_2_percent(plant: Plant, omega_p: float) -> None:
    # §4.1: the largest slip estimation error is ±0.2 %; the speed-ratio part of ν̂ = 1 − ω̂_s/(ω̂_p r̂_g).
    hold = plant.settle(OperatingPoint(r_g=0.8, omega_p=omega_p, T_ms=0.25, T_load=-30.0))
    errors = []
    for _ in range(300):
        meas, truth = plant.step(hold)
        errors.append(meas.omega_s / meas.omega_p - truth.omega_s / truth.omega_p)
    rel = np.abs(np.asarray(errors)) / (truth.omega_s / truth.omega_p)
    assert np.max(rel) <= 2e-3
    assert np.max(rel) > 0.0  # the estimate is not the true value


def test_torque_noise_level_and_seed(plant: Plant) -> None:
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    t_s2 = [plant.step(hold)[0].T_S2 for _ in range(400)]
    assert np.std(t_s2) == pytest.approx(P.sensors.torque_noise, rel=0.25)
    other = Plant(P, seed=12)
    h2 = other.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    assert other.step(h2)[0].T_S2 != plant.step(hold)[0].T_S2


def test_motor_encoder_speed_resolution(plant: Plant) -> None:
    # 1024 counts per revolution differenced over 10 ms: within 2π/1024/0.01 = 0.61 rad/s of the truth.
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    for _ in range(50):
        meas, _ = plant.step(hold)
        assert abs(meas.omega_d - 150.0) < 0.7
