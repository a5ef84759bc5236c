"""Bags: rosbag2 directories with MCAP storage — writer, reader into a RunLog, and crash recovery (SPEC §7).

Writer
------
:class:`BagWriter` writes serialized CDR messages *as received* (raw bytes, no deserialization) into a
rosbag2 directory ``<dir>/metadata.yaml`` + ``<dir>/<dir name>.mcap`` through rosbags' rosbag2
``Writer`` with its MCAP storage plugin. Chunks are zstd-compressed (``compression="zstd"``, the
rosbag2 "storage" compression of MCAP) and each topic carries its type, message definition, type hash
and offered QoS profile (from :mod:`empact_msgs_py.topics`).

Crash safety. MCAP keeps messages in chunks; a chunk is written to the file (and the file flushed to
the kernel) when it holds ``chunk_bytes`` of uncompressed records or when ``flush_period_s`` of wall
time has passed since the last flush, whichever comes first. A process killed mid-run (SIGKILL) loses
at most the pending chunk: **at most ``chunk_bytes`` (default 256 KiB) of records and at most
``flush_period_s`` (default 1 s) of wall time**; the ``.mcap`` then has no summary and no footer and
there is no ``metadata.yaml`` (rosbag2 writes it on close). :func:`recover` rebuilds both from the
complete chunks; the ``mcap`` library's streaming reader reads such a file as it is.

Reader
------
:func:`read_bag` turns a bag into the RunLog of api.md §4: ``{topic: {field: array}}`` with the typed
messages of :mod:`empact_msgs_py.types` (``stamp_ns`` int64 from the header stamp, bools and modes as
float 0/1). Every message is checked as :meth:`JointGroup.from_arrays` checks it (names, lengths,
finiteness); the common case — every message of a topic laid out like the first — is decoded with
numpy in one pass and only deviating messages go through the typed parser, so a malformed one raises
the same :class:`~empact_msgs_py.errors.MessageError` text inside a :class:`BagError`.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Self, cast

import numpy as np
import numpy.typing as npt
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer, WriterError
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.typesys import Stores, get_typestore

from empact_msgs_py import cdr
from empact_msgs_py.errors import MessageError
from empact_msgs_py.topics import TOPICS, QosKind, TopicSpec
from empact_msgs_py.types import Diagnostics, JointGroup, SignalGroup, _Base
from empact_ws.errors import BagError

__all__ = [
    "DEFAULT_CHUNK_BYTES",
    "DEFAULT_FLUSH_PERIOD_S",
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
    "write_runlog",
]

RunLog = dict[str, dict[str, npt.NDArray[Any]]]
"""``{topic: {field: array}}`` (api.md §4)."""

DEFAULT_CHUNK_BYTES = 256 * 1024
"""Uncompressed chunk size at which a chunk is written [bytes]; bounds what a kill loses."""
DEFAULT_FLUSH_PERIOD_S = 1.0
"""Wall time after which the pending chunk is written even if small [s]; bounds what a kill loses."""

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
"""Message definitions of ROS 2 Jazzy's common_interfaces (rosbags' own copy: no ROS install needed)."""

_SPECS: dict[str, TopicSpec] = {t.name: t for t in TOPICS}
_JOINT_STATE = "sensor_msgs/msg/JointState"
_DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"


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
        try:
            self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        except WriterError as exc:
            raise BagError(f"bag {self.path}: {exc}") from None
        if compression == "zstd":
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(key, str(value))
        self._chunk_bytes = chunk_bytes
        self._flush_period_s = flush_period_s
        self._clock = clock
        self._connections: dict[str, Any] = {}
        self._counts: dict[str, int] = {}
        self._bytes: dict[str, int] = {}
        self._chunks = 0
        self._flushed = 0
        self._last_flush = 0.0
        self._open = False
        self._closed_stats: BagStats | None = None

    # -- lifecycle
    def open(self) -> Self:
        """Create the directory and the ``.mcap`` file (the directory must not exist)."""
        try:
            self._writer.open()
        except WriterError as exc:
            raise BagError(f"bag {self.path}: {exc}") from None
        self._open = True
        self._last_flush = self._clock()
        return self

    def __enter__(self) -> Self:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        if self._open:
            self.close()

    @property
    def _storage(self) -> McapWriter:
        # rosbags 0.11's MCAP storage object: we close its pending chunk early and flush its file so that
        # a killed process leaves every older chunk on disk (pinned rosbags; see test_ws_bag_kill).
        return cast(McapWriter, self._writer.storage)

    @property
    def mcap_file(self) -> Path:
        """The ``.mcap`` file inside the bag directory."""
        return mcap_path(self.path)

    def add_topic(self, name: str, msgtype: str | None = None, *, qos: QosKind | Qos | None = None) -> None:
        """Register topic ``name``; type and QoS default to the contract's (``TOPICS``) or JointState/STREAM."""
        if not self._open:
            raise BagError(f"bag {self.path}: add_topic({name!r}) before open()")
        if name in self._connections:
            return
        spec = _SPECS.get(name)
        kind = msgtype or (spec.carrier if spec else _JOINT_STATE)
        if kind not in TYPESTORE.types:
            raise BagError(f"bag {self.path}: topic {name}: message type {kind!r} unknown to the Jazzy typestore")
        q = qos if qos is not None else (spec.qos if spec else QosKind.STREAM)
        profile = qos_for(q) if isinstance(q, QosKind) else q
        self._connections[name] = self._writer.add_connection(name, kind, typestore=TYPESTORE,
                                                              offered_qos_profiles=[profile])
        self._counts[name] = 0
        self._bytes[name] = 0

    def write(self, topic: str, data: bytes | memoryview, stamp_ns: int) -> None:
        """Append one serialized message with log time ``stamp_ns`` (the sim-time stamp) [ns]."""
        conn = self._connections.get(topic)
        if conn is None:
            raise BagError(f"bag {self.path}: write to topic {topic!r} that was not added")
        self._writer.write(conn, int(stamp_ns), data)
        self._counts[topic] += 1
        self._bytes[topic] += len(data)
        storage = self._storage
        if storage.chunk.bio.tell() >= self._chunk_bytes or self._clock() - self._last_flush >= self._flush_period_s:
            self.flush()

    def write_message(self, topic: str, obj: _Base) -> None:
        """Serialize a typed message (:func:`serialize`) and write it stamped with its own stamp."""
        self.write(topic, serialize(obj), obj.stamp_ns)

    def flush(self) -> None:
        """Write the pending chunk (if any) and hand the file's buffer to the OS."""
        storage = self._storage
        if storage.chunk.bio.tell():
            storage.close_chunk()
            self._chunks += 1
        storage.bio.flush()
        self._flushed = sum(self._counts.values())
        self._last_flush = self._clock()

    @property
    def flushed_messages(self) -> int:
        """Messages already in the file: a kill now would lose only the others (the pending chunk)."""
        return self._flushed

    def stats(self) -> BagStats:
        """What has been written so far (or in total, after close)."""
        if self._closed_stats is not None:
            return self._closed_stats
        size = self.mcap_file.stat().st_size if self.mcap_file.exists() else 0
        return BagStats(self.path, dict(self._counts), dict(self._bytes), self._chunks, size)

    def close(self) -> BagStats:
        """Write the last chunk, the MCAP summary and footer and ``metadata.yaml``; return the stats."""
        if self._closed_stats is not None:
            return self._closed_stats
        if self._storage.chunk.bio.tell():
            self._chunks += 1
        self._writer.close()
        self._open = False
        self._closed_stats = BagStats(self.path, dict(self._counts), dict(self._bytes), self._chunks,
                                      self.mcap_file.stat().st_size)
        return self._closed_stats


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
    """Topics (type, message count), time span and custom data of a bag."""

    path: Path
    topics: dict[str, tuple[str, int]]
    start_ns: int
    end_ns: int
    custom_data: dict[str, str] = field(default_factory=dict)


