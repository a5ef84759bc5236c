"""The Empact CVT message contract: typed SI messages, topics, QoS, and ROS conversions.

Importing this package imports no ROS module; :mod:`empact_msgs_py.ros` does.
"""

from __future__ import annotations

from empact_msgs_py.errors import ContractError, MessageError, UnknownTopicError
from empact_msgs_py.topics import CONTROL_RATE_HZ, STRATEGY_RATE_HZ, TOPICS, QosKind, TopicSpec, spec_for_topic
from empact_msgs_py.types import (
    DiagnosticLevel,
    Diagnostics,
    DiagnosticStatus,
    Disturbance,
    DriverSignals,
    GroundTruth,
    JointGroup,
    Measurement,
    MotorCommand,
    PrimaryServoCommand,
    References,
    SecondaryServoCommand,
    ServoCommand,
    ShiftMode,
    SignalGroup,
    TcCommand,
)

__all__ = [
    "CONTROL_RATE_HZ",
    "STRATEGY_RATE_HZ",
    "TOPICS",
    "ContractError",
    "DiagnosticLevel",
    "DiagnosticStatus",
    "Diagnostics",
    "Disturbance",
    "DriverSignals",
    "GroundTruth",
    "JointGroup",
    "Measurement",
    "MessageError",
    "MotorCommand",
    "PrimaryServoCommand",
    "QosKind",
    "References",
    "SecondaryServoCommand",
    "ServoCommand",
    "ShiftMode",
    "SignalGroup",
    "TcCommand",
    "TopicSpec",
    "UnknownTopicError",
    "spec_for_topic",
]
