"""The recorded messages in column form: one ``RunLog`` for the batch runner, the bag reader and the analysis.

A RunLog is ``{topic: {field: array}}`` (api.md §4): per topic of :data:`empact_msgs_py.topics.TOPICS`, one
array per message field in message order, ``stamp_ns`` as int64 (sim time), numbers as float64 (bools and
enums as their value), and the ``/diagnostics`` fields as object arrays. The batch runner builds it in memory,
:func:`empact_ws.bag.read_bag` reads it from a bag, and every summary reads only it.
"""

from __future__ import annotations

from typing import Any

import numpy.typing as npt

__all__ = ["Columns", "RunLog"]

Columns = dict[str, npt.NDArray[Any]]
"""One topic of a run: field name → the field's values, one per message (``stamp_ns`` included)."""

RunLog = dict[str, Columns]
"""A run: topic name → its :data:`Columns`."""
