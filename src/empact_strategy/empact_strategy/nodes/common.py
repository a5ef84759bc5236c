"""What the ``driver`` and ``strategy`` nodes share: the node frame and the cycle from ROS parameters."""

from __future__ import annotations

import dataclasses
import time
from abc import ABCMeta, abstractmethod
from time import perf_counter_ns
from typing import Any, TypeVar

import yaml
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from empact_msgs_py import cdr, ros
from empact_msgs_py.guard import Bounds, Decision, InputGuard, Policy, Verdict
from empact_msgs_py.lockstep import DIAGNOSTICS_STALL_S, DiagnosticsSchedule, is_due, period_ns
from empact_msgs_py.timing import CallbackTiming, TimingThresholds, declare_thresholds
from empact_msgs_py.topics import DIAGNOSTICS, MEASUREMENT
from empact_msgs_py.types import DiagnosticLevel, Diagnostics, DiagnosticStatus, Measurement
from empact_plant.params import load_params
from empact_strategy.config import CycleConfig
from empact_strategy.errors import ParameterError

__all__ = ["WAIT_WARN_S", "CycleNode", "core_from_parameters"]

C = TypeVar("C")


def core_from_parameters(node: Node, cls: type[C]) -> C:
    """Build a drive cycle's core (``cls(params, config)``) from the node's ROS parameters ``source`` (the
    case's resolved ``source:`` mapping as YAML text, as ``empact run --processes`` hands it over; e.g.
    ``{kind: drive-cycle, cycle: ftp72}``) and ``config`` (the plant parameter set)."""
    source_text = str(ros.declare(node, "source", "", "the case's source mapping, YAML text (drive-cycle source)",
                                  read_only=True))
    config = str(ros.declare(node, "config", "", "plant parameter set", read_only=True))
    for name, value in (("source", source_text), ("config", config)):
        if not value:
            raise ParameterError(f"{node.get_name()}.{name}", value, "is required")
    try:
        source = yaml.safe_load(source_text)
    except yaml.YAMLError as exc:
        raise ParameterError(f"{node.get_name()}.source", source_text[:60], f"is not YAML ({exc})") from None
    if not isinstance(source, dict):
        raise ParameterError(f"{node.get_name()}.source", source_text[:60], "must be a YAML mapping")
    params = load_params(config)
    return cls(params, CycleConfig.from_config(params, source))  # type: ignore[call-arg]


WAIT_WARN_S = 1.0
"""A due measurement waiting longer than this for its partner message [s of wall time] is a WARN."""


