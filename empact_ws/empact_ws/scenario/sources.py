"""Build a scenario case's source (scenario script or drive cycle) from its ``source:`` mapping."""

from __future__ import annotations

import dataclasses
import importlib
import operator
from collections.abc import Callable, Mapping
from typing import Any

from empact_msgs_py.protocols import Source, SourceOutput
from empact_msgs_py.topics import DISTURBANCE, DRIVER, MOTOR_COMMAND, REFERENCES, TC_COMMAND
from empact_msgs_py.types import STAMP_NS_MAX, Disturbance, Measurement, MotorCommand, TcCommand, _Base, unchecked
from empact_ws.errors import ScenarioError

__all__ = ["OUTPUT_TOPICS", "SOURCE_KINDS", "SourceOutputs", "make_source"]


SOURCE_KINDS = {
    "rig-script": "empact_ws.scenario.rig_script:RigScriptSource",
    "drive-cycle": "empact_strategy.source:DriveCycleSource",
}
"""Scenario ``source.kind`` → the class that builds the source (``Class.from_config(params, cfg)``)."""


def make_source(params: Any, case: Mapping[str, Any]) -> Source:
    """The :class:`~empact_msgs_py.protocols.Source` of a case (as :func:`empact_ws.scenario.load_scenario`
    expands it)."""
    cfg = dict(case["source"])
    kind = cfg.get("kind", "")
    if kind not in SOURCE_KINDS:
        raise ScenarioError(f"case {case.get('name')}: source.kind must be one of {sorted(SOURCE_KINDS)}, got {kind!r}")
    module, _, name = SOURCE_KINDS[kind].partition(":")
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ScenarioError(f"source kind {kind!r}: {SOURCE_KINDS[kind]} is not available ({exc})") from None
    source: Source = cls.from_config(params, cfg)
    return source


OUTPUT_TOPICS = {
    "references": REFERENCES,
    "motor": MOTOR_COMMAND,
    "tc": TC_COMMAND,
    "disturbance": DISTURBANCE,
    "driver": DRIVER,
}
"""Where each field of :class:`SourceOutput` goes."""


class SourceOutputs:
    """Hold-and-restamp logic of a source's outputs (ROS-free; the batch runner can use it too)."""

    REQUIRED = ("references", "motor", "tc", "disturbance")

    def __init__(self, source: Source, *, tc_lock_initial: bool = True) -> None:
        self.source = source
        self.last: dict[str, _Base | None] = {
            "references": None,
            "motor": MotorCommand(stamp_ns=0, T_S1=0.0, T_S2=0.0),
            "tc": TcCommand(stamp_ns=0, lock=tc_lock_initial),
            "disturbance": Disturbance(stamp_ns=0),
            "driver": None,
        }

    def answer(self, meas: Measurement) -> dict[str, _Base]:
        """The messages to publish for this measurement, keyed by :data:`OUTPUT_TOPICS` field."""
        out: SourceOutput = self.source.update(meas, None)
        stamp = meas.stamp_ns
        result: dict[str, _Base] = {}
        for name in OUTPUT_TOPICS:
            new = getattr(out, name)
            value = new if new is not None else self.last[name]
            if value is None:
                if name in self.REQUIRED:
                    raise ScenarioError(f"the source produced no {name} at t = {meas.stamp_s:.3f} s")
                continue
            if value.stamp_ns != stamp:
                value = _restamp(value, stamp)
            self.last[name] = value
            result[name] = value
        return result


_VALUES: dict[type, Callable[[Any], tuple[Any, ...]]] = {}
"""Per message class: the getter of its non-stamp field values in declaration order."""


def _restamp(msg: _Base, stamp_ns: int) -> _Base:
    """``dataclasses.replace(msg, stamp_ns=stamp_ns)``: the message's fields are valid already, so only the
    new stamp needs the constructor's check (a valid integer stamp skips it)."""
    if type(stamp_ns) is not int or not 0 <= stamp_ns < STAMP_NS_MAX:
        return dataclasses.replace(msg, stamp_ns=stamp_ns)  # raises the constructor's MessageError
    cls = type(msg)
    getter = _VALUES.get(cls)
    if getter is None:
        names = [f.name for f in dataclasses.fields(cls) if f.name != "stamp_ns"]
        if not names:
            return dataclasses.replace(msg, stamp_ns=stamp_ns)
        one = operator.attrgetter(*names)
        getter = _VALUES[cls] = (lambda m: (one(m),)) if len(names) == 1 else one
    return unchecked(cls, stamp_ns, getter(msg))
