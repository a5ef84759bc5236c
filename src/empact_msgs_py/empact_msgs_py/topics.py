"""Topic names, carrier types, QoS profiles and rates of the graph: all in one place (SPEC §3)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from empact_msgs_py.errors import UnknownTopicError
from empact_msgs_py.types import (
    Diagnostics,
    Disturbance,
    DriverSignals,
    GroundTruth,
    Measurement,
    MotorCommand,
    PrimaryServoCommand,
    References,
    SecondaryServoCommand,
    TcCommand,
    _Base,
)

__all__ = [
    "CONTROL_RATE_HZ",
    "DIAGNOSTICS",
    "DISTURBANCE",
    "DRIVER",
    "GROUND_TRUTH",
    "MEASUREMENT",
    "MOTOR_COMMAND",
    "RATIO_COMMAND",
    "REFERENCES",
    "SLIP_COMMAND",
    "STRATEGY_RATE_HZ",
    "TC_COMMAND",
    "TOPICS",
    "VELOCITY_COMMAND",
    "QosKind",
    "TopicSpec",
    "spec_for_topic",
    "spec_for_type",
]

CONTROL_RATE_HZ = 1000.0
"""Plant, K1, K2, K3 and recorder rate [Hz]: the thesis' control rate (§A.2)."""
STRATEGY_RATE_HZ = 100.0
"""Default strategy and driver rate [Hz] (configurable per node)."""


class QosKind(Enum):
    """QoS profile families; :func:`empact_msgs_py.ros.qos_profile` builds the rclpy profile.

    ``STREAM``: reliable, transient-local, keep-last 1000 — nothing is lost in lockstep (the plant never
    runs more than one sample ahead), a slow subscriber in free-run gets a second of buffer, and an
    answer published before a peer's subscription has matched (a process that came up late, DDS
    discovery still going on between several processes) reaches it when it matches instead of being
    lost: without this the first references of a run could miss a controller and stall the lockstep.
    A late joiner gets at most the last 1000 samples of each publisher.
    ``LATCHED``: reliable, transient-local, keep-last 1 — the last value reaches late joiners.
    ``DIAGNOSTICS``: reliable, volatile, keep-last 100.
    """

    STREAM = "stream"
    LATCHED = "latched"
    DIAGNOSTICS = "diagnostics"


@dataclass(frozen=True, slots=True)
class TopicSpec:
    """One topic of the graph."""

    name: str
    message: type[_Base]
    carrier: str
    qos: QosKind
    rate_hz: float | None
    publisher: str
    description: str


MEASUREMENT = "/empact/measurement"
GROUND_TRUTH = "/empact/ground_truth"
RATIO_COMMAND = "/empact/ratio_controller/command"
VELOCITY_COMMAND = "/empact/velocity_controller/command"
SLIP_COMMAND = "/empact/slip_controller/command"
MOTOR_COMMAND = "/empact/motor_command"
DISTURBANCE = "/empact/disturbance"
REFERENCES = "/empact/references"
DRIVER = "/empact/driver"
TC_COMMAND = "/empact/tc_command"
DIAGNOSTICS = "/diagnostics"
"""The topic names; :data:`TOPICS` says what each carries."""

_JS = "sensor_msgs/msg/JointState"

TOPICS: tuple[TopicSpec, ...] = (
    TopicSpec(MEASUREMENT, Measurement, _JS, QosKind.STREAM, CONTROL_RATE_HZ, "plant",
              "rig sensors: servo angles, shaft speeds, torques"),
    TopicSpec(GROUND_TRUTH, GroundTruth, _JS, QosKind.STREAM, CONTROL_RATE_HZ, "plant",
              "simulator state: sheaves, clamping forces, belt torques, ratio, slip"),
    TopicSpec(RATIO_COMMAND, PrimaryServoCommand, _JS, QosKind.STREAM, CONTROL_RATE_HZ,
              "ratio_controller", "K1 torque on the primary servo"),
    TopicSpec(VELOCITY_COMMAND, SecondaryServoCommand, _JS, QosKind.STREAM,
              CONTROL_RATE_HZ, "velocity_controller", "K2 torque on the secondary servo"),
    TopicSpec(SLIP_COMMAND, SecondaryServoCommand, _JS, QosKind.STREAM, CONTROL_RATE_HZ,
              "slip_controller", "K3 (+ clamping feedforward) torque on the secondary servo"),
    TopicSpec(MOTOR_COMMAND, MotorCommand, _JS, QosKind.STREAM, STRATEGY_RATE_HZ, "driver",
              "drive motor S1 and load motor S2 torque commands"),
    TopicSpec(DISTURBANCE, Disturbance, _JS, QosKind.STREAM, None, "scenario or driver",
              "injected load torque and identification pulses"),
    TopicSpec(REFERENCES, References, _JS, QosKind.STREAM, STRATEGY_RATE_HZ, "strategy",
              "ratio, pulley-speed, slip references and mode flags"),
    TopicSpec(DRIVER, DriverSignals, _JS, QosKind.STREAM, STRATEGY_RATE_HZ, "driver",
              "cycle speed, vehicle speed, throttle, torque demands"),
    TopicSpec(TC_COMMAND, TcCommand, _JS, QosKind.STREAM, STRATEGY_RATE_HZ, "strategy",
              "torque-converter lock-up command"),
    TopicSpec(DIAGNOSTICS, Diagnostics, "diagnostic_msgs/msg/DiagnosticArray", QosKind.DIAGNOSTICS, 1.0,
              "every node", "modes, gains, counters and health"),
)
"""Every topic of the graph. A message type may appear on several topics (the two K2/K3 commands)."""

_BY_NAME = {t.name: t for t in TOPICS}


def spec_for_topic(name: str) -> TopicSpec:
    """The spec of topic ``name``; :class:`UnknownTopicError` names the known ones otherwise."""
    try:
        return _BY_NAME[name]
    except KeyError:
        known = ", ".join(sorted(_BY_NAME))
        raise UnknownTopicError(f"unknown topic {name!r}; the graph's topics are: {known}") from None


def spec_for_type(message: type[_Base]) -> list[TopicSpec]:
    """All topics carrying ``message``."""
    found = [t for t in TOPICS if t.message is message]
    if not found:
        raise UnknownTopicError(f"{message.__name__} is not carried on any topic of the graph")
    return found
