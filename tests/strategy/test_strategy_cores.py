"""DriverCore + StrategyCore, run as the two nodes run them, give exactly what DriveCycleSource gives.

"As the nodes run them": each core gets only the due measurements, every message crosses a carrier
round trip (what a topic does to it), the driver answers sample k from the strategy's references of
k − 1 and the strategy answers k from the driver's signals of k. The closed loop is a toy (written
here, not a plant) driven by the composed source; both sides see the very same measurements.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import pytest

from empact_msgs_py.lockstep import is_due
from empact_msgs_py.types import DriverSignals, Measurement, References, _Base
from empact_plant.params import load_params
from empact_strategy.config import CycleConfig
from empact_strategy.driver_core import DriverAnswer, DriverCore
from empact_strategy.errors import ParameterError, StampError
from empact_strategy.source import DriveCycleSource
from empact_strategy.strategy_core import StrategyAnswer, StrategyCore

FIELDS = [f.name for f in dataclasses.fields(Measurement) if f.name != "stamp_ns"]
MS = 1_000_000


def carrier(msg: Any) -> Any:
    """The message as a subscriber gets it (JointState arrays and back, with the contract's checks)."""
    assert isinstance(msg, _Base)
    names, pos, vel, eff = msg.to_arrays()  # type: ignore[attr-defined]
    return type(msg).from_arrays(msg.stamp_ns, names, pos, vel, eff)  # type: ignore[attr-defined]


class NodePair:
    """The driver and strategy nodes' order of answers, without ROS."""

    def __init__(self, params: Any, cfg: dict[str, Any]) -> None:
        config = CycleConfig.from_config(params, cfg)
        self.driver = DriverCore(params, config)
        self.strategy = StrategyCore(params, config)
        self.period_ns = config.period_ns
        self.references: References | None = None

    def answer(self, m: Measurement) -> tuple[DriverAnswer, StrategyAnswer] | None:
        if not is_due(m.stamp_ns, self.period_ns):
            return None
        drv = self.driver.update(carrier(m), self.references)
        strat = self.strategy.update(carrier(m), carrier(drv.signals))
        self.references = carrier(strat.references)
        return drv, strat


def closed_loop(params: Any, cfg: dict[str, Any], seconds: float, dt_ms: int) -> dict[str, int]:
    """Toy closed loop on the composed source; the node pair answers alongside. Returns mode counts."""
    src = DriveCycleSource.from_config(params, cfg)
    pair = NodePair(params, cfg)
    dl, road = src.driveline, src.road
    J_e, b_tc, dt = 0.3, 0.0025, dt_ms * 1e-3
    v, w_e, r_g, theta = 0.0, 80.0, 0.4, src.reference.map.x_p_of(0.4) * params.actuation.r_p
    theta_d = theta_l = 0.0
    T_d, motor, locked = 0.0, (0.0, 0.0), False
    seen = {"tc_switches": 0, "kickdown": 0, "emergency": 0, "braking": 0, "answers": 0}
    for k in range(round(seconds * 1000) // dt_ms):
        w_wheel = v / dl.r_wheel
        w_s = w_wheel / dl.i_FDR
        vals = dict.fromkeys(FIELDS, 0.0)
        vals.update(omega_l=w_wheel * dl.r_GB, omega_s=w_s, omega_p=w_s / r_g, omega_d=w_e, theta_mp=theta,
                    theta_d=theta_d, theta_l=theta_l, T_d=T_d)
        m = Measurement(stamp_ns=k * dt_ms * MS, **vals)
        out = src.update(m, None)
        nodes = pair.answer(m)
        assert (out.references is None) == (nodes is None)
        if nodes is not None:
            drv, strat = nodes
            assert out.motor == drv.motor
            assert out.driver == drv.signals
            assert out.references == strat.references
            assert out.tc == strat.tc
            refs = strat.references
            seen["answers"] += 1
            seen["tc_switches"] += strat.tc.lock != locked
            seen["kickdown"] += refs.shift_mode.name == "KICKDOWN"
            seen["emergency"] += refs.shift_mode.name == "EMERGENCY"
            seen["braking"] += drv.signals.a_brake > 0.0
            locked, motor = strat.tc.lock, (drv.motor.T_S1, drv.motor.T_S2)
            r_g, theta = refs.r_g_ref, refs.theta_mp_ref
        w_p = v / (dl.r_wheel * r_g * dl.i_FDR)
        if locked:
            w_e, T_p = w_p, motor[0]
        else:
            T_p = b_tc * (w_e**2 - w_p**2)
            w_e = max(0.0, w_e + dt * (motor[0] - T_p) / J_e)
        T_d = T_p / (r_g * dl.i_FDR)
        T_road = 0.0 if dl.emulate_vehicle else float(road.wheel_torque(v))
        v = max(0.0, v + dt * (T_d + motor[1] * dl.r_GB - T_road) / dl.J_load_side * dl.r_wheel)
        theta_d += dt * w_e
        theta_l += dt * v / dl.r_wheel * dl.r_GB
    return seen


def test_ftp72_on_the_rig_cores_equal_the_composed_source() -> None:
    seen = closed_loop(load_params("rig-p2"), {"kind": "drive-cycle", "cycle": "ftp72"}, 60.0, dt_ms=1)
    assert seen["answers"] == 6000
    assert seen["tc_switches"] >= 1  # the driver's one-sample-late TC state is exercised
    assert seen["braking"] > 0


def test_audi_pedal_script_cores_equal_the_composed_source() -> None:
    seen = closed_loop(load_params("audi-a3"), {"kind": "drive-cycle", "cycle": "audi-a3"}, 150.0, dt_ms=10)
    assert seen["answers"] == 15000
    assert seen["kickdown"] > 0
    assert seen["braking"] > 0


def _measurement(stamp_ns: int) -> Measurement:
    vals = dict.fromkeys(FIELDS, 0.0)
    vals.update(omega_d=80.0, omega_p=80.0, omega_s=32.0, omega_l=32.0 * 3.0)
    return Measurement(stamp_ns=stamp_ns, **vals)


def test_cores_refuse_inputs_of_another_sample() -> None:
    rig = load_params("rig-p2")
    config = CycleConfig.from_config(rig, {"cycle": "ftp72"})
    driver, strategy = DriverCore(rig, config), StrategyCore(rig, config)
    first = driver.update(_measurement(0), None)
    refs = strategy.update(_measurement(0), first.signals).references
    with pytest.raises(StampError, match="driver signals stamped 0 ns given for the sample at 10000000 ns"):
        strategy.update(_measurement(10 * MS), first.signals)  # stale driver signals
    with pytest.raises(StampError, match="previous sample"):
        driver.update(_measurement(0), refs)  # references of the very sample the driver answers
    later = driver.update(_measurement(10 * MS), refs)
    assert isinstance(later.signals, DriverSignals)
    assert later.signals.stamp_ns == later.motor.stamp_ns == 10 * MS


@pytest.mark.parametrize("f_hz", [0.0, 1.0])
def test_variogram_throttle_filter(f_hz: float) -> None:
    """``variogram.throttle_filter_hz``: the variogram reads a first-order filtered throttle (0: the raw one).
    A throttle step from 0.2 to 0.8 at t = 1 s: with 1 Hz, after 0.1 s the variogram reads 0.2 + 0.6·(1 −
    e^(−2π·0.1)) and the ratio target follows that throttle, not the raw one."""
    rig = load_params("rig-p2")
    config = CycleConfig.from_config(rig, {"cycle": "ftp72", "variogram": {"throttle_filter_hz": f_hz}})
    strategy = StrategyCore(rig, config)
    vals = dict.fromkeys(FIELDS, 0.0)
    vals.update(omega_d=200.0, omega_p=200.0, omega_s=200.0, omega_l=600.0)

    def signals(k: int, phi: float) -> DriverSignals:
        return DriverSignals(stamp_ns=k * 10 * MS, v_ref=10.0, v=10.0, throttle=phi, T_e_demand=50.0, T_brake=0.0,
                             T_e=50.0, omega_e=200.0, a_brake=0.0)

    for k in range(110):
        phi = 0.2 if k < 100 else 0.8
        strategy.update(Measurement(stamp_ns=k * 10 * MS, **vals), signals(k, phi))
    read = strategy._phi
    expected = 0.8 if f_hz == 0.0 else 0.2 + 0.6 * (1.0 - math.exp(-2 * math.pi * f_hz * 0.1))
    assert read == pytest.approx(expected, abs=1e-9)
    with pytest.raises(ParameterError, match="throttle_filter_hz"):
        CycleConfig.from_config(rig, {"cycle": "ftp72", "variogram": {"throttle_filter_hz": -1.0}})
