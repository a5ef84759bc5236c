"""Driver of §7.3: PI design (≈ 1 Hz), speed step on a point-mass vehicle, idle guard, torque split."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from empact_strategy.driver import Driver, DriverParams, pi_gains
from empact_strategy.engine import RPM, EngineModel
from empact_strategy.errors import ParameterError
from empact_strategy.vehicle import Driveline, RoadLoad

ROAD = RoadLoad()
LINE = Driveline()


def make() -> Driver:
    return Driver(EngineModel(), ROAD, LINE)


@pytest.mark.parametrize("zeta", [0.7, 1.0, 1.5])
def test_pi_gains_give_1Hz_closed_loop_bandwidth(zeta: float) -> None:
    K_p, K_i = pi_gains(1360.0, 1.0, zeta)
    loop = control.tf([K_p, K_i], [1360.0, 0.0, 0.0])
    bw = control.bandwidth(control.feedback(loop, 1))
    assert bw / (2 * math.pi) == pytest.approx(1.0, rel=5e-3)  # control uses −3 dB, the design 1/√2


def test_pi_follows_a_speed_step_on_a_point_mass() -> None:
    """Vehicle m v̇ = T_wheel / r − F_road(v), ideal transmission at r_g = 0.8, TC locked (test model)."""
    drv = make()
    r_g, dt_sim, v = 0.8, 1e-3, 10.0
    v_ref = 10.2
    out = drv.update(0.01, 10.0, 0.0, v, v / (ROAD.r_wheel * r_g * LINE.i_FDR), r_g, True)
    ts, vs = [], []
    for k in range(4000):
        if k % 10 == 0:
            w_e = v / (ROAD.r_wheel * r_g * LINE.i_FDR)
            out = drv.update(0.01, v_ref, 0.0, v, w_e, r_g, True)
        T_wheel = float(LINE.engine_to_wheel_torque(out.T_e, r_g)) - out.T_brake
        v += dt_sim * (T_wheel / ROAD.r_wheel - float(ROAD.force(v))) / ROAD.mass
        ts.append((k + 1) * dt_sim)
        vs.append(v)
    t, y = np.array(ts), (np.array(vs) - 10.0) / 0.2
    # the designed loop (ζ = 1, ω_n from pi_gains): y = 1 − e^{−ωt} + ωt e^{−ωt}
    w_n = drv.K_i / drv.K_p * 2.0
    ideal = 1.0 - np.exp(-w_n * t) + w_n * t * np.exp(-w_n * t)
    # 100 Hz sampling and the 50 ms engine torque response make it lag the continuous design a little
    assert np.abs(y - ideal).max() < 0.25
    t50, t50_ideal = t[np.argmax(y >= 0.5)], t[np.argmax(ideal >= 0.5)]  # first crossings of 50 %
    assert t50 == pytest.approx(t50_ideal, abs=0.1)
    assert abs(y[-1] - 1.0) < 0.02
    assert y.max() < 1.25


def test_idle_guard_takes_over_below_idle() -> None:
    drv = make()
    w_e = 700.0 * RPM
    out = drv.update(0.01, 2.0, -1.0, 3.0, w_e, 0.4, False)  # the cycle asks for braking
    assert out.T_e == pytest.approx(DriverParams().K_idle * (764.0 - 700.0) * RPM)
    assert out.T_brake > 0.0
    assert out.throttle > 0.0
    drv.reset()  # a fresh engine torque response (it lags a change of request by τ_engine)
    above = drv.update(0.01, 2.0, -1.0, 3.0, 900.0 * RPM, 0.4, False)
    assert above.T_e == pytest.approx(EngineModel().closed_throttle_torque(900.0 * RPM))


def test_torque_split_engine_braking_then_brakes() -> None:
    drv = make()
    eng = EngineModel()
    w_e = 2000 * RPM
    out = drv.update(0.01, 15.0, -1.2, 15.5, w_e, 1.5, True)
    T0 = eng.closed_throttle_torque(w_e)
    assert out.T_e == pytest.approx(T0)  # closed throttle
    assert out.throttle == pytest.approx(0.0, abs=1e-12)
    # wheel torque = engine braking + brakes = the demand
    T_w_demand = out.T_e_demand / (1.5 * LINE.i_FDR)
    assert T_w_demand < 0.0
    assert float(LINE.engine_to_wheel_torque(out.T_e, 1.5)) - out.T_brake == pytest.approx(T_w_demand, rel=1e-9)


def test_drive_torque_is_back_computed_to_throttle() -> None:
    drv = make()
    w_e = 1800 * RPM
    out = drv.update(0.01, 15.0, 0.5, 15.0, w_e, 1.2, True)
    assert out.T_brake == 0.0
    assert EngineModel().torque(out.throttle, w_e) == pytest.approx(out.T_e, abs=1e-9)


def test_standstill_hold_and_reset() -> None:
    drv = make()
    drv.integral = 500.0
    out = drv.update(0.01, 0.0, 0.0, 0.1, 764 * RPM, 0.4, False)
    assert out.T_brake == pytest.approx(DriverParams().brake_hold)
    assert drv.integral == 0.0


def test_validation() -> None:
    with pytest.raises(ParameterError):
        DriverParams(f_bw=0.0)
    with pytest.raises(ParameterError):
        pi_gains(-1.0, 1.0)
