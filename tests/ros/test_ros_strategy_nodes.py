"""The driver and strategy nodes in lockstep: who waits for what, by stamp, on an isolated domain."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest
from rclpy.node import Node

from empact_msgs_py import ros
from empact_msgs_py.types import DriverSignals, Measurement, References, TcCommand
from empact_plant.params import load_params
from empact_strategy.config import CycleConfig
from empact_strategy.driver_core import DriverCore
from empact_strategy.nodes.driver_node import DriverNode
from empact_strategy.nodes.strategy_node import StrategyNode
from empact_strategy.strategy_core import StrategyCore
from empact_ws.testing import spin_until

pytestmark = pytest.mark.ros

MS = 1_000_000
RIG = load_params("rig-p2")
CONFIG = CycleConfig.from_config(RIG, {"kind": "drive-cycle", "cycle": "ftp72"})
FIELDS = [f.name for f in dataclasses.fields(Measurement) if f.name != "stamp_ns"]


def _measurement(stamp_ns: int) -> Measurement:
    vals = dict.fromkeys(FIELDS, 0.0)
    vals.update(omega_d=80.0, omega_p=80.0, omega_s=32.0, omega_l=96.0, theta_d=80.0 * stamp_ns * 1e-9)
    return Measurement(stamp_ns=stamp_ns, **vals)


class Rig(Node):
    """Plays plant and the other node: publishes measurements and signals, records every answer."""

    def __init__(self, context: Any) -> None:
        super().__init__("test_rig", context=context)
        self.pub = {t: ros.create_publisher(self, t) for t in ("/empact/measurement", "/empact/driver",
                                                                "/empact/references")}
        self.got: dict[str, list[Any]] = {}
        for topic, cls in (("/empact/references", References), ("/empact/tc_command", TcCommand),
                           ("/empact/driver", DriverSignals), ("/empact/motor_command", None)):
            self.got[topic] = []
            ros.create_subscription(self, topic, lambda msg, t=topic, c=cls: self.got[t].append(
                ros.from_msg(c, msg) if c is not None else ros.stamp_to_ns(msg.header.stamp)))

    def send(self, topic: str, obj: Any) -> None:
        self.pub[topic].publish(ros.to_msg(obj))


def _settle(executor: Any, seconds: float = 0.3) -> None:
    """Spin a while so anything in flight is delivered (used to show that nothing comes)."""
    import time

    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)


def _connected(executor: Any, rig: Rig, topics: tuple[str, ...], answers: list[Any]) -> None:
    """Until the rig's publishers of ``topics`` and the node's ``answers`` publishers are matched."""
    spin_until(executor, lambda: all(rig.pub[t].get_subscription_count() > 0 for t in topics)
               and all(p.get_subscription_count() > 0 for p in answers), timeout_s=10.0, what="discovery")


def test_strategy_answers_only_with_the_driver_signals_of_the_same_stamp(ros_context, ros_executor) -> None:
    strategy = StrategyNode(StrategyCore(RIG, CONFIG), ros_context)
    rig = Rig(ros_context)
    ros_executor.add_node(strategy)
    ros_executor.add_node(rig)
    _connected(ros_executor, rig, ("/empact/measurement", "/empact/driver"), [strategy.pub_refs, strategy.pub_tc])
    drivers = DriverCore(RIG, CONFIG)
    first = drivers.update(_measurement(0), None).signals

    rig.send("/empact/measurement", _measurement(0))
    rig.send("/empact/measurement", _measurement(MS))  # not due at 100 Hz: never answered
    _settle(ros_executor)
    assert rig.got["/empact/references"] == []  # no driver signals yet: no answer
    assert strategy.sync.pending() == 1

    rig.send("/empact/driver", first)
    spin_until(ros_executor, lambda: len(rig.got["/empact/tc_command"]) == len(rig.got["/empact/references"]) == 1,
               timeout_s=5.0, what="answer to 0 ns")
    assert [r.stamp_ns for r in rig.got["/empact/references"]] == [0]
    assert rig.got["/empact/tc_command"][0].stamp_ns == 0

    rig.send("/empact/measurement", _measurement(10 * MS))
    rig.send("/empact/driver", dataclasses.replace(first, stamp_ns=20 * MS))  # another sample's signals
    _settle(ros_executor)
    assert [r.stamp_ns for r in rig.got["/empact/references"]] == [0]  # neither stale nor mismatched
    assert strategy.sync.pending() == 1
    assert strategy.answered == 1


def test_driver_answers_first_then_waits_for_the_previous_references(ros_context, ros_executor) -> None:
    driver = DriverNode(DriverCore(RIG, CONFIG), ros_context)
    rig = Rig(ros_context)
    ros_executor.add_node(driver)
    ros_executor.add_node(rig)
    _connected(ros_executor, rig, ("/empact/measurement", "/empact/references"),
               [driver.pub_driver, driver.pub_motor])
    strategy = StrategyCore(RIG, CONFIG)

    rig.send("/empact/measurement", _measurement(0))  # the first sample goes without references
    spin_until(ros_executor, lambda: len(rig.got["/empact/driver"]) == len(rig.got["/empact/motor_command"]) == 1,
               timeout_s=5.0, what="answer to 0 ns")
    signals = rig.got["/empact/driver"][0]
    assert signals.stamp_ns == 0
    assert rig.got["/empact/motor_command"] == [0]

    rig.send("/empact/measurement", _measurement(10 * MS))
    _settle(ros_executor)
    assert len(rig.got["/empact/driver"]) == 1  # waits for the strategy's answer to 0 ns
    refs = strategy.update(_measurement(0), signals).references
    rig.send("/empact/references", refs)
    spin_until(ros_executor, lambda: len(rig.got["/empact/driver"]) == len(rig.got["/empact/motor_command"]) == 2,
               timeout_s=5.0, what="answer to 10 ms")
    assert rig.got["/empact/driver"][1].stamp_ns == 10 * MS
    assert rig.got["/empact/motor_command"] == [0, 10 * MS]
