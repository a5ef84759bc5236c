"""Bags: rosbag2 directories with MCAP storage — writer, reader into a RunLog, and crash recovery (SPEC §7, §11).

Writer
------
:class:`BagWriter` writes serialized CDR messages *as received* (raw bytes, no deserialization) into a
rosbag2 directory ``<dir>/metadata.yaml`` + ``<dir>/<dir name>.mcap``, the MCAP written by the ``mcap``
library's writer in the layout of rosbag2's MCAP storage: profile ``ros2``, schemas ``ros2msg``,
messages ``cdr``, each channel with its ``offered_qos_profiles`` (from :mod:`empact_msgs_py.topics`)
and type hash, zstd-compressed chunks, and ``metadata.yaml`` as rosbag2 (Jazzy) writes it.

Checksums. Every chunk carries the CRC-32 of its records, the data section and the summary theirs,
and messages are numbered per channel (MCAP ``sequence``, the n-th message of a channel is n), so a
reader detects a damaged byte instead of decoding changed values. The bag's custom data (the
recorder's ``empact.config``, ``empact.scenario``, ``empact.case``, ``empact.seed``) is also an MCAP
``Metadata`` record named :data:`CUSTOM_DATA_RECORD` right after the header, so a killed bag still has it.

Crash safety. MCAP keeps messages in chunks; a chunk is written to the file when it holds
``chunk_bytes`` of uncompressed records or when ``flush_period_s`` of wall time has passed since the
last flush, whichever comes first. A process killed mid-run (SIGKILL) loses at most the pending chunk:
**at most ``chunk_bytes`` (default 256 KiB) of records and at most ``flush_period_s`` (default 1 s) of
wall time**; the ``.mcap`` then has no summary and no footer and there is no ``metadata.yaml``
(written on close). A full disk (any ``OSError`` while writing) is one :class:`BagError`: the file is
cut back to its last complete chunk and closed, and later writes and ``close()`` raise nothing new.
:func:`recover` rebuilds such bags from their complete chunks; the ``mcap`` library's streaming
reader reads them as they are.

Reader
------
:func:`read_bag` turns a bag into the RunLog of api.md §4: ``{topic: {field: array}}`` with the typed
messages of :mod:`empact_msgs_py.types` (``stamp_ns`` int64 from the header stamp, bools and modes as
float 0/1), each topic in log-time order. It checks the summary's CRC and every chunk's CRC; a damaged
chunk is a :class:`BagError` naming the file, the chunk, its topics and the time span lost. Every
message is checked as :meth:`JointGroup.from_arrays` checks it (names, lengths, finiteness); the
common case — every message of a topic laid out like the first — is decoded with numpy in one pass and
only deviating messages go through the typed parser, so a malformed one raises the same
:class:`~empact_msgs_py.errors.MessageError` text inside a :class:`BagError`.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import struct
import time
import zlib
from array import array
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import IO, Any, BinaryIO, Self, cast

import lz4.frame
import mcap
import numpy as np
import numpy.typing as npt
import yaml
import zstandard
from mcap._chunk_builder import ChunkBuilder
from mcap.exceptions import McapError
from mcap.records import Channel, ChunkIndex, Schema, Statistics
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
from rosbags.typesys import Stores, get_typestore

from empact_msgs_py import cdr
from empact_msgs_py.errors import MessageError
from empact_msgs_py.runlog import RunLog
from empact_msgs_py.topics import TOPICS, QosKind, TopicSpec
from empact_msgs_py.types import (
    DiagnosticLevel,
    Diagnostics,
    DiagnosticStatus,
    JointGroup,
    ShiftMode,
    SignalGroup,
    _Base,
)
from empact_ws.errors import BagError

__all__ = [
    "CUSTOM_DATA_RECORD",
    "DEFAULT_CHUNK_BYTES",
    "DEFAULT_FLUSH_PERIOD_S",
    "ROS_DISTRO",
    "BagInfo",
    "BagStats",
    "BagWriter",
    "RecoveryReport",
    "RunLog",
    "bag_info",
    "mcap_path",
    "qos_for",
    "read_bag",
    "recover",
    "serialize",
    "verify",
    "write_runlog",
]

DEFAULT_CHUNK_BYTES = 256 * 1024
"""Uncompressed chunk size at which a chunk is written [bytes]; bounds what a kill loses."""
DEFAULT_FLUSH_PERIOD_S = 1.0
"""Wall time after which the pending chunk is written even if small [s]; bounds what a kill loses."""
CUSTOM_DATA_RECORD = "custom_data"
"""Name of the MCAP ``Metadata`` record, right after the header, that holds the bag's custom data."""
ROS_DISTRO = "jazzy"
"""The ``ros_distro`` of ``metadata.yaml``: the distribution whose message definitions the bag carries."""

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
"""Message definitions of ROS 2 Jazzy's common_interfaces (rosbags' own copy: no ROS install needed)."""

_SPECS: dict[str, TopicSpec] = {t.name: t for t in TOPICS}
_JOINT_STATE = "sensor_msgs/msg/JointState"
_DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"
_ROSBAG2_RECORD = "rosbag2"
"""rosbag2's own closing ``Metadata`` record: ``serialized_metadata`` holds metadata.yaml's content."""
_MAGIC = b"\x89MCAP0\r\n"
_FOOTER_BYTES = 1 + 8 + 8 + 8 + 4
_LIBRARY = f"empact_ws, mcap-python {mcap.__version__}"
_RECOVER_HINT = "rebuild it with recover() / `empact analyze --recover`"
RESERVE_BYTES = 1 << 20
"""Disk space a writer holds in ``<bag>/.reserve`` while it writes, given back when a write fails so that
the summary, footer and metadata.yaml of the chunks already written still fit on a full disk [bytes]."""
_RESERVE = ".reserve"


# --------------------------------------------------------------------------------------------------
# QoS and serialization


def qos_for(kind: QosKind) -> Qos:
    """The rosbag2 QoS record of a :class:`QosKind` (same policies as :func:`empact_msgs_py.ros.qos_profile`)."""
    zero = QosTime(0, 0)
    depth = {QosKind.STREAM: 1000, QosKind.LATCHED: 1, QosKind.DIAGNOSTICS: 100}[kind]
    durability = QosDurability.VOLATILE if kind is QosKind.DIAGNOSTICS else QosDurability.TRANSIENT_LOCAL
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE, durability, zero, zero,
               QosLiveliness.AUTOMATIC, zero, False)


def serialize(obj: _Base) -> bytes:
    """CDR bytes of ``obj``'s carrier message, exactly what a ROS publisher sends (no rclpy needed)."""
    types = TYPESTORE.types
    sec, nanosec = divmod(obj.stamp_ns, 1_000_000_000)
    header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                          frame_id="")
    if isinstance(obj, Diagnostics):
        status_t, kv_t = types["diagnostic_msgs/msg/DiagnosticStatus"], types["diagnostic_msgs/msg/KeyValue"]
        status = [status_t(level=int(s.level), name=s.name, message=s.message, hardware_id=s.hardware_id,
                           values=[kv_t(key=k, value=v) for k, v in s.values.items()]) for s in obj.status]
        msg = types[_DIAGNOSTIC_ARRAY](header=header, status=status)
        return bytes(TYPESTORE.serialize_cdr(msg, _DIAGNOSTIC_ARRAY))
    if not isinstance(obj, (JointGroup, SignalGroup)):
        raise TypeError(f"{type(obj).__name__} has no carrier")
    names, pos, vel, eff = obj.to_arrays()
    return cdr.encode_joint_state(obj.stamp_ns, names, pos, vel, eff)


def _qos_text(profiles: Sequence[Qos]) -> str:
    """The ``offered_qos_profiles`` string of an MCAP channel (rosbag2 v9: a YAML list)."""
    return yaml.safe_dump(dump_qos_v9(list(profiles)), default_flow_style=False, sort_keys=False).strip()


def _errno_text(exc: OSError) -> str:
    return exc.strerror or str(exc) or type(exc).__name__


# --------------------------------------------------------------------------------------------------
# Writer


@dataclass(frozen=True, slots=True)
class BagStats:
    """What a writer wrote: messages and payload bytes per topic, chunks, file size."""

    path: Path
    messages: dict[str, int]
    payload_bytes: dict[str, int]
    chunks: int
    file_bytes: int

    @property
    def total_messages(self) -> int:
        """All messages written."""
        return sum(self.messages.values())

    def summary(self) -> str:
        """One line per topic plus a total, for logs."""
        lines = [f"{t}: {n} messages, {self.payload_bytes[t]} B" for t, n in sorted(self.messages.items())]
        lines.append(f"total: {self.total_messages} messages in {self.chunks} chunks, {self.file_bytes} B on disk"
                     f" ({self.path})")
        return "\n".join(lines)


