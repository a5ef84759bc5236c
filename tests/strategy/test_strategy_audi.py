"""The Audi chassis-dyno pedal cycle of §7.4 on a toy vehicle: phases, kickdowns, hard stop, TC, OD 1.95.

Toy vehicle (written here, not a plant): the variator follows r_g,ref, the TC is rigid when locked and
T_tc = b (ω_e² − ω_p²) when open, the wheels carry the 1360 kg vehicle with the road load of
:class:`RoadLoad` (what the plant's vehicle section models), and T_S2 is the brake. Stepped at the
strategy rate (10 ms) to keep the 540 s cycle fast.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from empact_msgs_py.types import Measurement, ShiftMode
from empact_plant.params import load_params
from empact_strategy.cycles import audi_a3_script
from empact_strategy.source import DriveCycleSource

AUDI = load_params("audi-a3")
FIELDS = [f.name for f in dataclasses.fields(Measurement) if f.name != "stamp_ns"]


@pytest.fixture(scope="module")
def audi_run() -> dict[str, np.ndarray]:
    src = DriveCycleSource.from_config(AUDI, {"kind": "drive-cycle", "cycle": "audi-a3"})
    dl, road = src.driveline, src.road
    J_e, b_tc, dt = 0.3, 0.0025, 0.01
    v, w_e, r_g, theta = 0.0, 80.0, 0.4, 0.0
    theta_d = theta_l = 0.0  # encoder angles of engine and wheels (the source differences them)
    rows = []
    for k in range(54000):
        w_wheel = v / dl.r_wheel
        w_s = w_wheel / dl.i_FDR
        vals = dict.fromkeys(FIELDS, 0.0)
        vals.update(omega_l=w_wheel * dl.r_GB, omega_s=w_s, omega_p=w_s / r_g, omega_d=w_e, theta_mp=theta,
                    theta_d=theta_d, theta_l=theta_l)
        out = src.update(Measurement(stamp_ns=k * 10_000_000, **vals), None)
        assert out.references is not None
        assert out.motor is not None
        assert out.tc is not None
        assert out.driver is not None
        refs = out.references
        rows.append((k * dt, v, w_e, refs.r_g_ref, float(refs.shift_mode), float(out.tc.lock), out.motor.T_S1,
                     out.motor.T_S2, out.driver.throttle, abs(refs.x_p_dot_ref)))
        r_g, theta = refs.r_g_ref, refs.theta_mp_ref
        w_p = v / (dl.r_wheel * r_g * dl.i_FDR)
        if out.tc.lock:
            w_e, T_p = w_p, out.motor.T_S1
        else:
            T_p = b_tc * (w_e**2 - w_p**2)
            w_e = max(0.0, w_e + dt * (out.motor.T_S1 - T_p) / J_e)
        T_wheel = T_p / (r_g * dl.i_FDR) + out.motor.T_S2 * dl.r_GB - float(road.wheel_torque(v))
        v = max(0.0, v + dt * T_wheel / dl.J_load_side * dl.r_wheel)
        theta_d += dt * w_e
        theta_l += dt * v / dl.r_wheel * dl.r_GB
    names = ("t", "v", "w_e", "r_g", "mode", "tc", "T_e", "T_S2", "throttle", "x_dot")
    data = np.array(rows)
    return {n: data[:, i] for i, n in enumerate(names)}


def test_script_runs_the_phases(audi_run) -> None:
    d = audi_run
    t, kmh = d["t"], d["v"] * 3.6
    assert kmh[(t > 20) & (t < 100)].max() >= 70.0  # 55 % launch to 70 km/h
    assert kmh[(t > 100) & (t < 140)].min() <= 12.5  # soft braking to 12 km/h
    assert kmh[(t > 200) & (t < 260)].mean() == pytest.approx(80.0, abs=2.0)  # 50 % to 80 km/h, held
    assert kmh[-100:].max() < 1.0  # standstill at the end
    assert t[-1] == pytest.approx(539.99)  # ran to the end of the script


def test_tc_schedule_kickdowns_and_hard_braking(audi_run) -> None:
    d = audi_run
    t = d["t"]
    locked = d["tc"] > 0.5
    assert np.all(locked[(t >= 239.0) & (t < 521.0)])
    assert not np.any(locked[(t < 239.0) | (t >= 521.0)])
    kick = d["mode"] == float(ShiftMode.KICKDOWN)
    for k in range(5):  # each 60 % kickdown is detected
        t0 = 260.0 + 40.0 * k
        assert np.any(kick[(t >= t0) & (t < t0 + 3.5)])
    emergency = d["mode"] == float(ShiftMode.EMERGENCY)
    assert np.any(emergency[(t >= 518.0) & (t < 530.0)])
    assert not np.any(emergency[t < 518.0])
    assert d["T_S2"].min() < -1000.0  # the hard stop brakes through the load side


def test_od_limit_and_rate_limits(audi_run) -> None:
    d = audi_run
    assert d["r_g"].max() <= 1.95 + 1e-9
    limits = np.select([d["mode"] == 2.0, d["mode"] == 1.0], [10e-3, 6e-3], 4e-3)
    assert np.all(d["x_dot"] <= limits + 1e-15)
    assert d["x_dot"][d["mode"] == 2.0].max() > 6e-3  # emergency braking uses more than the kickdown limit


def test_script_is_deterministic_and_resettable() -> None:
    s = audi_a3_script()
    a = [s.update(float(t), 5.0) for t in range(0, 20)]
    s.reset()
    b = [s.update(float(t), 5.0) for t in range(0, 20)]
    assert a == b
    assert s.duration == 540.0
