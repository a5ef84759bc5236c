"""The recorded messages in column form: one ``RunLog`` for the batch runner, the bag reader and the analysis.

A RunLog is ``{topic: {field: array}}`` (api.md §4): per topic of :data:`empact_msgs_py.topics.TOPICS`, one
array per message field in message order, ``stamp_ns`` as int64 (sim time), numbers as float64 (bools and
enums as their value), and the ``/diagnostics`` fields as object arrays. The batch runner builds it in memory
with a :class:`Recorder`, :func:`empact_ws.bag.read_bag` reads it from a bag, and every summary reads only it.
"""

from __future__ import annotations

import operator
import struct
from dataclasses import fields
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["Columns", "Recorder", "RunLog"]

Columns = dict[str, npt.NDArray[Any]]
"""One topic of a run: field name → the field's values, one per message (``stamp_ns`` included)."""

RunLog = dict[str, Columns]
"""A run: topic name → its :data:`Columns`."""


class _Channel:
    """One topic's columns: each message packed (stamp as int64, then its values as float64) onto one
    byte buffer, a row per message (one ``attrgetter`` and one ``struct`` call per message)."""

    __slots__ = ("add", "buffer", "names", "width")

    def __init__(self, cls: type) -> None:
        names = [f.name for f in fields(cls)]
        self.names = names
        values = [n for n in names if n != "stamp_ns"]
        self.width = len(values)
        self.buffer = bytearray()
        extend, pack = self.buffer.extend, struct.Struct(f"<q{len(values)}d").pack
        getter = operator.attrgetter("stamp_ns", *values)

        def add(m: Any) -> None:
            extend(pack(*getter(m)))

        self.add: Any = add

    def adder_values(self) -> Any:
        """``add(stamp_ns, values)``: a message given as its stamp and its non-stamp field values in order."""
        extend, pack = self.buffer.extend, struct.Struct(f"<q{self.width}d").pack

        def add(stamp_ns: int, values: Any) -> None:
            extend(pack(stamp_ns, *values))

        return add

    def rows(self) -> np.ndarray:
        """The rows so far as a structured array view (``stamp``: int64, ``values``: float64 × width)."""
        dtype = np.dtype([("stamp", "<i8"), ("values", "<f8", (self.width,))])
        return np.frombuffer(self.buffer, dtype=dtype)


class Recorder:
    """Accumulates messages per topic into columns (the RunLog of api.md §4).

    Each message is taken as one tuple of its fields (one ``attrgetter`` call) packed onto the topic's
    byte buffer (:class:`_Channel`), so a 23-minute cycle costs 8 bytes per value, not a Python float
    object each. Stamps stay int64; bools and enums become 0/1 and their value as float.
    :meth:`adder` gives a topic's per-message function, for loops that add to a topic every sample.
    """

    def __init__(self) -> None:
        self._channels: dict[str, _Channel] = {}

    @property
    def names(self) -> dict[str, list[str]]:
        """Topic → its message's field names (``stamp_ns`` included), for the topics seen so far."""
        return {t: ch.names for t, ch in self._channels.items()}

    def add(self, topic: str, msg: Any) -> None:
        """Record ``msg`` on ``topic``."""
        ch = self._channels.get(topic)
        if ch is None:
            ch = self._channels[topic] = _Channel(type(msg))
        ch.add(msg)

    def adder(self, topic: str, cls: type) -> Any:
        """``add(msg)`` for the messages (of class ``cls``) of ``topic``: :meth:`add` without the lookup."""
        ch = self._channels.get(topic)
        if ch is None:
            ch = self._channels[topic] = _Channel(cls)
        return ch.add

    def adder_values(self, topic: str, cls: type) -> Any:
        """``add(stamp_ns, values)`` for ``topic``: a message of ``cls`` given by its stamp and field values."""
        ch = self._channels.get(topic)
        if ch is None:
            ch = self._channels[topic] = _Channel(cls)
        return ch.adder_values()

    def log(self) -> RunLog:
        """The RunLog of the messages so far: int64 stamps, float64 values (copies: recording may go on)."""
        out: RunLog = {}
        for topic, ch in self._channels.items():
            if not ch.buffer:  # an adder's topic that got no message: not in the log, as before
                continue
            rows = ch.rows()
            values = rows["values"]
            cols: dict[str, np.ndarray] = {}
            i = 0
            for n in ch.names:
                if n == "stamp_ns":
                    cols[n] = np.array(rows["stamp"], dtype=np.int64)  # copies: the buffer may grow later
                else:
                    cols[n] = np.array(values[:, i], dtype=np.float64)
                    i += 1
            del rows, values
            out[topic] = cols
        return out
