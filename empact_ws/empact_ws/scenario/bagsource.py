"""A :class:`~empact_msgs_py.protocols.Source` that replays the source outputs recorded in a bag (SPEC §1 item 3, §7).

What the scenario script or the strategy + driver published during the recorded run — references,
motor commands, TC commands, disturbances and driver signals (:data:`empact_ws.scenario.sources.OUTPUT_TOPICS`)
— is answered again, sample for sample, at the recorded stamps. The plant and the controllers of the
re-run are live: a new controller meets the very same driver and scenario inputs, and with unchanged
controllers the re-run reproduces the recorded run message for message (the run is deterministic).

The replayed inputs are open loop: a drive-cycle driver that reacted to the vehicle speed in the
recorded run does not react again; it repeats what it did. The source's rate is the rate at which the
recorded references were published (100 Hz for strategy + driver, 1 kHz for a rig script).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from empact_msgs_py.protocols import SourceOutput
from empact_msgs_py.runlog import RunLog
from empact_msgs_py.topics import CONTROL_RATE_HZ, MEASUREMENT, STRATEGY_RATE_HZ, spec_for_topic
from empact_msgs_py.types import GroundTruth, Measurement, ShiftMode, _Base
from empact_ws.bag import bag_info, read_bag
from empact_ws.errors import BagError
from empact_ws.scenario.sources import OUTPUT_TOPICS, SourceOutputs

__all__ = ["MEASUREMENT", "REQUIRED_TOPICS", "BagSource"]

REQUIRED_TOPICS = tuple(OUTPUT_TOPICS[name] for name in SourceOutputs.REQUIRED)
"""Source topics a bag must hold to be re-run (the driver signals are optional: rig scripts have none)."""

_CONTROL_PERIOD_NS = round(1e9 / CONTROL_RATE_HZ)


def _rows(cls: type[_Base], cols: Mapping[str, npt.NDArray[Any]]) -> list[_Base]:
    """Typed messages of one RunLog topic (bools and :class:`ShiftMode` restored from their float columns)."""
    kinds = {f.name: f.type for f in fields(cls) if f.name != "stamp_ns"}
    stamps = np.asarray(cols["stamp_ns"], dtype=np.int64)
    data = {n: np.asarray(cols[n], dtype=np.float64) for n in kinds}
    out: list[_Base] = []
    for i, stamp in enumerate(stamps):
        kw: dict[str, Any] = {}
        for n, kind in kinds.items():
            v = float(data[n][i])
            kw[n] = bool(v) if kind in ("bool", bool) else ShiftMode(int(v)) if kind in ("ShiftMode", ShiftMode) else v
        out.append(cls(stamp_ns=int(stamp), **kw))
    return out


class BagSource:
    """Answers each sample with the source outputs the bag recorded at that sample's stamp.

    ``log`` is a RunLog (:func:`empact_ws.bag.read_bag`) holding :data:`REQUIRED_TOPICS` and the
    measurement. Stamps are taken relative to the bag's first measurement, so a re-run that starts
    at t = 0 meets sample k of the recording at its own sample k. The source is over after the
    recording's last measurement sample: a re-run has as many samples as the recorded run.
    """

    def __init__(self, log: RunLog, *, where: str = "run log") -> None:
        missing = [t for t in (MEASUREMENT, *REQUIRED_TOPICS) if t not in log or not len(log[t]["stamp_ns"])]
        if missing:
            present = ", ".join(sorted(t for t in log if len(log[t].get("stamp_ns", ())))) or "none"
            raise BagError(f"{where}: needed topic {missing[0]} is missing (topics present: {present}); "
                           f"a re-run needs {', '.join((MEASUREMENT, *REQUIRED_TOPICS))}")
        meas_t = np.asarray(log[MEASUREMENT]["stamp_ns"], dtype=np.int64)
        self.t0_ns = int(meas_t[0])
        self.samples = int(meas_t.size)
        """Measurement samples of the recording (the re-run's length)."""
        self.end_ns = int(meas_t[-1] - self.t0_ns)
        """Stamp of the recording's last sample, relative to its first [ns]."""
        refs_t = np.asarray(log[OUTPUT_TOPICS["references"]]["stamp_ns"], dtype=np.int64) - self.t0_ns
        self.rate_hz = self._rate(refs_t, has_driver=OUTPUT_TOPICS["driver"] in log, where=where)
        period = round(1e9 / self.rate_hz)
        self._by_stamp: dict[str, dict[int, _Base]] = {}
        for name, topic in OUTPUT_TOPICS.items():
            if topic not in log or not len(log[topic]["stamp_ns"]):
                self._by_stamp[name] = {}
                continue
            msgs = _rows(spec_for_topic(topic).message, log[topic])
            rel = [m.stamp_ns - self.t0_ns for m in msgs]
            off = next((s for s in rel if s < 0 or s % period), None)
            if off is not None:
                raise BagError(f"{where}: topic {topic}: a message at {(off + self.t0_ns) * 1e-9:.6f} s lies off "
                               f"the source's {self.rate_hz:g} Hz sample grid; it cannot be replayed in lockstep")
            self._by_stamp[name] = dict(zip(rel, msgs, strict=True))
        if 0 not in self._by_stamp["references"]:
            raise BagError(f"{where}: topic {OUTPUT_TOPICS['references']} has no message at the first sample")
        self.answered = 0

    @staticmethod
    def _rate(refs_t: npt.NDArray[np.int64], *, has_driver: bool, where: str) -> float:
        """The recorded source's rate [Hz], from the spacing of its references."""
        if refs_t.size < 2:  # a recording shorter than one source period: any rate replays it alike
            return STRATEGY_RATE_HZ if has_driver else CONTROL_RATE_HZ
        period = int(np.min(np.diff(refs_t)))
        if period <= 0 or period % _CONTROL_PERIOD_NS:
            raise BagError(f"{where}: /empact/references stamps are not increasing on the 1 ms sample grid "
                           f"(smallest spacing {period} ns)")
        return 1e9 / period

    @classmethod
    def from_bag(cls, path: Path | str) -> BagSource:
        """Read the source topics and the measurement stamps of a bag (:class:`BagError` if any is missing)."""
        info = bag_info(path)
        for topic in (MEASUREMENT, *REQUIRED_TOPICS):
            lacks = info.lacks(topic)
            if lacks is not None:
                raise BagError(f"bag {path}: needed topic {topic} {lacks}; a re-run needs "
                               f"{', '.join((MEASUREMENT, *REQUIRED_TOPICS))}")
        log = read_bag(path, topics=[MEASUREMENT, *OUTPUT_TOPICS.values()])
        return cls(log, where=f"bag {path}")

    def reset(self) -> None:
        """Back to the first sample (the recording itself is immutable)."""
        self.answered = 0

    def update(self, measurement: Measurement, truth: GroundTruth | None) -> SourceOutput:
        """The recorded outputs of the sample stamped like ``measurement`` (``None`` where nothing was recorded)."""
        stamp = measurement.stamp_ns
        self.answered += 1

        def at(name: str) -> Any:
            msg = self._by_stamp[name].get(stamp)
            if msg is not None and msg.stamp_ns != stamp:
                msg = dataclasses.replace(msg, stamp_ns=stamp)
            return msg

        return SourceOutput(references=at("references"), motor=at("motor"), tc=at("tc"),
                            disturbance=at("disturbance"), driver=at("driver"))

    def done(self, stamp_ns: int) -> bool:
        """Over once past the recording's last sample."""
        return stamp_ns > self.end_ns

    @property
    def duration(self) -> float:
        """Sim time of the recording: one control period per measurement sample [s]."""
        return self.samples * _CONTROL_PERIOD_NS * 1e-9