def _reader(d: Path) -> Any:
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag2 import ReaderError

    reader = AnyReader([d], default_typestore=TYPESTORE)
    try:
        reader.open()
    except (AnyReaderError, ReaderError) as exc:
        text = str(exc)
        if "end magic" in text or "footer" in text.lower():
            text = (f"truncated or unclosed MCAP ({text.rstrip('.')}: no footer at the end); the writer did not "
                    f"finish — rebuild with recover() / `empact analyze --recover`")
        raise BagError(f"bag {mcap_path(d)}: cannot be read: {text}") from None
    except Exception as exc:  # corrupt index, bad YAML, decompression error
        raise BagError(f"bag {mcap_path(d)}: corrupt: {type(exc).__name__}: {exc}") from None
    return reader


def bag_info(path: Path | str) -> BagInfo:
    """Describe a closed bag; :class:`BagError` if it is missing, unclosed or corrupt."""
    d = _bag_dir(path)
    reader = _reader(d)
    try:
        topics = {c.topic: (c.msgtype, int(c.msgcount)) for c in reader.connections}
        import yaml

        meta = yaml.safe_load((d / "metadata.yaml").read_text()) or {}
        raw = (meta.get("rosbag2_bagfile_information") or {}).get("custom_data") or {}
        custom = {str(k): str(v) for k, v in raw.items()}
        return BagInfo(d, topics, int(reader.start_time), int(reader.end_time), custom)
    finally:
        reader.close()


