"""Every message of the contract survives typed -> carrier -> typed unchanged (property-based)."""

from __future__ import annotations

import dataclasses
import typing

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import empact_msgs_py as m
from empact_msgs_py import ros
from empact_msgs_py.layouts import MEASUREMENT
from empact_msgs_py.types import DiagnosticLevel, Diagnostics, DiagnosticStatus, ShiftMode

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
stamps = st.integers(min_value=0, max_value=m.types.STAMP_NS_MAX - 1)

MESSAGE_TYPES = sorted({t.message for t in m.TOPICS if t.message is not Diagnostics}, key=lambda c: c.__name__)


def _strategy_for(cls: type) -> st.SearchStrategy[typing.Any]:
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, st.SearchStrategy[typing.Any]] = {"stamp_ns": stamps}
    for f in dataclasses.fields(cls):
        if f.name == "stamp_ns":
            continue
        kind = hints[f.name]
        if kind is bool:
            kwargs[f.name] = st.booleans()
        elif kind is ShiftMode:
            kwargs[f.name] = st.sampled_from(list(ShiftMode))
        else:
            kwargs[f.name] = finite
    return st.builds(cls, **kwargs)


@pytest.mark.parametrize("cls", MESSAGE_TYPES, ids=lambda c: c.__name__)
def test_round_trip_every_message_type(cls: typing.Any) -> None:
    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(_strategy_for(cls))
    def check(obj: typing.Any) -> None:
        msg: typing.Any = ros.to_msg(obj)
        assert type(msg).__name__ == ros.carrier_type(cls).__name__
        back = ros.from_msg(cls, msg)
        assert back == obj
        assert ros.stamp_to_ns(msg.header.stamp) == obj.stamp_ns

    check()


statuses = st.builds(
    DiagnosticStatus,
    name=st.text(max_size=20),
    level=st.sampled_from(list(DiagnosticLevel)),
    message=st.text(max_size=40),
    hardware_id=st.text(max_size=10),
    values=st.dictionaries(st.text(max_size=10), st.text(max_size=10), max_size=5),
)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(stamps, st.lists(statuses, max_size=4))
def test_round_trip_diagnostics(stamp_ns: int, status: list[DiagnosticStatus]) -> None:
    obj = Diagnostics(stamp_ns=stamp_ns, status=tuple(status))
    back = ros.from_msg(Diagnostics, ros.to_msg(obj))
    assert back.stamp_ns == stamp_ns
    assert [(s.name, s.level, s.message, s.hardware_id, dict(s.values)) for s in back.status] == [
        (s.name, s.level, s.message, s.hardware_id, dict(s.values)) for s in status
    ]


def test_names_travel_with_the_data() -> None:
    meas = m.Measurement(stamp_ns=1, **{f: float(i) for i, f in enumerate(
        [a for j in m.Measurement.JOINTS for a in j[1:] if a is not None])})
    msg = ros.to_msg(meas)
    assert list(msg.name) == [j.name for j in MEASUREMENT.joints]
    assert msg.name[:6] == ["primary_servo", "secondary_servo", "primary_shaft", "secondary_shaft", "drive_motor",
                            "load_motor"]
    assert msg.position[msg.name.index("secondary_shaft")] == meas.theta_s
    assert msg.velocity[msg.name.index("primary_shaft")] == meas.omega_p


def test_every_topic_has_unique_name_and_known_carrier() -> None:
    names = [t.name for t in m.TOPICS]
    assert len(names) == len(set(names))
    for t in m.TOPICS:
        assert t.carrier in ("sensor_msgs/msg/JointState", "diagnostic_msgs/msg/DiagnosticArray")
        assert m.spec_for_topic(t.name) is t


@pytest.mark.parametrize("cls", MESSAGE_TYPES, ids=lambda c: c.__name__)
def test_raw_cdr_parse_equals_deserialize_then_from_msg(cls: typing.Any) -> None:
    """``ros.from_cdr`` (the raw subscriptions' fast path) gives what rclpy's deserializer + from_msg give."""
    from rclpy.serialization import serialize_message

    @settings(max_examples=40, deadline=None, derandomize=True)
    @given(_strategy_for(cls))
    def check(obj: typing.Any) -> None:
        data = serialize_message(ros.to_msg(obj))
        assert ros.from_cdr(cls, data) == obj

    check()


def test_header_stamp_and_due_parse_from_raw_bytes() -> None:
    """cdr.header_stamp_ns reads the stamp of any little-endian carrier; ros.due_from_cdr parses only due samples."""
    from rclpy.serialization import serialize_message

    from empact_msgs_py import cdr

    cmd = m.TcCommand(stamp_ns=30_000_000, lock=True)
    data = serialize_message(ros.to_msg(cmd))
    assert cdr.header_stamp_ns(data) == 30_000_000
    assert cdr.header_stamp_ns(b"\x01\x00" + data[2:]) is None  # big-endian encapsulation: not read
    assert cdr.header_stamp_ns(data[:8]) is None
    assert ros.due_from_cdr(m.TcCommand, data, 10_000_000) == cmd
    assert ros.due_from_cdr(m.TcCommand, data, 20_000_000) is None
