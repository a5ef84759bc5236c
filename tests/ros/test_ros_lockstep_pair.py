"""Two in-process nodes exchange the contract's messages in lockstep at 1 kHz for 2 s of sim time."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.context import Context
from rclpy.node import Node

import empact_msgs_py as m
from empact_msgs_py import ros
from empact_msgs_py.topics import spec_for_topic
from empact_ws.testing import spin_until

pytestmark = pytest.mark.ros

SAMPLES = 2000  # 2 s of sim time at 1 kHz
PERIOD_NS = 1_000_000
MEAS = spec_for_topic("/empact/measurement")
CMD = spec_for_topic("/empact/ratio_controller/command")
FIELDS = [a for j in m.Measurement.JOINTS for a in j[1:] if a is not None]


def _sample(k: int, rng: np.random.Generator) -> m.Measurement:
    return m.Measurement(stamp_ns=k * PERIOD_NS, **dict(zip(FIELDS, rng.normal(size=len(FIELDS)), strict=True)))


class Commander(Node):
    """Plays the plant: publishes sample k, waits for the answer stamped t_k, then publishes k+1."""

    def __init__(self, context: Context, samples: list[m.Measurement]) -> None:
        super().__init__("commander", context=context)
        self.samples = samples
        self.answers: list[m.PrimaryServoCommand] = []
        self.pub = self.create_publisher(ros.carrier_type(m.Measurement), MEAS.name, ros.qos_profile(MEAS.qos))
        self.create_subscription(ros.carrier_type(m.PrimaryServoCommand), CMD.name, self.on_answer,
                                 ros.qos_profile(CMD.qos))
        self.next = 0

    def publish_next(self) -> None:
        self.pub.publish(ros.to_msg(self.samples[self.next]))
        self.next += 1

    def on_answer(self, msg: object) -> None:
        self.answers.append(ros.from_msg(m.PrimaryServoCommand, msg))
        if self.next < len(self.samples):
            self.publish_next()


class Responder(Node):
    """Plays a controller: answers every measurement with a command stamped like it."""

    def __init__(self, context: Context) -> None:
        super().__init__("responder", context=context)
        self.seen: list[m.Measurement] = []
        self.pub = self.create_publisher(ros.carrier_type(m.PrimaryServoCommand), CMD.name,
                                         ros.qos_profile(CMD.qos))
        self.create_subscription(ros.carrier_type(m.Measurement), MEAS.name, self.on_measurement,
                                 ros.qos_profile(MEAS.qos))

    def on_measurement(self, msg: object) -> None:
        meas = ros.from_msg(m.Measurement, msg)
        self.seen.append(meas)
        answer = m.PrimaryServoCommand(stamp_ns=meas.stamp_ns, T=2.0 * meas.theta_mp - meas.omega_p)
        self.pub.publish(ros.to_msg(answer))


def test_lockstep_exchange_every_message_in_order_values_intact(ros_context, ros_executor) -> None:
    rng = np.random.default_rng(7)
    samples = [_sample(k, rng) for k in range(SAMPLES)]
    commander = Commander(ros_context, samples)
    responder = Responder(ros_context)
    ros_executor.add_node(commander)
    ros_executor.add_node(responder)
    spin_until(ros_executor, lambda: commander.pub.get_subscription_count() > 0
               and responder.pub.get_subscription_count() > 0, timeout_s=10.0, what="discovery")
    commander.publish_next()
    spin_until(ros_executor, lambda: len(commander.answers) == SAMPLES, timeout_s=120.0,
               what=f"{SAMPLES} answers", seen=lambda: len(commander.answers))

    assert responder.seen == samples  # every measurement, in order, bit-exact
    assert [a.stamp_ns for a in commander.answers] == [s.stamp_ns for s in samples]
    expected = [2.0 * s.theta_mp - s.omega_p for s in samples]
    assert [a.T for a in commander.answers] == expected
    assert samples[-1].stamp_ns - samples[0].stamp_ns >= 1_999_000_000