# --------------------------------------------------------------------------------------------------
# Reader


def _iter_raw(d: Path, topics: set[str] | None) -> Iterator[tuple[str, str, bytes]]:
    reader = _reader(d)
    try:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        try:
            for conn, _t, raw in reader.messages(connections=conns):
                yield conn.topic, conn.msgtype, raw
        except Exception as exc:  # truncated chunk, CRC or zstd error inside the data section
            raise BagError(f"bag {mcap_path(d)}: corrupt data: {type(exc).__name__}: {exc}") from None
    finally:
        reader.close()


_BATCH = 20_000
"""Messages per topic decoded at a time (bounds the reader's memory to the columns plus one batch)."""


def read_bag(path: Path | str, *, topics: Sequence[str] | None = None, require: Sequence[str] = ()) -> RunLog:
    """Read a closed bag into a RunLog (contract topics only; others are skipped).

    ``topics`` limits what is read; every topic of ``require`` must be present with at least one
    message, else :class:`BagError` names it. Malformed messages raise :class:`BagError` carrying the
    :class:`MessageError` text and the message's index and stamp.

    JointState topics give ``stamp_ns`` (int64) and one float64 column per field of the typed message
    (bools and :class:`ShiftMode` as floats). ``/diagnostics`` gives one row per *status*: ``stamp_ns``,
    ``name``, ``level`` (float), ``message``, ``hardware_id`` (object arrays of str) and ``values``
    (object array of dicts).
    """
    d = _bag_dir(path)
    file = mcap_path(d)
    wanted = set(topics) | set(require) if topics is not None else None
    pending: dict[str, list[bytes]] = {}
    parts: dict[str, list[dict[str, npt.NDArray[Any]]]] = {}
    done: dict[str, int] = {}

    def decode(topic: str) -> None:
        items = pending.pop(topic, [])
        if not items:
            return
        message = _SPECS[topic].message
        try:
            if issubclass(message, Diagnostics):
                cols = _diagnostics_columns(items)
            else:
                cols = _joint_state_columns(cast(type[JointGroup | SignalGroup], message), items)
        except _BadMessage as exc:
            stamp = f"stamp {exc.stamp_ns} ns" if exc.stamp_ns >= 0 else "stamp unreadable"
            raise BagError(f"bag {file}: topic {topic}: message #{done.get(topic, 0) + exc.index} ({stamp}): "
                           f"{exc.error}") from None
        parts.setdefault(topic, []).append(cols)
        done[topic] = done.get(topic, 0) + len(items)

    for topic, msgtype, raw in _iter_raw(d, wanted):
        spec = _SPECS.get(topic)
        if spec is None or msgtype != spec.carrier:
            continue
        batch = pending.setdefault(topic, [])
        batch.append(raw)
        if len(batch) >= _BATCH:
            decode(topic)
    for topic in list(pending):
        decode(topic)
    for name in require:
        if not done.get(name):
            present = ", ".join(sorted(done)) or "none"
            raise BagError(f"bag {file}: needed topic {name} is missing (contract topics present: {present})")
    log: RunLog = {}
    for topic, chunks in parts.items():
        log[topic] = chunks[0] if len(chunks) == 1 else {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}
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
    from dataclasses import fields

    from empact_msgs_py.types import ShiftMode

    kind = {f.name: f.type for f in fields(cls)}.get(name)
    if kind in ("bool", bool):
        return lambda v: (v == 0.0) | (v == 1.0)
    if kind in ("ShiftMode", ShiftMode):
        allowed = np.array([float(m) for m in ShiftMode])
        return lambda v: np.isin(v, allowed)
    return None