class _Sink:
    """The MCAP writer's output: records are kept in memory and written to the file whole, chunk by chunk.

    ``committed`` is the file's length after the last complete write; a failed write cuts the file back
    to it, so the file always ends on a complete record.
    """

    def __init__(self, file: Path) -> None:
        self.file = file
        self._fd = os.open(file, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._buf = bytearray()
        self.committed = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        self._buf += data
        return len(data)

    def tell(self) -> int:
        return self.committed + len(self._buf)

    @property
    def pending(self) -> int:
        """Bytes handed over by the MCAP writer and not yet in the file."""
        return len(self._buf)

    def flush(self) -> None:
        """Write what the MCAP writer handed over (whole records) to the file; :class:`OSError` as the OS says."""
        data, self._buf = self._buf, bytearray()
        view = memoryview(data)
        done = 0
        while done < len(data):
            done += os.write(self._fd, view[done:])
        self.committed += done

    def abandon(self) -> None:
        """Cut the file back to its last complete write and close it (a full disk still allows both)."""
        self._buf.clear()
        with contextlib.suppress(OSError):
            os.ftruncate(self._fd, self.committed)
        self.close()

    def reopen(self) -> None:
        """Open the file again to append after its last complete write (see :meth:`BagWriter._close_in_place`)."""
        self._buf.clear()
        self._fd = os.open(self.file, os.O_WRONLY)
        os.lseek(self._fd, self.committed, os.SEEK_SET)

    def close(self) -> None:
        if self._fd >= 0:
            fd, self._fd = self._fd, -1
            os.close(fd)


@dataclass(slots=True)
class _Topic:
    channel_id: int
    msgtype: str
    qos: list[Qos]
    type_hash: str
    sequence: int = 0


class BagWriter:
    """Write raw CDR messages into a new rosbag2/MCAP directory; use as a context manager.

    >>> with BagWriter(tmp / "run") as bag:                      # doctest: +SKIP
    ...     bag.add_topic("/empact/measurement")                 # type and QoS from the contract
    ...     bag.write("/empact/measurement", raw_cdr, stamp_ns)  # log time = sim-time stamp
    """

    def __init__(self, path: Path | str, *, compression: str = "zstd", chunk_bytes: int = DEFAULT_CHUNK_BYTES,
                 flush_period_s: float = DEFAULT_FLUSH_PERIOD_S, custom_data: Mapping[str, str] | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if compression not in ("zstd", "none"):
            raise BagError(f"bag {path}: compression {compression!r} unknown; use 'zstd' or 'none'")
        if not 0 < chunk_bytes <= 2**20:
            raise BagError(f"bag {path}: chunk_bytes {chunk_bytes} must lie in (0, 1 MiB]")
        if not flush_period_s > 0.0:
            raise BagError(f"bag {path}: flush_period_s {flush_period_s} must be > 0")
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"bag {self.path}: exists already, not overwriting")
        self._compression = CompressionType.ZSTD if compression == "zstd" else CompressionType.NONE
        self._custom = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._chunk_bytes = chunk_bytes
        self._flush_period_s = flush_period_s
        self._clock = clock
        self._topics: dict[str, _Topic] = {}
        self._schemas: dict[str, int] = {}
        self._counts: dict[str, int] = {}
        self._bytes: dict[str, int] = {}
        self._flushed_counts: dict[str, int] = {}
        self._flushed_bytes: dict[str, int] = {}
        self._unflushed = 0
        self._chunks = 0
        self._start_ns = 2**63 - 1
        self._end_ns = 0
        self._last_flush = 0.0
        self._sink: _Sink | None = None
        self._mcap: McapWriter | None = None
        self._failed: str | None = None
        self._closed_stats: BagStats | None = None

    # -- lifecycle
    def open(self) -> Self:
        """Create the directory and the ``.mcap`` file (the directory must not exist)."""
        try:
            self.path.mkdir(mode=0o755, parents=True)
        except FileExistsError:
            raise BagError(f"bag {self.path}: exists already, not overwriting") from None
        except OSError as exc:
            raise BagError(f"bag {self.path}: cannot create the directory: {_errno_text(exc)}") from None
        try:
            self._sink = _Sink(self.mcap_file)
        except OSError as exc:
            raise BagError(f"bag {self.path}: cannot create {self.mcap_file.name}: {_errno_text(exc)}") from None
        _make_reserve(self.path / _RESERVE)
        # chunk_size one below: the mcap writer closes a chunk once it holds *more* than chunk_size bytes
        self._mcap = McapWriter(cast(IO[Any], self._sink), chunk_size=self._chunk_bytes - 1,
                                compression=self._compression, enable_crcs=True, enable_data_crcs=True)
        self._mcap.start(profile="ros2", library=_LIBRARY)
        if self._custom:
            self._mcap.add_metadata(CUSTOM_DATA_RECORD, dict(self._custom))
        self._commit()
        self._last_flush = self._clock()
        return self

    def __enter__(self) -> Self:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        if self._mcap is not None:
            self.close()

    @property
    def mcap_file(self) -> Path:
        """The ``.mcap`` file inside the bag directory."""
        return self.path / f"{self.path.name}.mcap"

    def _writer(self, what: str) -> McapWriter:
        if self._mcap is None:
            raise self._refused(what)
        return self._mcap

    def _refused(self, what: str) -> BagError:
        if self._failed is not None:
            return BagError(f"bag {self.path}: {what} refused, an earlier write failed: {self._failed}")
        return BagError(f"bag {self.path}: {what} before open()" if self._closed_stats is None
                        else f"bag {self.path}: {what} after close()")

    def _commit(self) -> None:
        """Write the records the MCAP writer produced to the file; a failure ends the bag (see the module docs)."""
        assert self._sink is not None
        try:
            self._sink.flush()
        except OSError as exc:
            self._fail(exc)
        self._flushed_counts = dict(self._counts)
        self._flushed_bytes = dict(self._bytes)
        self._unflushed = 0

    def _fail(self, exc: OSError) -> None:
        assert self._sink is not None
        writer = self._mcap
        self._sink.abandon()
        self._mcap = None
        self._failed = f"{_errno_text(exc)} (writing {self.mcap_file.name})"
        kept = sum(self._flushed_counts.values())
        if writer is not None and self._close_in_place(writer):
            raise BagError(f"bag {self.path}: cannot write {self.mcap_file.name}: {_errno_text(exc)}; the bag is "
                           f"closed with its {kept} messages up to the last complete chunk") from None
        raise BagError(f"bag {self.path}: cannot write {self.mcap_file.name}: {_errno_text(exc)}; the file keeps its "
                       f"{kept} messages up to the last complete chunk, {_RECOVER_HINT}") from None

    def _close_in_place(self, writer: McapWriter) -> bool:
        """After a failed write: give back the reserve and close the bag as it stands, its last complete
        chunk the last one (summary, footer, metadata.yaml); False (the file as it was cut) if even that
        cannot be written.

        The index and the statistics are the mcap writer's, less the chunk that did not reach the file
        (pinned mcap 1.6: its private ``Writer`` state); the data-section CRC is taken from the file."""
        sink = self._sink
        assert sink is not None
        (self.path / _RESERVE).unlink(missing_ok=True)
        end = sink.committed
        w: Any = writer
        try:
            indices = [i for i in w._Writer__chunk_indices
                       if i.chunk_start_offset + i.chunk_length + i.message_index_length <= end]
            w._Writer__chunk_indices[:] = indices
            w._Writer__metadata_indexes[:] = [m for m in w._Writer__metadata_indexes if m.offset + m.length <= end]
            w._Writer__chunk_builder = ChunkBuilder()  # the messages after the last complete chunk are gone
            self._counts, self._bytes = dict(self._flushed_counts), dict(self._flushed_bytes)
            self._chunks = len(indices)
            stats = w._Writer__statistics
            stats.chunk_count = len(indices)
            stats.channel_message_counts = {self._topics[t].channel_id: n for t, n in self._counts.items() if n}
            stats.message_count = sum(self._counts.values())
            stats.message_start_time = min((i.message_start_time for i in indices), default=0)
            stats.message_end_time = max((i.message_end_time for i in indices), default=0)
            self._start_ns = stats.message_start_time if indices else self._start_ns
            self._end_ns = stats.message_end_time
            crc = 0
            with self.mcap_file.open("rb") as f:
                for block in iter(lambda: f.read(1 << 20), b""):
                    crc = zlib.crc32(block, crc)
            w._Writer__data_section_crc = crc
            sink.reopen()
            meta = self._metadata()
            writer.add_metadata(_ROSBAG2_RECORD, {"serialized_metadata": yaml.safe_dump(
                meta["rosbag2_bagfile_information"], default_flow_style=False, sort_keys=False).strip()})
            writer.finish()
            sink.flush()
            sink.close()
            _write_text(self.path / "metadata.yaml", _dump_metadata(meta))
        except (OSError, AttributeError, KeyError):  # still no room (or another mcap version): as it was cut
            sink.committed = end
            sink.abandon()
            return False
        return True

    def add_topic(self, name: str, msgtype: str | None = None, *, qos: QosKind | Qos | None = None) -> None:
        """Register topic ``name``; type and QoS default to the contract's (``TOPICS``) or JointState/STREAM."""
        writer = self._writer(f"add_topic({name!r})")
        if name in self._topics:
            return
        spec = _SPECS.get(name)
        kind = msgtype or (spec.carrier if spec else _JOINT_STATE)
        if kind not in TYPESTORE.types:
            raise BagError(f"bag {self.path}: topic {name}: message type {kind!r} unknown to the Jazzy typestore")
        q = qos if qos is not None else (spec.qos if spec else QosKind.STREAM)
        profiles = [qos_for(q) if isinstance(q, QosKind) else q]
        type_hash = TYPESTORE.hash_rihs01(kind)
        if kind not in self._schemas:
            msgdef, _ = TYPESTORE.generate_msgdef(kind, ros_version=2)
            encoding = "ros2idl" if msgdef.startswith("=" * 80 + "\nIDL: ") else "ros2msg"
            self._schemas[kind] = writer.register_schema(kind, encoding, msgdef.encode())
        channel = writer.register_channel(name, "cdr", self._schemas[kind],
                                          {"offered_qos_profiles": _qos_text(profiles), "topic_type_hash": type_hash})
        self._topics[name] = _Topic(channel, kind, profiles, type_hash)
        self._counts[name] = 0
        self._bytes[name] = 0

    def write(self, topic: str, data: bytes | memoryview, stamp_ns: int, *, sequence: int | None = None) -> None:
        """Append one serialized message with log time ``stamp_ns`` (the sim-time stamp) [ns].

        ``sequence`` (MCAP's per-channel message number) defaults to the channel's count so far plus one.
        """
        writer, entry, sink = self._mcap, self._topics.get(topic), self._sink
        if writer is None or sink is None:  # not open, closed, or failed
            raise self._refused(f"write to {topic!r}")
        if entry is None:
            raise BagError(f"bag {self.path}: write to topic {topic!r} that was not added")
        stamp = int(stamp_ns)
        entry.sequence = entry.sequence + 1 if sequence is None else int(sequence)
        writer.add_message(entry.channel_id, stamp, cast(bytes, data), stamp, entry.sequence & 0xFFFF_FFFF)
        self._counts[topic] += 1
        self._bytes[topic] += len(data)
        self._unflushed += 1
        self._start_ns = min(self._start_ns, stamp)
        self._end_ns = max(self._end_ns, stamp)
        if sink.pending:  # the mcap writer closed a chunk of chunk_bytes
            self._chunks += 1
            self._commit()
            self._last_flush = self._clock()
        elif self._clock() - self._last_flush >= self._flush_period_s:
            self.flush()

    def write_message(self, topic: str, obj: _Base) -> None:
        """Serialize a typed message (:func:`serialize`) and write it stamped with its own stamp."""
        self.write(topic, serialize(obj), obj.stamp_ns)

    def flush(self) -> None:
        """Write the pending chunk (if any) to the file, so that a kill now loses nothing written so far."""
        writer = self._writer("flush")
        if self._unflushed:
            self._chunks += 1
        writer.flush()
        self._commit()
        self._last_flush = self._clock()

    @property
    def flushed_messages(self) -> int:
        """Messages already in the file: a kill now would lose only the others (the pending chunk)."""
        return sum(self._flushed_counts.values())

    def stats(self) -> BagStats:
        """What has been written so far (or in total, after close)."""
        if self._closed_stats is not None:
            return self._closed_stats
        size = self._sink.committed if self._sink is not None else 0
        return BagStats(self.path, dict(self._counts), dict(self._bytes), self._chunks, size)

    def close(self) -> BagStats:
        """Write the last chunk, the MCAP summary and footer and ``metadata.yaml``; return the stats.

        After a failed write the bag is already closed (cut back to its last complete chunk): ``close()``
        then returns what the file holds and raises nothing.
        """
        if self._closed_stats is not None:
            return self._closed_stats
        if self._failed is not None or self._mcap is None:
            size = self.mcap_file.stat().st_size if self.mcap_file.exists() else 0
            self._closed_stats = BagStats(self.path, dict(self._flushed_counts), dict(self._flushed_bytes),
                                          self._chunks, size)
            return self._closed_stats
        writer, sink = self._mcap, self._sink
        assert sink is not None
        self.flush()
        writer.add_metadata(_ROSBAG2_RECORD, {"serialized_metadata": yaml.safe_dump(
            self._metadata()["rosbag2_bagfile_information"], default_flow_style=False, sort_keys=False).strip()})
        self._mcap = None  # finished: a failure from here on leaves the file as it was cut (no second finish)
        writer.finish()
        try:
            sink.flush()
        except OSError as exc:
            self._fail(exc)
        sink.close()
        self._mcap = None
        self._closed_stats = BagStats(self.path, dict(self._counts), dict(self._bytes), self._chunks, sink.committed)
        (self.path / _RESERVE).unlink(missing_ok=True)
        try:
            _write_text(self.path / "metadata.yaml", _dump_metadata(self._metadata()))
        except OSError as exc:
            raise BagError(f"bag {self.path}: cannot write metadata.yaml: {_errno_text(exc)}; the .mcap is complete, "
                           f"{_RECOVER_HINT}") from None
        return self._closed_stats

    def _metadata(self) -> dict[str, Any]:
        topics = [(name, t.msgtype, t.qos, t.type_hash, self._counts[name]) for name, t in self._topics.items()]
        start = self._start_ns if sum(self._counts.values()) else 0
        return _rosbag2_metadata(self.mcap_file.name, topics, start, max(self._end_ns - start, 0), self._custom)


# --------------------------------------------------------------------------------------------------
# metadata.yaml


def _rosbag2_metadata(file_name: str, topics: Sequence[tuple[str, str, Sequence[Qos], str, int]], start_ns: int,
                      duration_ns: int, custom: Mapping[str, str]) -> dict[str, Any]:
    """The content of ``metadata.yaml`` (rosbag2 version 9, as rosbag2 and rosbags write it)."""
    count = sum(t[4] for t in topics)
    return {"rosbag2_bagfile_information": {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": int(duration_ns)},
        "starting_time": {"nanoseconds_since_epoch": int(start_ns)},
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": name, "type": msgtype, "serialization_format": "cdr",
                                "offered_qos_profiles": dump_qos_v9(list(qos)), "type_description_hash": type_hash},
             "message_count": n}
            for name, msgtype, qos, type_hash, n in topics],
        "compression_format": "",  # chunk compression is the MCAP storage's own
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": int(start_ns)},
                   "duration": {"nanoseconds": int(duration_ns)}, "message_count": count}],
        "custom_data": dict(custom) or None,
        "ros_distro": ROS_DISTRO,
    }}


