"""Malformed carriers raise a MessageError that names the message, the field and the value."""

from __future__ import annotations

import math

import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

import empact_msgs_py as m
from empact_msgs_py import ros
from empact_msgs_py.types import ShiftMode


def _measurement() -> m.Measurement:
    fields = [a for j in m.Measurement.JOINTS for a in j[1:] if a is not None]
    return m.Measurement(stamp_ns=10, **{f: 0.5 * i for i, f in enumerate(fields)})


def _refs() -> m.References:
    return m.References(stamp_ns=3, r_g_ref=1.0, x_p_dot_ref=0.0, theta_mp_ref=2.0, nu_ref=0.01,
                        T_p_est=40.0, T_ice=40.0, tc_locked=True, shift_mode=ShiftMode.NORMAL)


def test_wrong_joint_names() -> None:
    msg = ros.to_msg(_measurement())
    msg.name = ["primary_servo", "secondary_servo", "primary_shaft", "secondary_shaft", "drive_motor", "oops"]
    with pytest.raises(m.MessageError, match=r"Measurement\.name .*oops.*expected joints"):
        ros.from_msg(m.Measurement, msg)


def test_reordered_joint_names_are_rejected_not_silently_mapped() -> None:
    msg = ros.to_msg(_measurement())
    msg.name = list(reversed(msg.name))
    with pytest.raises(m.MessageError, match="expected joints"):
        ros.from_msg(m.Measurement, msg)


@pytest.mark.parametrize("column", ["position", "velocity", "effort"])
def test_wrong_lengths(column: str) -> None:
    msg = ros.to_msg(_measurement())
    setattr(msg, column, list(getattr(msg, column))[:-1])
    n = len(m.Measurement.JOINTS)
    with pytest.raises(m.MessageError, match=rf"Measurement\.{column} .*expected {n} values, got {n - 1}"):
        ros.from_msg(m.Measurement, msg)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_values(bad: float) -> None:
    msg = ros.to_msg(_measurement())
    msg.velocity[3] = bad
    with pytest.raises(m.MessageError) as info:
        ros.from_msg(m.Measurement, msg)
    assert info.value.field == "secondary_shaft.velocity (omega_s)"
    assert "not finite" in str(info.value)


def test_command_with_spurious_position_column() -> None:
    msg = ros.to_msg(m.PrimaryServoCommand(stamp_ns=1, T=0.3))
    msg.position = [1.0]
    with pytest.raises(m.MessageError, match=r"PrimaryServoCommand\.position .*expected 0 values"):
        ros.from_msg(m.PrimaryServoCommand, msg)


def test_signal_group_rejects_non_binary_flag_and_unknown_mode() -> None:
    msg = ros.to_msg(_refs())
    i = list(msg.name).index("tc_locked")
    msg.position[i] = 0.5
    with pytest.raises(m.MessageError, match=r"References\.tc_locked = 0\.5: must be 0 or 1"):
        ros.from_msg(m.References, msg)
    msg = ros.to_msg(_refs())
    msg.position[list(msg.name).index("shift_mode")] = 7.0
    with pytest.raises(m.MessageError, match="shift_mode"):
        ros.from_msg(m.References, msg)


def test_signal_group_rejects_filled_velocity() -> None:
    msg = ros.to_msg(_refs())
    msg.velocity = [0.0] * len(msg.name)
    with pytest.raises(m.MessageError, match="must be empty"):
        ros.from_msg(m.References, msg)


def test_wrong_carrier_type() -> None:
    with pytest.raises(m.MessageError, match="expected sensor_msgs/JointState"):
        ros.from_msg(m.Measurement, Float64(data=1.0))


def test_typed_constructor_refuses_non_finite_and_bad_stamp() -> None:
    with pytest.raises(m.MessageError, match=r"MotorCommand\.T_S1"):
        m.MotorCommand(stamp_ns=0, T_S1=math.nan, T_S2=0.0)
    with pytest.raises(m.MessageError, match="stamp_ns"):
        m.MotorCommand(stamp_ns=-1, T_S1=0.0, T_S2=0.0)


def test_unknown_topic_lists_the_known_ones() -> None:
    with pytest.raises(m.UnknownTopicError, match="/empact/measurement"):
        m.spec_for_topic("/empact/nope")


def test_empty_joint_state_is_rejected() -> None:
    with pytest.raises(m.MessageError, match="expected joints"):
        ros.from_msg(m.Measurement, JointState())


def test_raw_cdr_of_a_malformed_carrier_raises_the_same_error() -> None:
    from rclpy.serialization import serialize_message

    msg = ros.to_msg(_measurement())
    msg.velocity[2] = math.nan
    with pytest.raises(m.MessageError) as direct:
        ros.from_msg(m.Measurement, msg)
    with pytest.raises(m.MessageError) as raw:
        ros.from_cdr(m.Measurement, serialize_message(msg))
    assert str(raw.value) == str(direct.value)
    msg = ros.to_msg(_measurement())
    msg.name = msg.name[:-1]
    with pytest.raises(m.MessageError, match="Measurement"):
        ros.from_cdr(m.Measurement, serialize_message(msg))


def test_truncated_cdr_is_an_error_not_a_partial_message() -> None:
    from rclpy.serialization import serialize_message

    data = serialize_message(ros.to_msg(_measurement()))
    with pytest.raises(m.MessageError, match=r"Measurement\.<serialized> .* is not a serialized JointState"):
        ros.from_cdr(m.Measurement, data[: len(data) // 2])


def test_a_stamp_beyond_int32_seconds_is_rejected() -> None:
    with pytest.raises(m.MessageError, match=r"TcCommand\.stamp_ns .*int32 seconds"):
        m.TcCommand(stamp_ns=m.types.STAMP_NS_MAX, lock=True)
    with pytest.raises(m.MessageError, match=r"stamp_ns"):
        m.TcCommand(stamp_ns=-1, lock=True)