def _diagnostics_columns(items: list[bytes]) -> dict[str, npt.NDArray[Any]]:
    """One row per status: stamp_ns, name, level, message, hardware_id, values (dict)."""
    rows: list[tuple[int, str, int, str, str, dict[str, str]]] = []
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
    return out


def _typed_rows(cls: type[_Base], cols: Mapping[str, npt.NDArray[Any]]) -> Iterator[_Base]:
    """Typed messages of a RunLog topic, row by row (the inverse of read_bag's columns)."""
    from dataclasses import fields

    from empact_msgs_py.types import DiagnosticLevel, DiagnosticStatus, ShiftMode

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
    """What :func:`recover` kept: messages per topic, bytes of the damaged tail dropped, why it stopped."""

    path: Path
    messages: dict[str, int]
    dropped_tail_bytes: int
    stopped_because: str

    @property
    def total_messages(self) -> int:
        """Messages kept."""
        return sum(self.messages.values())


def recover(path: Path | str) -> RecoveryReport:
    """Rebuild a bag whose writer was killed: a closed ``.mcap`` and ``metadata.yaml`` from its complete chunks.

    Streams the damaged file with the ``mcap`` library's record reader (CRCs checked) and copies every
    message of every complete chunk into a new bag; the original ``.mcap`` is kept as
    ``<name>.mcap.damaged``. Messages of a chunk cut by the kill are lost (at most ``chunk_bytes`` of
    records / ``flush_period_s`` of wall time, see the module docstring).
    """
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from rosbags.rosbag2.metadata import parse_qos

    p = Path(path)
    if not p.exists():
        raise BagError(f"bag {p}: no such file or directory")
    d = p.parent if p.suffix == ".mcap" else p
    file = mcap_path(d)
    if not file.exists():
        raise BagError(f"bag {d}: no .mcap file to recover")
    size = file.stat().st_size
    tmp = d.with_name(d.name + ".recovering")
    counts: dict[str, int] = {}
    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    reason = "complete file"
    good = 0
    with file.open("rb") as f, BagWriter(tmp, compression="zstd") as out:
        reader = StreamReader(f, skip_magic=False, emit_chunks=False, validate_crcs=True)
        try:
            for rec in reader.records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    ch = channels[rec.channel_id]
                    if ch.topic not in counts:
                        qos_text = ch.metadata.get("offered_qos_profiles", "")
                        profiles = parse_qos(qos_text) if qos_text else []
                        schema = schemas.get(ch.schema_id)
                        out.add_topic(ch.topic, schema.name if schema is not None else None,
                                      qos=profiles[0] if profiles else None)
                        counts[ch.topic] = 0
                    out.write(ch.topic, rec.data, rec.log_time)
                    counts[ch.topic] += 1
                good = f.tell()
        except BagError:
            raise
        except Exception as exc:  # EndOfFile on a cut chunk, zstd/CRC error on a damaged one
            reason = f"{type(exc).__name__}: {exc}".rstrip(": ")
    if not counts:
        _remove_tree(tmp)
        raise BagError(f"bag {file}: nothing recoverable, no complete chunk ({reason})")
    file.rename(file.with_name(file.name + ".damaged"))
    (tmp / f"{tmp.name}.mcap").rename(file)
    meta = (tmp / "metadata.yaml").read_text().replace(f"{tmp.name}.mcap", file.name)
    (d / "metadata.yaml").write_text(meta)
    _remove_tree(tmp)
    return RecoveryReport(d, counts, max(0, size - good), reason)


def _remove_tree(d: Path) -> None:
    for child in d.iterdir():
        child.unlink()
    d.rmdir()