def _make_reserve(path: Path) -> None:
    """Hold :data:`RESERVE_BYTES` of disk in ``path`` (allocated, not sparse); nothing if the disk has not."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    except OSError:
        return
    try:
        os.posix_fallocate(fd, 0, RESERVE_BYTES)
    except OSError:
        with contextlib.suppress(OSError):
            os.unlink(path)
    finally:
        os.close(fd)


def _dump_metadata(meta: Mapping[str, Any]) -> str:
    return yaml.safe_dump(dict(meta), default_flow_style=False, sort_keys=False)


def _write_text(path: Path, text: str) -> None:
    """Write ``path`` through a temporary file and a rename: whole or not at all (no partial file left)."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    except OSError:
        tmp.unlink(missing_ok=True)
        raise


def _load_metadata(d: Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` of ``d/metadata.yaml``; :class:`BagError` naming that file if bad."""
    meta = d / "metadata.yaml"
    try:
        text = meta.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BagError(f"bag {meta}: not a rosbag2 metadata file: not UTF-8 text ({exc.reason} at byte "
                       f"{exc.start})") from None
    except OSError as exc:
        raise BagError(f"bag {meta}: cannot be read: {_errno_text(exc)}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or type(exc).__name__
        raise BagError(f"bag {meta}: not a rosbag2 metadata file: invalid YAML{where}: {problem}") from None
    info = data.get("rosbag2_bagfile_information") if isinstance(data, dict) else None
    if not isinstance(info, dict):
        raise BagError(f"bag {meta}: not a rosbag2 metadata file: no rosbag2_bagfile_information mapping")
    version = info.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or not 1 <= version <= 9:
        raise BagError(f"bag {meta}: rosbag2 metadata version {version!r} unsupported (1..9)")
    storage = info.get("storage_identifier")
    if storage != "mcap":
        raise BagError(f"bag {meta}: storage_identifier {storage!r}: only MCAP bags are read ('mcap')")
    custom = info.get("custom_data")
    if custom is not None and not isinstance(custom, dict):
        raise BagError(f"bag {meta}: custom_data must be a mapping, got {type(custom).__name__}")
    return info


# --------------------------------------------------------------------------------------------------
# Locating and describing a bag


def mcap_path(path: Path | str) -> Path:
    """The ``.mcap`` file of bag directory ``path`` (or ``path`` itself if it is a ``.mcap`` file)."""
    p = Path(path)
    if p.suffix == ".mcap":
        return p
    named = p / f"{p.name}.mcap"
    if named.exists():
        return named
    found = sorted(p.glob("*.mcap")) if p.is_dir() else []
    return found[0] if found else named


def _bag_dir(path: Path | str) -> Path:
    p = Path(path)
    if not p.exists():
        raise BagError(f"bag {p}: no such file or directory")
    d = p.parent if p.is_file() else p
    if not mcap_path(d).exists():
        raise BagError(f"bag {d}: no .mcap file in the directory (is it a rosbag2/MCAP bag?)")
    if not (d / "metadata.yaml").exists():
        raise BagError(f"bag {d}: no metadata.yaml — the bag was not closed (recorder killed?); "
                       f"rebuild it with recover() / `empact analyze --recover`")
    return d


@dataclass(frozen=True, slots=True)
class BagInfo:
    """Topics (type, message count), time span (first and last log time) and custom data of a bag."""

    path: Path
    topics: dict[str, tuple[str, int]]
    start_ns: int
    end_ns: int
    custom_data: dict[str, str] = field(default_factory=dict)

    @property
    def total_messages(self) -> int:
        """Messages of every topic."""
        return sum(n for _t, n in self.topics.values())

    def lacks(self, topic: str) -> str | None:
        """What the bag lacks to provide contract topic ``topic`` — the topic, its messages, or its type — or None."""
        spec = _SPECS.get(topic)
        msgtype, count = self.topics.get(topic, ("", 0))
        if spec is not None and msgtype and msgtype != spec.carrier:
            return f"has type {msgtype}, not the contract's {spec.carrier}"
        if count:
            return None
        state = "has no messages" if msgtype else "is missing"
        if not self.total_messages:
            n = len(self.topics)
            return f"{state}: the bag has {n} topic{'s' if n != 1 else ''} but no messages"
        present = ", ".join(sorted(t for t, (_m, k) in self.topics.items() if k and t in _SPECS)) or "none"
        return f"{state} (contract topics with messages: {present})"


# --------------------------------------------------------------------------------------------------
# Reading the MCAP file: summary and chunks, every CRC checked

_RECORD = struct.Struct("<BQ")
_MESSAGE = struct.Struct("<HIQ")  # channel id, sequence, log time (publish time and data follow)
_MESSAGE_RECORD = struct.Struct("<BQHIQ")  # opcode, length, then a message's channel id, sequence, log time
_CHUNK_HEAD = struct.Struct("<QQQI")  # start, end, uncompressed size, uncompressed CRC
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_OPCODES = {0x01: "Header", 0x02: "Footer", 0x03: "Schema", 0x04: "Channel", 0x05: "Message", 0x06: "Chunk",
            0x07: "MessageIndex", 0x08: "ChunkIndex", 0x09: "Attachment", 0x0A: "AttachmentIndex",
            0x0B: "Statistics", 0x0C: "Metadata", 0x0D: "MetadataIndex", 0x0E: "SummaryOffset", 0x0F: "DataEnd"}


class _Corrupt(Exception):
    """A chunk whose records cannot be trusted; the text says why."""


@dataclass(frozen=True, slots=True)
class _ChunkRef:
    number: int
    offset: int
    length: int
    start_ns: int
    end_ns: int
    channels: tuple[int, ...]


def _decompress(data: bytes | memoryview, compression: bytes, size: int) -> bytes:
    if compression == b"zstd":
        try:
            return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
        except Exception as exc:  # zstandard.ZstdError on a damaged frame
            raise _Corrupt(f"zstd cannot decompress it ({exc})") from None
    if compression == b"lz4":
        try:
            return bytes(lz4.frame.decompress(bytes(data)))
        except Exception as exc:  # RuntimeError on a damaged frame
            raise _Corrupt(f"lz4 cannot decompress it ({exc})") from None
    if compression == b"":
        return bytes(data)
    raise _Corrupt(f"compression {compression!r} unknown")


def _chunk_content(rec: bytes) -> bytes:
    """The records of one whole Chunk record (opcode and length included), decompressed and CRC checked."""
    if len(rec) < 9 + 28 + 4 + 8 or rec[0] != 0x06:
        raise _Corrupt("no chunk record at the offset the index gives")
    (length,) = _U64.unpack_from(rec, 1)
    if 9 + length != len(rec):
        raise _Corrupt(f"record length {length} does not match the index")
    _start, _end, size, crc = _CHUNK_HEAD.unpack_from(rec, 9)
    (n,) = _U32.unpack_from(rec, 37)
    if 41 + n + 8 > len(rec):
        raise _Corrupt("its compression name runs past the record")
    compression = rec[41:41 + n]
    (data_len,) = _U64.unpack_from(rec, 41 + n)
    if 49 + n + data_len != len(rec):
        raise _Corrupt(f"its data length {data_len} does not match the record")
    raw = _decompress(memoryview(rec)[49 + n:], compression, size)
    if len(raw) != size:
        raise _Corrupt(f"{len(raw)} B of records where the chunk says {size} B")
    if crc:
        actual = zlib.crc32(raw)
        if actual != crc:
            raise _Corrupt(f"CRC mismatch: stored {crc:#010x}, computed {actual:#010x}")
    return raw


def _split(raw: bytes, wanted: Mapping[int, Any]) -> dict[int, tuple[list[int], list[bytes]]]:
    """``{channel: (log times, message data)}`` of the messages of a chunk's records on ``wanted`` channels."""
    out: dict[int, tuple[list[int], list[bytes]]] = {}
    unpack = _MESSAGE_RECORD.unpack_from
    pos, end = 0, len(raw)
    while pos < end:
        try:  # the fields past the length are a message's; other records are skipped below
            op, length, cid, _seq, log_time = unpack(raw, pos)
        except struct.error:  # a record shorter than a message header at the chunk's end
            if pos + 9 > end:
                raise _Corrupt(f"a record is cut at byte {pos} of {end}") from None
            op, length = _RECORD.unpack_from(raw, pos)
            cid, log_time = -1, 0
        nxt = pos + 9 + length
        if nxt > end:
            raise _Corrupt(f"a record at byte {pos} runs past the chunk's {end} B")
        if op == 0x05 and cid in wanted:
            if length < 22:
                raise _Corrupt(f"a message record at byte {pos} is {length} B long, shorter than its header")
            entry = out.get(cid)
            if entry is None:
                entry = out[cid] = ([], [])
            entry[0].append(log_time)
            entry[1].append(raw[pos + 31:nxt])
        pos = nxt
    return out


class _McapFile:
    """A closed MCAP file open for reading: its summary (CRC checked) and its chunks (CRC checked as read)."""

    def __init__(self, file: Path) -> None:
        self.file = file
        try:
            self._f: BinaryIO = file.open("rb")
        except OSError as exc:
            raise BagError(f"bag {file}: cannot be read: {_errno_text(exc)}") from None
        try:
            self._read_summary()
        except BaseException:
            self._f.close()
            raise

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the file (the summary stays available)."""
        self._f.close()

    def _bad(self, what: str) -> BagError:
        return BagError(f"bag {self.file}: cannot be read: {what}")

    def _read_summary(self) -> None:
        f = self._f
        size = os.fstat(f.fileno()).st_size
        head = f.read(8 + 9 + 4)
        if head[:8] != _MAGIC:
            raise self._bad("not an MCAP file (no MCAP magic at byte 0)" if size else "the file is empty")
        if len(head) < 21 or head[8] != 0x01:
            raise self._bad("no MCAP header record after the magic")
        (n,) = _U32.unpack_from(head, 17)
        profile = f.read(n).decode("utf-8", "replace")
        if profile != "ros2":
            raise self._bad(f"MCAP profile {profile!r}, not 'ros2': not a ROS 2 bag")
        footer_at = size - 8 - _FOOTER_BYTES
        tail = b""
        if footer_at > len(head):
            f.seek(footer_at)
            tail = f.read()
        if len(tail) != _FOOTER_BYTES + 8 or tail[-8:] != _MAGIC or tail[:9] != b"\x02\x14" + bytes(7):
            raise self._bad(f"truncated or unclosed MCAP (no footer at the end, {size} B); the writer did not "
                            f"finish — {_RECOVER_HINT}")
        summary_start, _offsets, summary_crc = struct.unpack_from("<QQI", tail, 9)
        if summary_start == 0:
            raise self._bad(f"the MCAP has no summary section (its index); {_RECOVER_HINT}")
        if not 8 < summary_start <= footer_at:
            raise BagError(f"bag {self.file}: corrupt: the footer's summary offset {summary_start} lies outside "
                           f"the file; {_RECOVER_HINT}")
        f.seek(summary_start)
        section = f.read()
        if summary_crc:
            actual = zlib.crc32(section[:footer_at - summary_start + 1 + 8 + 8 + 8])
            if actual != summary_crc:
                raise BagError(f"bag {self.file}: corrupt: its summary section (the index, bytes {summary_start}–"
                               f"{footer_at}) fails its CRC (stored {summary_crc:#010x}, computed {actual:#010x}); "
                               f"the messages themselves lie in the data section, {_RECOVER_HINT}")
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        chunks: list[ChunkIndex] = []
        stats: Statistics | None = None
        try:
            for rec in StreamReader(io.BytesIO(section), skip_magic=True).records:
                if isinstance(rec, Schema):
                    self.schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    self.channels[rec.id] = rec
                elif isinstance(rec, ChunkIndex):
                    chunks.append(rec)
                elif isinstance(rec, Statistics):
                    stats = rec
        except (McapError, struct.error, UnicodeDecodeError, ValueError) as exc:
            raise BagError(f"bag {self.file}: corrupt: its summary section cannot be parsed ({type(exc).__name__}: "
                           f"{exc}); {_RECOVER_HINT}") from None
        self.statistics = stats
        chunks.sort(key=lambda c: c.chunk_start_offset)
        self.chunks = [_ChunkRef(i + 1, c.chunk_start_offset, c.chunk_length, c.message_start_time,
                                 c.message_end_time, tuple(sorted(c.message_index_offsets)))
                       for i, c in enumerate(chunks)]
        for ref in self.chunks:
            if ref.offset <= 8 or ref.offset + ref.length > summary_start:
                raise BagError(f"bag {self.file}: corrupt: chunk {ref.number} lies outside the data section; "
                               f"{_RECOVER_HINT}")

    def topic(self, channel_id: int) -> tuple[str, str]:
        """``(topic, message type)`` of a channel."""
        ch = self.channels[channel_id]
        schema = self.schemas.get(ch.schema_id)
        return ch.topic, schema.name if schema is not None else ""

    def counts(self) -> dict[int, int]:
        """Messages per channel (from the statistics record)."""
        return dict(self.statistics.channel_message_counts) if self.statistics is not None else {}

    def content(self, ref: _ChunkRef) -> bytes:
        """The records of chunk ``ref``, CRC checked; :class:`BagError` naming what is lost if it is damaged."""
        self._f.seek(ref.offset)
        try:
            return _chunk_content(self._f.read(ref.length))
        except _Corrupt as exc:
            raise self.damaged(ref, str(exc)) from None

    def damaged(self, ref: _ChunkRef, why: str) -> BagError:
        topics = sorted({self.channels[c].topic for c in ref.channels if c in self.channels}) or ["unknown topics"]
        return BagError(f"bag {self.file}: chunk {ref.number} of {len(self.chunks)} (bytes {ref.offset}–"
                        f"{ref.offset + ref.length}) is corrupt: {why}; its messages on {', '.join(topics)} from "
                        f"{ref.start_ns * 1e-9:.6f} s to {ref.end_ns * 1e-9:.6f} s cannot be trusted; "
                        f"`empact analyze --recover` (recover()) rebuilds the bag from the other chunks")

def bag_info(path: Path | str) -> BagInfo:
    """Describe a closed bag; :class:`BagError` if it is missing, unclosed or corrupt (chunks are not read)."""
    d = _bag_dir(path)
    meta = _load_metadata(d)
    with _McapFile(mcap_path(d)) as mf:
        return _info(d, mf, {str(k): str(v) for k, v in (meta.get("custom_data") or {}).items()})


def _info(d: Path, mf: _McapFile, custom: dict[str, str]) -> BagInfo:
    counts = mf.counts()
    topics: dict[str, tuple[str, int]] = {}
    for cid in mf.channels:
        topic, msgtype = mf.topic(cid)
        known = topics.get(topic)
        kind = msgtype if known is None or known[0] == msgtype else f"{known[0]}, {msgtype}"
        topics[topic] = (kind, (known[1] if known else 0) + int(counts.get(cid, 0)))
    stats = mf.statistics
    start = int(stats.message_start_time) if stats is not None and stats.message_count else 0
    end = int(stats.message_end_time) if stats is not None and stats.message_count else 0
    return BagInfo(d, topics, start, end, custom)


def verify(path: Path | str) -> BagInfo:
    """Check a closed bag whole — metadata.yaml, summary and every chunk's CRC — and describe it.

    :class:`BagError` names what is wrong: for a damaged chunk, its topics and the time span lost.
    """
    d = _bag_dir(path)
    meta = _load_metadata(d)
    with _McapFile(mcap_path(d)) as mf:
        for ref in mf.chunks:
            mf.content(ref)
        return _info(d, mf, {str(k): str(v) for k, v in (meta.get("custom_data") or {}).items()})


# --------------------------------------------------------------------------------------------------
# Reader


_BATCH = 20_000
"""Messages per topic decoded at a time (bounds the reader's memory to the columns plus one batch)."""


def read_bag(path: Path | str, *, topics: Sequence[str] | None = None, require: Sequence[str] = ()) -> RunLog:
    """Read a closed bag into a RunLog (contract topics only; others are skipped).

    ``topics`` limits what is read; every topic of ``require`` must be present with at least one
    message, else :class:`BagError` says what it lacks (the topic, its messages, or its type). Malformed
    messages raise :class:`BagError` carrying the :class:`MessageError` text and the message's index and
    stamp; a chunk that fails its CRC raises :class:`BagError` naming its topics and time span.

    JointState topics give ``stamp_ns`` (int64) and one float64 column per field of the typed message
    (bools and :class:`ShiftMode` as floats). ``/diagnostics`` gives one row per *status*: ``stamp_ns``,
    ``name``, ``level`` (float), ``message``, ``hardware_id`` (object arrays of str) and ``values``
    (object array of dicts).
    """
    d = _bag_dir(path)
    _load_metadata(d)
    file = mcap_path(d)
    wanted = set(topics) | set(require) if topics is not None else None
    pending: dict[str, list[bytes]] = {}
    parts: dict[str, list[dict[str, npt.NDArray[Any]]]] = {}
    rows: dict[str, list[npt.NDArray[np.int64]]] = {}
    log_times: dict[str, array[int]] = {}
    done: dict[str, int] = {}

    def decode(topic: str) -> None:
        items = pending.pop(topic, [])
        if not items:
            return
        message = _SPECS[topic].message
        try:
            if issubclass(message, Diagnostics):
                cols, per_message = _diagnostics_columns(items)
                rows.setdefault(topic, []).append(per_message)
            else:
                cols = _joint_state_columns(cast(type[JointGroup | SignalGroup], message), items)
        except _BadMessage as exc:
            stamp = f"stamp {exc.stamp_ns} ns" if exc.stamp_ns >= 0 else "stamp unreadable"
            raise BagError(f"bag {file}: topic {topic}: message #{done.get(topic, 0) + exc.index} ({stamp}): "
                           f"{exc.error}") from None
        parts.setdefault(topic, []).append(cols)
        done[topic] = done.get(topic, 0) + len(items)

    with _McapFile(file) as mf:
        kinds = {cid: mf.topic(cid) for cid in mf.channels}
        read = {cid: topic for cid, (topic, msgtype) in kinds.items()
                if (wanted is None or topic in wanted) and topic in _SPECS and msgtype == _SPECS[topic].carrier}
        for ref in mf.chunks:
            if ref.channels and not any(c in read for c in ref.channels):
                continue  # nothing wanted in this chunk
            try:
                found = _split(mf.content(ref), read)
            except _Corrupt as exc:
                raise mf.damaged(ref, str(exc)) from None
            for cid, (times, items) in found.items():
                topic = read[cid]
                log_times.setdefault(topic, array("q")).extend(times)
                batch = pending.setdefault(topic, [])
                batch.extend(items)
                if len(batch) >= _BATCH:
                    decode(topic)
        for topic in list(pending):
            decode(topic)
        info = _info(d, mf, {})
        for name in require:
            if not done.get(name):
                raise BagError(f"bag {file}: needed topic {name} {info.lacks(name) or 'has no readable messages'}")
    log: RunLog = {}
    for topic, chunks in parts.items():
        cols = chunks[0] if len(chunks) == 1 else {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}
        stamps = np.frombuffer(log_times[topic], dtype=np.int64)
        if topic in rows:
            stamps = np.repeat(stamps, np.concatenate(rows[topic]))
        if stamps.size > 1 and bool(np.any(stamps[1:] < stamps[:-1])):  # written out of log-time order
            order = np.argsort(stamps, kind="stable")
            cols = {k: v[order] for k, v in cols.items()}
        log[topic] = cols
    return log




class _BadMessage(Exception):
    def __init__(self, index: int, stamp_ns: int, error: Exception) -> None:
        super().__init__(str(error))
        self.index, self.stamp_ns, self.error = index, stamp_ns, error


def _columns_of(cls: type[JointGroup | SignalGroup]) -> list[tuple[str, int, int]]:
    """``(field, column (0 position, 1 velocity, 2 effort), index in column)`` in carrier order."""
    if issubclass(cls, JointGroup):
        out = []
        for col in (1, 2, 3):
            for i, joint in enumerate(cls.JOINTS):
                if joint[col] is not None:
                    out.append((str(joint[col]), col - 1, i))
        return out
    return [(n, 0, i) for i, n in enumerate(cls.signal_names())]


def _typed(cls: type[JointGroup | SignalGroup], raw: bytes, index: int) -> _Base:
    try:
        msg: Any = TYPESTORE.deserialize_cdr(raw, _JOINT_STATE)
    except Exception as exc:  # rosbags SerdeError, struct.error on short data
        raise _BadMessage(index, -1, ValueError(f"not a valid CDR {_JOINT_STATE}: {exc}")) from None
    stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
    try:
        return cls.from_arrays(stamp, list(msg.name), msg.position.tolist(), msg.velocity.tolist(),
                               msg.effort.tolist())
    except MessageError as exc:
        raise _BadMessage(index, stamp, exc) from None


def _field_value(obj: _Base, name: str) -> float:
    return float(getattr(obj, name))


def _layout(raw: bytes) -> tuple[list[tuple[int, int]], int]:
    """Byte offsets ``[(start, count)]`` of the position/velocity/effort doubles of a JointState CDR message."""
    if raw[:4] != b"\x00\x01\x00\x00":
        raise ValueError("not little-endian CDR")
    body = memoryview(raw)[4:]
    off = 8  # stamp (int32 sec, uint32 nanosec)

    def u32(o: int) -> tuple[int, int]:
        o = (o + 3) & ~3
        return struct.unpack_from("<I", body, o)[0], o + 4

    n, off = u32(off)
    off += n  # frame_id
    count, off = u32(off)
    for _ in range(count):
        n, off = u32(off)
        off += n
    cols = []
    for _ in range(3):
        count, off = u32(off)
        if count:
            off = (off + 7) & ~7
        cols.append((off + 4, count))
        off += 8 * count
    return cols, off + 4


def _joint_state_columns(cls: type[JointGroup | SignalGroup], items: list[bytes]) -> dict[str, npt.NDArray[Any]]:
    """Columns of a topic; vectorized when all messages share the first one's layout, checked like from_arrays."""
    first = _typed(cls, items[0], 0)
    columns = _columns_of(cls)
    n = len(items)
    size = len(items[0])
    stamps = np.empty(n, dtype=np.int64)
    values = {name: np.empty(n, dtype=np.float64) for name, _c, _i in columns}
    slow = np.ones(n, dtype=bool)
    try:
        layout, end = _layout(items[0])
    except (ValueError, struct.error):
        layout, end = [], -1
    if end == size:
        same = np.fromiter((len(r) == size for r in items), dtype=bool, count=n)
        idx = np.flatnonzero(same)
        buf = np.frombuffer(b"".join(items[i] for i in idx), dtype=np.uint8).reshape(len(idx), size)
        fixed = np.ones(size, dtype=bool)
        fixed[4:12] = False  # stamp
        for start, count in layout:
            fixed[start:start + 8 * count] = False
        ok = np.all(buf[:, fixed] == buf[0, fixed], axis=1)
        sec = buf[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64)
        nsec = buf[:, 8:12].copy().view("<u4")[:, 0].astype(np.int64)
        stamps[idx] = sec * 1_000_000_000 + nsec
        ok &= (sec >= 0) & (nsec < 1_000_000_000)
        for name, col, i in columns:
            start = layout[col][0] + 8 * i
            v = buf[:, start:start + 8].copy().view("<f8")[:, 0]
            values[name][idx] = v
            ok &= np.isfinite(v)
            check = _value_check(cls, name)
            if check is not None:
                ok &= check(v)
        slow[idx[ok]] = False
    for row in (int(r) for r in np.flatnonzero(slow)):
        obj = first if row == 0 else _typed(cls, items[row], row)
        stamps[row] = obj.stamp_ns
        for name, _c, _j in columns:
            values[name][row] = _field_value(obj, name)
    out: dict[str, npt.NDArray[Any]] = {"stamp_ns": stamps}
    out.update(values)
    return out


def _value_check(cls: type[_Base], name: str) -> Callable[[npt.NDArray[np.float64]], npt.NDArray[np.bool_]] | None:
    """Vectorized form of from_arrays' bool / ShiftMode checks (failing rows go to the typed parser)."""
    kind = {f.name: f.type for f in fields(cls)}.get(name)
    if kind in ("bool", bool):
        return lambda v: (v == 0.0) | (v == 1.0)
    if kind in ("ShiftMode", ShiftMode):
        allowed = np.array([float(m) for m in ShiftMode])
        return lambda v: np.isin(v, allowed)
    return None


def _diagnostics_columns(items: list[bytes]) -> tuple[dict[str, npt.NDArray[Any]], npt.NDArray[np.int64]]:
    """One row per status: stamp_ns, name, level, message, hardware_id, values (dict); and the rows of each message."""
    rows: list[tuple[int, str, int, str, str, dict[str, str]]] = []
    per_message = np.zeros(len(items), dtype=np.int64)
    for i, raw in enumerate(items):
        try:
            msg: Any = TYPESTORE.deserialize_cdr(raw, _DIAGNOSTIC_ARRAY)
        except Exception as exc:  # rosbags SerdeError, struct.error on short data
            raise _BadMessage(i, -1, ValueError(f"not a valid CDR {_DIAGNOSTIC_ARRAY}: {exc}")) from None
        stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        for st in msg.status:
            level = int(st.level)
            if level not in (0, 1, 2, 3):
                raise _BadMessage(i, stamp, MessageError("Diagnostics", "status.level", level, "must be 0..3"))
            rows.append((stamp, st.name, level, st.message, st.hardware_id, {kv.key: kv.value for kv in st.values}))
        per_message[i] = len(msg.status)
    obj = np.empty(len(rows), dtype=object)
    out: dict[str, npt.NDArray[Any]] = {
        "stamp_ns": np.array([r[0] for r in rows], dtype=np.int64),
        "level": np.array([r[2] for r in rows], dtype=np.float64),
    }
    for key, k in (("name", 1), ("message", 3), ("hardware_id", 4), ("values", 5)):
        col = obj.copy()
        for j, r in enumerate(rows):
            col[j] = r[k]
        out[key] = col
    return out, per_message


def _typed_rows(cls: type[_Base], cols: Mapping[str, npt.NDArray[Any]]) -> Iterator[_Base]:
    """Typed messages of a RunLog topic, row by row (the inverse of read_bag's columns)."""
    stamps = np.asarray(cols["stamp_ns"], dtype=np.int64)
    if issubclass(cls, Diagnostics):
        for i, stamp in enumerate(stamps):
            values = cols["values"][i] if "values" in cols else {}
            status = DiagnosticStatus(name=str(cols["name"][i]), level=DiagnosticLevel(int(cols["level"][i])),
                                      message=str(cols["message"][i]), values=dict(values),
                                      hardware_id=str(cols["hardware_id"][i]) if "hardware_id" in cols else "")
            yield Diagnostics(stamp_ns=int(stamp), status=(status,))
        return
    kinds = {f.name: f.type for f in fields(cls) if f.name != "stamp_ns"}
    names = [n for n, _c, _i in _columns_of(cast(type[JointGroup | SignalGroup], cls))]
    data = {n: np.asarray(cols[n]) for n in names}
    for i, stamp in enumerate(stamps):
        kw: dict[str, Any] = {}
        for n in names:
            v = float(data[n][i])
            kind = kinds[n]
            kw[n] = bool(v) if kind in ("bool", bool) else ShiftMode(int(v)) if kind in ("ShiftMode", ShiftMode) else v
        yield cls(stamp_ns=int(stamp), **kw)


def write_runlog(path: Path | str, log: RunLog, *, custom_data: Mapping[str, str] | None = None,
                 compression: str = "zstd") -> BagStats:
    """Write a RunLog (e.g. of a batch run) as a bag: contract topics, messages in stamp order.

    At equal stamps the topics follow the order of ``TOPICS`` (measurement first), as in a lockstep
    run. Topics that are not in the contract are refused (:class:`BagError` names them).
    """
    unknown = sorted(set(log) - set(_SPECS))
    if unknown:
        raise BagError(f"bag {path}: RunLog topics {unknown} are not topics of the graph")
    order = [t.name for t in TOPICS if t.name in log]
    iters = {t: _typed_rows(_SPECS[t].message, log[t]) for t in order}
    stamps = [np.asarray(log[t]["stamp_ns"], dtype=np.int64) for t in order]
    if stamps:
        all_stamps = np.concatenate(stamps)
        which = np.concatenate([np.full(s.size, i) for i, s in enumerate(stamps)])
        sequence = which[np.lexsort((which, all_stamps))]
    else:
        sequence = np.zeros(0, dtype=int)
    with BagWriter(path, compression=compression, custom_data=custom_data) as bag:
        for t in order:
            bag.add_topic(t)
        try:
            for i in sequence:
                topic = order[int(i)]
                bag.write_message(topic, next(iters[topic]))
        except (MessageError, KeyError, ValueError) as exc:
            raise BagError(f"bag {path}: RunLog row cannot be written: {exc}") from None
    return bag.stats()




# --------------------------------------------------------------------------------------------------
# Recovery


@dataclass(frozen=True, slots=True)
class RecoveryReport:
    """What :func:`recover` kept: messages per topic, chunks lost, bytes of the damaged tail dropped, why it stopped.

    ``intact`` means the ``.mcap`` passed every check and was left as it was (``metadata.yaml`` may have been
    rebuilt); ``custom_data`` is the provenance carried into the bag.
    """

    path: Path
    messages: dict[str, int]
    dropped_tail_bytes: int
    stopped_because: str
    lost: tuple[str, ...] = ()
    intact: bool = False
    custom_data: dict[str, str] = field(default_factory=dict)

    @property
    def total_messages(self) -> int:
        """Messages kept."""
        return sum(self.messages.values())

    def summary(self) -> str:
        """One line for the CLI."""
        if self.intact:
            return f"bag {self.path}: intact ({self.stopped_because}), {self.total_messages} messages; left as it is"
        lost = f"; lost {'; '.join(self.lost)}" if self.lost else ""
        return (f"recovered {self.total_messages} messages of bag {self.path}{lost}; dropped a "
                f"{self.dropped_tail_bytes} B tail ({self.stopped_because})")


@dataclass(slots=True)
class _Scan:
    """What a pass over an MCAP file's records found."""

    schemas: dict[int, Any] = field(default_factory=dict)
    channels: dict[int, Any] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    lost: list[str] = field(default_factory=list)
    orphans: int = 0
    good_end: int = 0
    reason: str = ""
    footer: bool = False
    crcs_ok: bool = True


_Emit = Callable[[Any, Any, int, int, bytes], None]
"""``(channel, schema or None, log time, sequence, data)`` of one salvaged message."""


def _parse(body: bytes, opcode: int) -> Any:
    """An MCAP record (Schema, Channel, Metadata, Message) from its body, with the ``mcap`` library's parser."""
    return next(StreamReader(io.BytesIO(_RECORD.pack(opcode, len(body)) + body), skip_magic=True).records)


def _scan(file: Path, emit: _Emit | None, known: _McapFile | None) -> _Scan:
    """Walk every record of ``file``, checking each chunk and the data-section and summary CRCs.

    Messages of good chunks go to ``emit``; a damaged chunk is noted in ``lost`` (its span and topics) and
    skipped. Where the record framing breaks, the walk resumes at the next chunk the intact summary of
    ``known`` lists, if any, else it stops there (a killed writer's cut tail).
    """
    out = _Scan()
    if known is not None:
        out.schemas.update(known.schemas)
        out.channels.update(known.channels)
    resume = sorted(ref.offset for ref in known.chunks) if known is not None else []
    size = file.stat().st_size

    def deliver(body: bytes) -> None:
        cid, seq, log_time = _MESSAGE.unpack_from(body, 0)
        channel = out.channels.get(cid)
        if channel is None:
            out.orphans += 1
            return
        out.counts[channel.topic] = out.counts.get(channel.topic, 0) + 1
        if emit is not None:
            emit(channel, out.schemas.get(channel.schema_id), log_time, seq, body[22:])

    def keep(opcode: int, body: bytes) -> None:
        if opcode == 0x03:
            rec = _parse(body, opcode)
            out.schemas.setdefault(rec.id, rec)
        elif opcode == 0x04:
            rec = _parse(body, opcode)
            out.channels.setdefault(rec.id, rec)
        elif opcode == 0x05 and len(body) >= 22:
            deliver(body)

    with file.open("rb") as f:
        if f.read(8) != _MAGIC:
            raise BagError(f"bag {file}: nothing recoverable, not an MCAP file (no MCAP magic at byte 0)")
        pos = 8
        data_crc = zlib.crc32(_MAGIC)
        summary_crc = 0
        in_summary = False
        chunk_no = 0
        notes: list[str | tuple[str, int, int, set[int], str]] = []  # damaged chunks get their topics at the end
        last_damaged: set[int] | None = None
        while True:
            head = f.read(9)
            if len(head) < 9:
                out.reason = ("the file ends after its last complete record (no summary, no footer)" if not head
                              else f"the file ends inside a record header at byte {pos}")
                break
            opcode, length = _RECORD.unpack(head)
            if opcode not in _OPCODES or pos + 9 + length > size:
                what = (f"the file ends inside a {_OPCODES[opcode]} record at byte {pos}" if opcode in _OPCODES
                        else f"no valid record at byte {pos} (opcode {opcode:#04x})")
                later = [r for r in resume if r > pos]
                if later:
                    notes.append(f"bytes {pos}–{later[0]} ({what})")
                    out.crcs_ok = False
                    pos = later[0]
                    f.seek(pos)
                    continue
                out.reason = what
                break
            body = f.read(length)
            if opcode == 0x06:
                chunk_no += 1
                try:
                    raw = _chunk_content(head + body)
                    records: list[tuple[int, bytes]] = []
                    p = 0
                    while p < len(raw):
                        if p + 9 > len(raw):
                            raise _Corrupt(f"a record is cut at byte {p} of {len(raw)}")
                        op, n = _RECORD.unpack_from(raw, p)
                        if p + 9 + n > len(raw):
                            raise _Corrupt(f"a record at byte {p} runs past the chunk's {len(raw)} B")
                        records.append((op, raw[p + 9:p + 9 + n]))
                        p += 9 + n
                    for op, rec_body in records:
                        keep(op, rec_body)
                except (_Corrupt, McapError, struct.error, UnicodeDecodeError, StopIteration) as exc:
                    start, end = struct.unpack_from("<QQ", body, 0) if len(body) >= 16 else (0, 0)
                    last_damaged = set()
                    notes.append((f"chunk {chunk_no} at byte {pos}", start, end, last_damaged, str(exc)))
                    out.crcs_ok = False
                else:
                    last_damaged = None
            elif opcode == 0x07:
                if last_damaged is not None and len(body) >= 2:
                    last_damaged.add(struct.unpack_from("<H", body, 0)[0])
            elif opcode == 0x0C and not in_summary:
                try:
                    rec = _parse(body, opcode)
                    out.metadata[rec.name] = dict(rec.metadata)
                except (McapError, struct.error, UnicodeDecodeError, StopIteration):
                    out.crcs_ok = False
            elif opcode in (0x03, 0x04, 0x05):
                try:
                    keep(opcode, body)
                except (McapError, struct.error, UnicodeDecodeError, StopIteration):
                    out.crcs_ok = False
            elif opcode == 0x0F:
                (stored,) = _U32.unpack_from(body, 0) if len(body) >= 4 else (0,)
                if stored and stored != data_crc:
                    out.crcs_ok = False
                in_summary = True
            elif opcode == 0x02:
                summary_crc = zlib.crc32(head + body[:16], summary_crc)
                (stored,) = _U32.unpack_from(body, 16) if len(body) >= 20 else (0,)
                if stored and stored != summary_crc:
                    out.crcs_ok = False
                out.footer = f.read(8) == _MAGIC
                out.good_end = pos + 9 + length + (8 if out.footer else 0)
                out.reason = "complete file" if out.footer else "no MCAP magic after the footer"
                break
            if in_summary:
                if opcode != 0x0F:
                    summary_crc = zlib.crc32(head, summary_crc)
                    summary_crc = zlib.crc32(body, summary_crc)
            else:
                data_crc = zlib.crc32(body, zlib.crc32(head, data_crc))
            pos += 9 + length
            out.good_end = pos
    for note in notes:
        if isinstance(note, str):
            out.lost.append(note)
            continue
        where, start, end, cids, why = note
        topics = sorted({out.channels[c].topic for c in cids if c in out.channels}) or ["unknown topics"]
        out.lost.append(f"{where}: {', '.join(topics)} from {start * 1e-9:.6f} s to {end * 1e-9:.6f} s ({why})")
    if out.orphans:
        out.lost.append(f"{out.orphans} messages whose channel definition was lost")
    return out


def _custom_data(d: Path, scan: _Scan) -> dict[str, str]:
    """The bag's provenance: metadata.yaml's custom data if readable, else the MCAP's own records of it."""
    try:
        custom = _load_metadata(d).get("custom_data") or {}
        if custom:
            return {str(k): str(v) for k, v in custom.items()}
    except BagError:
        pass
    if CUSTOM_DATA_RECORD in scan.metadata:
        return dict(scan.metadata[CUSTOM_DATA_RECORD])
    serialized = scan.metadata.get(_ROSBAG2_RECORD, {}).get("serialized_metadata")
    if serialized:
        try:
            info = yaml.safe_load(serialized)
            custom = info.get("custom_data") if isinstance(info, dict) else None
            if isinstance(custom, dict):
                return {str(k): str(v) for k, v in custom.items()}
        except yaml.YAMLError:
            pass
    return {}


def _metadata_of(file: Path, mf: _McapFile, custom: Mapping[str, str]) -> dict[str, Any]:
    """metadata.yaml's content for an intact ``.mcap``: its summary, channel QoS and type hashes, ``custom``."""
    counts = mf.counts()
    topics = []
    for cid, ch in sorted(mf.channels.items()):
        topic, msgtype = mf.topic(cid)
        qos_text = ch.metadata.get("offered_qos_profiles", "")
        type_hash = ch.metadata.get("topic_type_hash") or (
            TYPESTORE.hash_rihs01(msgtype) if msgtype in TYPESTORE.types else "")
        topics.append((topic, msgtype, parse_qos(qos_text) if qos_text else [], type_hash, int(counts.get(cid, 0))))
    stats = mf.statistics
    start = int(stats.message_start_time) if stats is not None and stats.message_count else 0
    end = int(stats.message_end_time) if stats is not None and stats.message_count else 0
    return _rosbag2_metadata(file.name, topics, start, end - start, custom)


def recover(path: Path | str) -> RecoveryReport:
    """Check a bag and rebuild what is damaged: a killed writer's cut file, a corrupt chunk, a lost metadata.yaml.

    An intact ``.mcap`` (footer, summary, every chunk, every CRC) is left untouched; only a missing or
    unreadable ``metadata.yaml`` is rebuilt from it. Otherwise every message of every good chunk is
    copied, with its log time and sequence number, into a new ``.mcap`` carrying the bag's custom data
    (from metadata.yaml, else the MCAP's own records), and the original is kept as
    ``<name>.mcap.damaged``. Lost are the chunks that fail their checks and a chunk cut by a kill (at
    most ``chunk_bytes`` of records / ``flush_period_s`` of wall time, see the module docstring). If the
    rebuilt copy cannot be written (a full disk), :class:`BagError` says so and nothing is changed.
    """
    p = Path(path)
    if not p.exists():
        raise BagError(f"bag {p}: no such file or directory")
    d = p.parent if p.suffix == ".mcap" else p
    file = mcap_path(d)
    if not file.exists():
        raise BagError(f"bag {d}: no .mcap file to recover")
    known: _McapFile | None = None
    try:
        known = _McapFile(file)
    except BagError:
        known = None
    try:
        check = _scan(file, None, known)
    finally:
        if known is not None:
            known.close()
    custom = _custom_data(d, check)
    intact = known is not None and check.footer and check.crcs_ok and not check.lost
    if intact:
        return _keep_intact(d, file, check, custom)
    if not check.counts:
        raise BagError(f"bag {file}: nothing recoverable, no complete chunk ({check.reason})")
    work = d.with_name(d.name + ".recovering")
    shutil.rmtree(work, ignore_errors=True)
    out = BagWriter(work / d.name, compression="zstd", custom_data=custom)
    scan: _Scan | None = None
    try:
        out.open()

        def emit(channel: Any, schema: Any, log_time: int, sequence: int, data: bytes) -> None:
            if channel.topic not in out._topics:
                qos_text = channel.metadata.get("offered_qos_profiles", "")
                profiles = parse_qos(qos_text) if qos_text else []
                out.add_topic(channel.topic, schema.name if schema is not None else None,
                              qos=profiles[0] if profiles else None)
            out.write(channel.topic, data, log_time, sequence=sequence)

        scan = _scan(file, emit, known)
        out.close()
        for name in (f"{d.name}.mcap", "metadata.yaml"):
            if not (work / d.name / name).exists():
                raise BagError(f"bag {work / d.name}: {name} was not written")
        damaged = file.with_name(file.name + ".damaged")
        k = 1
        while damaged.exists():
            k += 1
            damaged = file.with_name(f"{file.name}.damaged{k}")
        file.rename(damaged)
        (work / d.name / f"{d.name}.mcap").rename(d / f"{d.name}.mcap")
        os.replace(work / d.name / "metadata.yaml", d / "metadata.yaml")
    except (BagError, OSError) as exc:
        shutil.rmtree(work, ignore_errors=True)
        why = (f"no room for the rebuilt copy ({out._failed})" if out._failed is not None
               else _errno_text(exc) if isinstance(exc, OSError) else str(exc))
        raise BagError(f"bag {file}: cannot recover: {why}; the bag is left as it was") from None
    shutil.rmtree(work, ignore_errors=True)
    (d / _RESERVE).unlink(missing_ok=True)  # the disk a killed writer held
    assert scan is not None
    size = damaged.stat().st_size
    return RecoveryReport(d, dict(scan.counts), max(0, size - scan.good_end), scan.reason, tuple(scan.lost),
                          False, custom)


def _keep_intact(d: Path, file: Path, check: _Scan, custom: Mapping[str, str]) -> RecoveryReport:
    """An intact ``.mcap``: left as it is; metadata.yaml rebuilt from it only if missing or unreadable."""
    why = "every CRC checks out"
    try:
        _load_metadata(d)
    except BagError:
        serialized = check.metadata.get(_ROSBAG2_RECORD, {}).get("serialized_metadata")
        info = None
        if serialized:
            try:
                info = yaml.safe_load(serialized)
            except yaml.YAMLError:
                info = None
        if isinstance(info, dict):
            info["relative_file_paths"] = [file.name]
            for entry in info.get("files") or []:
                if isinstance(entry, dict):
                    entry["path"] = file.name
            meta: dict[str, Any] = {"rosbag2_bagfile_information": info}
        else:
            with _McapFile(file) as mf:
                meta = _metadata_of(file, mf, custom)
        try:
            _write_text(d / "metadata.yaml", _dump_metadata(meta))
        except OSError as exc:
            raise BagError(f"bag {d / 'metadata.yaml'}: cannot be written: {_errno_text(exc)}; the .mcap is intact "
                           f"and was left as it is") from None
        why += "; metadata.yaml rebuilt from the .mcap"
    return RecoveryReport(d, dict(check.counts), 0, why, (), True, dict(custom))
