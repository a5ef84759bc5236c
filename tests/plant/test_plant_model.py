"""Nonlinear plant: steady state, stated figures of SPEC §4, energy balance, bad input, end stops."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from empact_plant.errors import SimulationError
from empact_plant.model import OperatingPoint, Plant, PlantCommand
from empact_plant.params import load_params

P = load_params("rig-p2")


@pytest.fixture(scope="module")
def plant() -> Plant:
    return Plant(P, seed=1)


def test_settle_is_a_steady_state(plant: Plant) -> None:
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    _, t0 = plant.measure()
    for _ in range(200):
        _, t = plant.step(hold)
    assert t.stamp_ns == 200_000_000
    assert t.r_g == pytest.approx(t0.r_g, abs=1e-6)
    assert t.omega_p == pytest.approx(150.0, abs=1e-3)
    assert t.F_s == pytest.approx(t0.F_s, rel=1e-4)
    assert t.nu == pytest.approx(t0.nu, abs=1e-6)


@pytest.mark.parametrize(("T_ms", "F_s"), [(0.1, 5e3), (0.2, 10e3), (0.6, 30e3)])
def test_secondary_torque_sets_clamping_force(plant: Plant, T_ms: float, F_s: float) -> None:
    # SPEC §4: T_ms = 0.1 / 0.2 / 0.6 N·m -> F_s ≈ 5 / 10 / 30 kN (±15 %) in steady state; here reached
    # from 80 % of the torque so that the friction of the secondary actuation acts.
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.8 * T_ms, T_load=-20.0))
    cmd = dataclasses.replace(hold, T_ms=T_ms)
    for _ in range(1500):
        _, t = plant.step(cmd)
    assert t.F_s == pytest.approx(F_s, rel=0.15)


def test_friction_makes_clamping_lag_its_command(plant: Plant) -> None:
    # Figure 3.10c: after T_ms 0.2 -> 0.4 N·m the force settles near 18 kN, below the friction-free 20 kN.
    hold = plant.settle(OperatingPoint(r_g=2.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    cmd = dataclasses.replace(hold, T_mp=0.0, T_ms=0.4)
    for _ in range(2000):
        _, t = plant.step(cmd)
    assert 16e3 < t.F_s < 19.5e3


@pytest.mark.parametrize("r_g", [0.5, 1.0, 2.0])
def test_friction_holds_the_primary_servo(plant: Plant, r_g: float) -> None:
    # §3.5: friction provides the hold torque; with T_mp = 0 the ratio stays (drift < 0.2 %).
    hold = plant.settle(OperatingPoint(r_g=r_g, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    cmd = dataclasses.replace(hold, T_mp=0.0)
    for _ in range(1000):
        _, t = plant.step(cmd)
    assert t.r_g == pytest.approx(r_g, rel=2e-3)


def test_energy_balance_over_steps(plant: Plant) -> None:
    # input = dissipated + belt axial work + stored (kinetic + springs + bristles), within 0.1 % of the
    # drive power over the window (semi-implicit Euler is not exactly conservative).
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    for _ in range(20):
        plant.step(hold)
    e0 = plant.energy()
    cmd = dataclasses.replace(hold, T_mp=1.5, T_ms=0.3, T_S1=hold.T_S1 + 10.0)
    for _ in range(300):
        plant.step(cmd)
    e1 = plant.energy()
    d = {k: e1[k] - e0[k] for k in e0}
    energy_in = d["in_servo_p"] + d["in_servo_s"] + d["in_S1"] + d["in_S2"]
    energy_out = d["dissipated"] + d["road_load"] + d["belt_axial"] + d["kinetic"] + d["springs"] + d["bristles"]
    assert d["in_servo_p"] > 1.0  # the primary servo did work (a shift happened)
    assert d["dissipated"] > 0.0
    assert abs(energy_in - energy_out) < 1e-3 * abs(d["in_S1"])


def test_non_finite_command_is_rejected_and_counted(plant: Plant) -> None:
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2))
    plant.step(hold)
    meas, _ = plant.step(dataclasses.replace(hold, T_mp=math.nan, T_S2=math.inf))
    assert plant.counters["non_finite_T_mp"] == 1
    assert plant.counters["non_finite_T_S2"] == 1
    assert math.isfinite(meas.T_mp)
    assert meas.T_mp == pytest.approx(hold.T_mp, abs=0.05)  # previous value held
    assert all(math.isfinite(v) for v in meas.to_arrays()[1])


def test_out_of_limit_torque_is_saturated_and_counted(plant: Plant) -> None:
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2))
    before = plant.counters["saturated_T_ms"]
    meas, _ = plant.step(dataclasses.replace(hold, T_ms=5.0))
    assert plant.counters["saturated_T_ms"] == before + 1
    assert meas.T_ms == pytest.approx(P.servo_s.T_max, abs=0.02)


@pytest.mark.parametrize(("r_g", "T_mp"), [(2.2, 2.0), (0.42, -2.0)])
def test_sheave_end_stop_holds(plant: Plant, r_g: float, T_mp: float) -> None:
    # The servo keeps pushing the sheaves into their end stops (LOW 0.4 / OD 2.26): the stops hold.
    hold = plant.settle(OperatingPoint(r_g=r_g, omega_p=150.0, T_ms=0.2))
    cmd = PlantCommand(T_mp=T_mp, T_ms=0.2, T_S1=hold.T_S1, T_S2=0.0)
    for _ in range(1000):
        _, truth = plant.step(cmd)
    assert P.geometry.r_g_min * 0.995 <= truth.r_g <= P.geometry.r_g_max * 1.005
    assert truth.F_s > 0.0
    assert truth.F_p > 0.0


def test_non_finite_state_raises(plant: Plant) -> None:
    hold = plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2))
    plant.X[0] = math.nan
    with pytest.raises(SimulationError, match="non-finite"):
        plant.step(hold)


def test_same_seed_same_measurements() -> None:
    a, b = Plant(P, seed=7), Plant(P, seed=7)
    op = OperatingPoint(r_g=0.8, omega_p=120.0, T_ms=0.25, T_load=-30.0)
    ha, hb = a.settle(op), b.settle(op)
    for _ in range(50):
        ma, _ = a.step(ha)
        mb, _ = b.step(hb)
    assert ma == mb


def test_sub_stepping_converges() -> None:
    # The default 4 sub-steps against 16 over a shift, a load step and a clamping step (first-order scheme).
    runs = {}
    for n_sub in (4, 16):
        pl = Plant(P, n_sub=n_sub)
        hold = pl.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-50.0))
        out = []
        for k in range(1500):
            cmd = PlantCommand(T_mp=hold.T_mp + (1.0 if 200 < k < 1000 else 0.0), T_ms=0.2 + (0.1 if k > 1200 else 0.0),
                               T_S1=hold.T_S1, T_S2=hold.T_S2 + (-20.0 if k > 600 else 0.0))
            _, t = pl.step(cmd)
            out.append((t.r_g, t.nu, t.F_s))
        runs[n_sub] = np.asarray(out)
    diff = np.max(np.abs(runs[4] - runs[16]), axis=0)
    assert diff[0] < 5e-3  # r_g
    assert diff[1] < 2e-4  # ν
    assert diff[2] < 0.05 * 15e3  # F_s