class CycleNode(Node, metaclass=ABCMeta):
    """What the ``driver`` and ``strategy`` nodes share: a drive-cycle core answering the due 1 kHz
    measurements (raw subscription, parsed only when due) once ``self.sync`` pairs them with the partner
    message (:attr:`PARTNER`); counters and ``/diagnostics``.

    Inputs go through an :class:`~empact_msgs_py.guard.InputGuard`: a rejected message is counted and
    reported (topic, sender, count); one that stands for a new sample is replaced by the topic's last good
    value, or raises under ``input_policy: stop``. ``/diagnostics`` come at the first sample and whenever
    the sim time of the answered samples crosses a whole second, stamped with that sample, at the first
    rejection of each kind, and on the wall clock only while no sample comes for
    :data:`~empact_msgs_py.lockstep.DIAGNOSTICS_STALL_S`; WARN while a due sample waits for its partner
    (:data:`WAIT_WARN_S`) or after rejected inputs. The periodic statuses carry the execution time of the
    callbacks of the due samples over the last window (:mod:`empact_msgs_py.timing`, from the end of the
    first answer on), which raises the level by the ``diagnostics.execution_time.*`` parameters (defaults:
    half and all of the node's period).

    A subclass sets ``self.sync`` and its publishers, sets :attr:`WAITING` and :attr:`PARTNER`, and
    implements the abstract :meth:`offer_partner`, :meth:`publish_answer` and :meth:`diagnostic_values`.
    """

    WAITING = ""
    """The WARN message while a due sample waits for its partner."""
    PARTNER: tuple[str, type] = ("", object)
    """The partner message's topic and class."""

    def __init__(self, name: str, context: Context | None, core: Any, core_cls: type,
                 control_period_ns: int, *, namespace: str = "", bounds: Bounds | None = None,
                 input_policy: str | None = None) -> None:
        overrides = [] if input_policy is None else [Parameter("input_policy", value=input_policy)]
        super().__init__(name, context=context, namespace=namespace or None, parameter_overrides=overrides)
        self.core = core if core is not None else core_from_parameters(self, core_cls)
        self.period_ns = period_ns(self.core.rate_hz, control_period_ns)
        policy = str(ros.declare(self, "input_policy", "hold", "a rejected input of a new sample: 'hold' (the "
                                 "last good value is used) or 'stop' (the node raises, ending a lockstep run)",
                                 read_only=True))
        if policy not in tuple(Policy):
            raise ParameterError(f"{name}.input_policy", policy, "must be 'hold' or 'stop'")
        topic = self.PARTNER[0]
        self.guard = InputGuard(name, policy=policy, bounds={topic: bounds} if bounds else None)
        self.timing = CallbackTiming(declare_thresholds(
            lambda key, default, description: ros.declare(self, key, default, description, read_only=True,
                                                          floating_range=(1.0, 1e7)),
            TimingThresholds.for_period(self.period_ns), node=name))
        self.sync: Any = None
        self.pub_diag = ros.create_publisher(self, DIAGNOSTICS)
        ros.create_input_subscription(self, MEASUREMENT, self._on_raw_measurement)
        ros.create_input_subscription(self, topic, self._on_raw_partner)
        self.answered = 0
        self.finished = False
        self._last_stamp = -1
        self._waiting_since: float | None = None
        self._reported_rejections = 0
        self.diagnostics = DiagnosticsSchedule(stall_s=DIAGNOSTICS_STALL_S, start_wall_s=time.monotonic())
        self.create_timer(0.25, self._diagnostics_fallback)

    @abstractmethod
    def offer_partner(self, stamp_ns: int, partner: Any) -> list[tuple[Measurement, Any]]:
        """Give ``self.sync`` the partner message stamped ``stamp_ns`` (``None``: rejected, none good yet)."""

    @abstractmethod
    def publish_answer(self, meas: Measurement, partner: Any) -> None:
        """Run the core on one ready sample and publish its messages."""

    @abstractmethod
    def diagnostic_values(self) -> dict[str, str]:
        """The node's own ``/diagnostics`` values."""

    def _check(self, topic: str, cls: type, data: bytes, sender: str, foreign: bool) -> Decision:
        """The guard's verdict on one input (a ``STOP`` raises); a new kind of rejection is reported."""
        parsed, stamp = ros.parse_input(cls, data)
        decision = self.guard.check(topic, parsed, stamp_ns=stamp, sender=sender, foreign=foreign)
        if decision.verdict is not Verdict.ACCEPT:
            ros.report_rejection(self, self.guard, decision, self._publish_diagnostics, self._last_stamp)
        return decision

    def _on_raw_measurement(self, data: bytes, sender: str = "", foreign: bool = False) -> None:
        if not foreign:  # only the due samples are parsed (and checked): the others are not this node's
            stamp = cdr.header_stamp_ns(data)
            if stamp is not None and not is_due(stamp, self.period_ns):
                return
        start = perf_counter_ns()  # timed: the callbacks of the due samples
        try:
            d = self._check(MEASUREMENT, Measurement, data, sender, foreign)
            if d.verdict is Verdict.ACCEPT:
                meas = d.message
            elif d.verdict is Verdict.HOLD and d.held is not None:
                meas = dataclasses.replace(d.held, stamp_ns=d.rejection.stamp_ns)  # type: ignore[union-attr]
            else:
                return
            if is_due(meas.stamp_ns, self.period_ns):
                self._answer(self.sync.offer_measurement(meas.stamp_ns, meas))
        finally:
            self.timing.record(start)

    def _on_raw_partner(self, data: bytes, sender: str = "", foreign: bool = False) -> None:
        start = perf_counter_ns()
        try:
            d = self._check(self.PARTNER[0], self.PARTNER[1], data, sender, foreign)
            if d.verdict is Verdict.ACCEPT:
                self._answer(self.offer_partner(d.message.stamp_ns, d.message))
            elif d.verdict is Verdict.HOLD:
                stamp = d.rejection.stamp_ns  # type: ignore[union-attr]
                held = dataclasses.replace(d.held, stamp_ns=stamp) if d.held is not None else None
                self._answer(self.offer_partner(stamp, held))  # type: ignore[arg-type]
        finally:
            self.timing.record(start)

    def _answer(self, ready: list[tuple[Measurement, Any]]) -> None:
        for meas, partner in ready:
            self.publish_answer(meas, partner)
            self.answered += 1
            if self.answered == 1:  # the first answer is start-up: what follows is measured
                self.timing.open()
            self._last_stamp = meas.stamp_ns
            if self.diagnostics.on_sample(meas.stamp_ns, time.monotonic()):
                self._publish_diagnostics(meas.stamp_ns, timing=True)
        self._waiting_since = (self._waiting_since or time.monotonic()) if self.sync.pending() else None

    def _diagnostics_fallback(self) -> None:
        """No sample for :data:`DIAGNOSTICS_STALL_S` (a stopped input): report on the wall clock."""
        if self.diagnostics.on_wall(time.monotonic()):
            self._publish_diagnostics(self._last_stamp, timing=True)

    def _publish_diagnostics(self, stamp_ns: int, *, timing: bool = False) -> None:
        """Publish the status stamped ``stamp_ns``; ``timing`` (the periodic statuses): with the timing
        window since the last one (an event's status reports the event only)."""
        values = self.diagnostic_values()
        values.update(answered=str(self.answered), waiting=str(self.sync.pending()),
                      input_policy=self.guard.policy.value)
        values.update(self.guard.diagnostic_values())
        level, message = DiagnosticLevel.OK, "ok"
        if self._waiting_since is not None and time.monotonic() - self._waiting_since > WAIT_WARN_S:
            level, message = DiagnosticLevel.WARN, self.WAITING
        rejected = self.guard.rejected()
        if rejected != self._reported_rejections:
            self._reported_rejections = rejected
            level = DiagnosticLevel.WARN
            message = self.guard.summary() if message == "ok" else f"{message}; {self.guard.summary()}"
        status = DiagnosticStatus(name=self.get_name(), level=level, message=message, values=values)
        statuses = self.timing.statuses(status, periodic=timing)
        self.pub_diag.publish(ros.to_msg(Diagnostics(stamp_ns=max(stamp_ns, 0), status=statuses)))
