"""Little-endian plain CDR (XCDR1) of the graph's ``sensor_msgs/JointState`` carrier, without ROS.

The one place that knows the byte layout: the raw subscriptions read the stamp (:func:`header_stamp_ns`)
and parse the message (:func:`decode_joint_state`, behind :func:`empact_msgs_py.ros.from_cdr`), and the
batch runner's bags are written from it (:func:`encode_joint_state`, behind ``empact_ws.bag.serialize``).

Layout after the 4-byte encapsulation header, alignment relative to it: header.stamp (int32 sec, uint32
nanosec), header.frame_id (uint32 length incl. NUL, bytes), name (uint32 count; per string: align 4,
uint32 length incl. NUL, bytes), then position, velocity, effort (align 4, uint32 count; align 8 if
non-empty, float64 values).
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Sequence

__all__ = ["JointStateEncoder", "decode_joint_state", "encode_joint_state", "header_stamp_ns"]

_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
_CDR_LE = b"\x00\x01\x00\x00"
"""Encapsulation header of little-endian plain CDR (XCDR1), what ROS 2 publishers send."""


def header_stamp_ns(data: bytes) -> int | None:
    """``header.stamp`` [ns] of a little-endian CDR message with a ``std_msgs/Header`` first, read without
    parsing the rest; ``None`` if ``data`` is not little-endian CDR (or too short to hold a stamp)."""
    if len(data) < 12 or data[0] != 0 or data[1] != 1:
        return None
    sec, nanosec = _STAMP.unpack_from(data, 4)
    return int(sec * 1_000_000_000 + nanosec)


def decode_joint_state(data: bytes) -> tuple[int, list[str], list[float], list[float], list[float]] | None:
    """(stamp_ns, name, position, velocity, effort) of a little-endian CDR ``sensor_msgs/JointState``, or
    ``None`` if ``data`` is anything else (then rclpy's deserializer decides what it is)."""
    if len(data) < 20 or data[0] != 0 or data[1] != 1:
        return None
    try:
        sec, nanosec = _STAMP.unpack_from(data, 4)
        (length,) = _U32.unpack_from(data, 12)
        o = 16 + length
        o += -(o - 4) % 4
        (count,) = _U32.unpack_from(data, o)
        o += 4
        if count > len(data):
            return None
        names = []
        for _ in range(count):
            o += -(o - 4) % 4
            (length,) = _U32.unpack_from(data, o)
            end = o + 4 + length
            if length < 1 or end > len(data) or data[end - 1] != 0:
                return None
            names.append(data[o + 4:end - 1].decode())
            o = end
        columns = []
        for _ in range(3):
            o += -(o - 4) % 4
            (count,) = _U32.unpack_from(data, o)
            o += 4
            if count:
                o += -(o - 4) % 8
                if o + 8 * count > len(data):
                    return None
                columns.append(list(struct.unpack_from(f"<{count}d", data, o)))
                o += 8 * count
            else:
                columns.append([])
    except (struct.error, UnicodeDecodeError):
        return None
    return sec * 1_000_000_000 + nanosec, names, columns[0], columns[1], columns[2]


def encode_joint_state(stamp_ns: int, names: Sequence[str], position: Sequence[float],
                       velocity: Sequence[float], effort: Sequence[float]) -> bytes:
    """CDR bytes of a ``sensor_msgs/JointState`` with an empty frame_id: rosbags' generic serializer's
    bytes, faster (tests/ws/test_ws_bag.py checks both agree; rclpy's own differ only in the padding it
    leaves uninitialized). The layout is :class:`JointStateEncoder`'s, one per names and column lengths."""
    enc = _encoder(tuple(names), len(position), len(velocity), len(effort))
    return enc.encode(stamp_ns, position, velocity, effort)


class JointStateEncoder:
    """:func:`encode_joint_state` for one fixed set of names and column lengths, as one ``struct`` call.

    With the names and the three lengths fixed, every offset, length field and padding byte of the message
    is fixed too; only the stamp and the values change. The constant stretches are precomputed once, so a
    publisher can send CDR bytes (``Publisher.publish(bytes)``) for about the cost of packing the values
    instead of building a ``JointState`` that rclpy converts and serializes (the messaging floor's share of
    a tick, docs/speed.md). The bytes equal :func:`encode_joint_state`'s (tested).
    """

    __slots__ = ("_consts", "_lengths", "_struct")

    def __init__(self, names: Sequence[str], n_position: int, n_velocity: int, n_effort: int) -> None:
        lengths = (int(n_position), int(n_velocity), int(n_effort))
        if min(lengths) < 0:
            raise ValueError(f"column lengths must be >= 0, got {lengths}")
        fmt = ["<4s", "iI"]
        consts: list[bytes] = [_CDR_LE]
        chunk = bytearray()
        size = 12  # encapsulation header + stamp

        def pad(n: int) -> None:
            nonlocal size
            k = -(size - 4) % n
            chunk.extend(bytes(k))
            size += k

        def put(data: bytes) -> None:
            nonlocal size
            chunk.extend(data)
            size += len(data)

        put(_U32.pack(1) + b"\x00")  # frame_id "" (length 1: the NUL alone)
        pad(4)
        put(_U32.pack(len(names)))
        for name in names:
            raw = name.encode()
            pad(4)
            put(_U32.pack(len(raw) + 1) + raw + b"\x00")
        for n in lengths:
            pad(4)
            put(_U32.pack(n))
            if n:
                pad(8)
                fmt.append(f"{len(chunk)}s{n}d")
                consts.append(bytes(chunk))
                chunk.clear()
                size += 8 * n
        fmt.append(f"{len(chunk)}s")
        consts.append(bytes(chunk))
        self._struct = struct.Struct("".join(fmt))
        self._consts = tuple(consts)
        self._lengths = lengths

    def encode(self, stamp_ns: int, position: Sequence[float], velocity: Sequence[float],
               effort: Sequence[float]) -> bytes:
        """CDR bytes of the JointState with this encoder's names and these values."""
        if (len(position), len(velocity), len(effort)) != self._lengths:
            raise ValueError(f"column lengths {(len(position), len(velocity), len(effort))} != {self._lengths}")
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        c = self._consts
        args: list[object] = [c[0], sec, nanosec]
        i = 1
        for column in (position, velocity, effort):
            if len(column):
                args.append(c[i])
                args.extend(column)
                i += 1
        args.append(c[i])
        return self._struct.pack(*args)


@functools.lru_cache(maxsize=256)
def _encoder(names: tuple[str, ...], n_position: int, n_velocity: int, n_effort: int) -> JointStateEncoder:
    return JointStateEncoder(names, n_position, n_velocity, n_effort)
