"""The fixed-layout CDR encoder the 1 kHz publishers use (cdr.JointStateEncoder, ros.to_cdr)."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from empact_msgs_py import cdr, ros, types

FINITE = st.floats(allow_nan=False, allow_infinity=False, width=64)
NAMES = st.lists(st.text(min_size=0, max_size=12), max_size=6)


def _generic_cdr(stamp: int, names: list[str], cols: list[list[float]]) -> bytes:
    """rosbags' generic serializer: an encoder written independently of :mod:`empact_msgs_py.cdr`."""
    import numpy as np
    from rosbags.typesys import Stores, get_typestore

    t = get_typestore(Stores.ROS2_JAZZY)
    sec, nanosec = divmod(stamp, 10**9)
    msg = t.types["sensor_msgs/msg/JointState"](
        header=t.types["std_msgs/msg/Header"](stamp=t.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                              frame_id=""),
        name=names, position=np.asarray(cols[0], float), velocity=np.asarray(cols[1], float),
        effort=np.asarray(cols[2], float))
    return bytes(t.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


@settings(max_examples=200, deadline=None, derandomize=True)
@given(names=NAMES, stamp=st.integers(0, 2**31 * 10**9 - 1), data=st.data())
def test_encoder_equals_the_generic_encoder(names: list[str], stamp: int, data: Any) -> None:
    names = [n.replace("\x00", "") for n in names]  # a NUL inside a CDR string has no meaning
    lens = [data.draw(st.integers(0, 6)) for _ in range(3)]
    cols = [data.draw(st.lists(FINITE, min_size=n, max_size=n)) for n in lens]
    enc = cdr.JointStateEncoder(names, *lens)
    assert enc.encode(stamp, *cols) == _generic_cdr(stamp, names, cols)
    assert cdr.encode_joint_state(stamp, names, *cols) == enc.encode(stamp, *cols)


def test_encoder_refuses_other_column_lengths() -> None:
    enc = cdr.JointStateEncoder(["a", "b"], 2, 0, 1)
    with pytest.raises(ValueError, match="column lengths"):
        enc.encode(0, [1.0], [], [2.0])
    with pytest.raises(ValueError, match=">= 0"):
        cdr.JointStateEncoder([], -1, 0, 0)


def _sample(cls: type) -> Any:
    values = {f.name: 0.25 * (i + 1) for i, f in enumerate(dataclasses.fields(cls)) if f.name != "stamp_ns"}
    for f in dataclasses.fields(cls):
        if f.name == "stamp_ns":
            continue
        if f.type in ("bool", bool):
            values[f.name] = True
        elif "ShiftMode" in str(f.type):
            values[f.name] = types.ShiftMode.KICKDOWN
    return cls(stamp_ns=1_234_567_890_123, **values)


@pytest.mark.ros
@pytest.mark.parametrize("cls", [types.Measurement, types.GroundTruth, types.PrimaryServoCommand,
                                 types.SecondaryServoCommand, types.References, types.DriverSignals])
def test_to_cdr_is_what_rclpy_deserializes_back(cls: type) -> None:
    """Published as bytes, a subscriber (rclpy's deserializer or the raw parser) gets the same message."""
    from rclpy.serialization import deserialize_message, serialize_message

    obj = _sample(cls)
    data = ros.to_cdr(obj)
    msg = deserialize_message(data, ros.carrier_type(cls))
    assert ros.from_msg(cls, msg) == obj
    assert ros.from_cdr(cls, data) == obj
    # rclpy's own bytes differ only in padding (left uninitialized, and trailing alignment): same content
    assert cdr.decode_joint_state(serialize_message(ros.to_msg(obj))) == cdr.decode_joint_state(data)


@pytest.mark.ros
def test_to_cdr_of_diagnostics_goes_through_rclpy() -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    diag = types.Diagnostics(stamp_ns=5_000_000, status=(types.DiagnosticStatus(
        name="plant", level=types.DiagnosticLevel.OK, message="lockstep", values={"k": "v"}),))
    assert ros.from_msg(types.Diagnostics, deserialize_message(ros.to_cdr(diag), DiagnosticArray)) == diag
