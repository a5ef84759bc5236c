"""A controller node: answers every measurement with its torque command, stamped like it.

Shared by ``ratio_controller`` (K1), ``velocity_controller`` (K2) and ``slip_controller`` (K3). The
node pairs each measurement with the references of its sample (:class:`SampleSynchronizer`: when the
strategy is due at a sample, the measurement waits for that sample's references), calls the core's
``set_reference`` / ``update`` and publishes. Before the first references arrive and while the
watchdog is tripped the core's ``safe`` torque goes out instead — always as the answer to a
measurement: the node publishes exactly one command per measurement, stamped with it, and nothing
else, so a lockstep consumer (the plant's :class:`~empact_msgs_py.lockstep.AnswerBarrier`, which
refuses a second answer to a sample or an answer to another sample) never sees an extra command.

Watchdog: the core's :class:`~empact_control.watchdog.Watchdog` with ``watchdog_periods`` and
``watchdog_recover`` of the controller's parameters, as in the batch runner
(:class:`~empact_control.component.ComponentController`). It looks at the stamps of the measurements
that arrive (a gap of more than ``watchdog_periods`` samples trips it) and, because a stopped input
brings no new stamps, at the wall time since the last one: after ``stale_after_s`` without a
measurement (and at least ``watchdog_periods`` · ``dt``) the input counts as stopped. A tripped node
says so on /diagnostics (WARN) and answers the next ``watchdog_recover`` measurements with the safe
torque, then resumes bumplessly.

Inputs: every message goes through an :class:`~empact_msgs_py.guard.InputGuard`. A non-finite or
misnamed message, K3's command beyond the secondary servo's ±T_max, a duplicate (a sample already taken),
or a message from another run's namespace is rejected, counted and reported (topic, sender, count). A
rejected measurement of a new sample is answered with the last good one held (the watchdog sees no fresh
measurement, so the safe torque follows after ``watchdog_periods``), rejected references of a new sample
are replaced by the last good ones, a rejected K3 command leaves K2's clamping command as it was; under
``input_policy: stop`` the node raises instead (one line: topic, sender, what was wrong).

/diagnostics: at the first sample and whenever the sim time of the answered samples crosses a whole
second, stamped with that sample (deterministic in lockstep); when the watchdog trips and at the first
rejection of each kind, stamped with the sample concerned; on the wall clock only while no sample comes
for ``stale_after_s`` (a stopped input). Level OK, or WARN in a safe state or after rejected inputs; the
message is the mode — ``on``, ``saturated``, K3's switching reason, ``safe: <why>`` — and the values
carry the mode, the controller's gains (configured and scheduled), the core's snapshot, the watchdog's
counters and the rejections. The periodic statuses also carry the execution time of the node's input
callbacks over the last window (:mod:`empact_msgs_py.timing`; measured from the end of the first answer,
which loads the compiled kernels), which raises the level to WARN or ERROR by the
``diagnostics.execution_time.*`` thresholds. The node has no period of its own: it answers the plant's
samples, so its periodicity is the plant's.

Parameters: every field of :class:`~empact_control.config.ControllerConfig` (read-only), and
``config`` (plant parameter set), ``controller_params`` (YAML of ControllerConfig keys under the node's
own parameters, or empty), ``references_rate_hz``, ``stale_after_s``, ``preset_T``
(:mod:`empact_control.nodes.parameters`), ``input_policy`` (``hold`` | ``stop``),
``diagnostics.execution_time.warn_us`` / ``error_us`` (:data:`empact_msgs_py.timing.PARAMETERS`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from time import perf_counter_ns
from typing import Any, TypeVar

from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from empact_control.config import ControllerConfig
from empact_control.errors import ConfigError
from empact_control.nodes import parameters
from empact_control.watchdog import Watchdog, diagnostic_text, part_status
from empact_msgs_py import ros
from empact_msgs_py.guard import Decision, InputGuard, Policy, Verdict, clamping_bounds
from empact_msgs_py.lockstep import DiagnosticsSchedule, SampleSynchronizer, period_ns
from empact_msgs_py.timing import PARAMETERS, CallbackTiming, TimingThresholds
from empact_msgs_py.topics import DIAGNOSTICS, MEASUREMENT, REFERENCES, SLIP_COMMAND
from empact_msgs_py.types import (
    DiagnosticLevel,
    Diagnostics,
    DiagnosticStatus,
    Measurement,
    References,
    SecondaryServoCommand,
)
from empact_plant.params import load_params

__all__ = ["WATCH_PERIOD_S", "ControllerNode", "Gains"]

_M = TypeVar("_M")

_TIMING = (PARAMETERS["execution_warn_us"][0], PARAMETERS["execution_error_us"][0])
"""The timing thresholds a controller node declares (it has no periodic callback of its own)."""

Gains = Callable[[Any, ControllerConfig], Mapping[str, Any]]
"""``gains(core, cfg)``: a node's gains for /diagnostics (configured, and scheduled where they are)."""

WATCH_PERIOD_S = 0.05
"""How often the node checks the wall time since the last measurement [s]."""

_STALE_AFTER_S = (
    "wall time without a new measurement after which the input counts as stopped [s]: the watchdog trips "
    "(WARN on /diagnostics) and measurements are answered with the safe torque until watchdog_recover "
    "fresh ones in a row have come. "
    "The stamps of the measurements that do arrive are checked against watchdog_periods samples; wall time "
    "is used here because a stopped input brings no new stamps. The timeout is max(stale_after_s, "
    "watchdog_periods * dt), checked every 50 ms. In lockstep a sample can take far longer than dt of wall "
    "time: make it longer than the slowest sample (the graph uses 2 x the plant's lockstep_timeout_s); in "
    "free-run longer than the transport's latency spikes (the graph uses 0.1 s: 5 ms tripped on DDS latency "
    "between processes)")


def _parse(cls: type[_M], msg: Any) -> _M:
    """The typed message from a raw subscription's bytes (or from a carrier message, as tests pass)."""
    if isinstance(msg, (bytes, bytearray, memoryview)):
        return ros.from_cdr(cls, bytes(msg))  # type: ignore[type-var, no-any-return]
    return ros.from_msg(cls, msg)  # type: ignore[type-var, no-any-return]


def _held_stamp(decision: Decision) -> int:
    """The stamp of the sample a ``HOLD`` decision stands for (always readable: the guard holds no other)."""
    assert decision.rejection is not None
    assert decision.rejection.stamp_ns is not None
    return decision.rejection.stamp_ns


class ControllerNode(Node):
    """Generic K-node: ``make(params, cfg)`` builds the core controller object, ``gains(core, cfg)`` names
    its gains for /diagnostics."""

    def __init__(self, name: str, out_topic: str, out_cls: type, make: Callable[[Any, ControllerConfig], Any],
                 context: Context | None = None, *, gains: Gains | None = None, previous_slip_command: bool = False,
                 namespace: str = "", **overrides: Any) -> None:
        super().__init__(name, context=context, namespace=namespace or None,
                         parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        try:
            self._setup(out_topic, out_cls, make, gains, previous_slip_command)
        except BaseException:
            self.destroy_node()  # a node that failed to start leaves nothing in the graph
            raise

    def _setup(self, out_topic: str, out_cls: type, make: Callable[[Any, ControllerConfig], Any],
               gains: Gains | None, previous_slip_command: bool) -> None:
        parameters.check_overrides(self, (*parameters.NODE_PARAMETERS, "input_policy", *_TIMING,
                                          *parameters.field_kinds()))
        config = parameters.declare(self, "config", "rig-p2", str, "plant parameter set name or YAML file")
        cfg_file = parameters.declare(
            self, "controller_params", "", str,
            "YAML file of ControllerConfig keys (a flat mapping or a ROS params file) over the defaults; the "
            "node's own parameters of the same names override it ('' = none)")
        rate = parameters.declare(self, "references_rate_hz", 100.0, float, "rate of /empact/references [Hz]",
                                  floating_range=(1e-3, 1e6))
        self.stale_after_s: float = parameters.declare(self, "stale_after_s", 2.0, float, _STALE_AFTER_S,
                                                       read_only=False, floating_range=(0.001, 3600.0))
        preset = parameters.declare(self, "preset_T", 0.0, float,
                                    "torque the controller starts from (the settled plant's holding torque) "
                                    "[N·m]; 0 = none")
        policy = parameters.declare(self, "input_policy", "hold", str,
                                    "a rejected input of a new sample: 'hold' (the last good value is used) or "
                                    "'stop' (the node raises, ending a lockstep run)")
        if policy not in tuple(Policy):
            raise ConfigError(f"{self.get_name()}.input_policy", policy, "must be 'hold' or 'stop'")
        self.params = load_params(config)
        self.cfg = parameters.controller_config(self, cfg_file)
        self.core = make(self.params, self.cfg)
        self.gains: Gains = gains if gains is not None else (lambda core, cfg: {})
        if preset:
            self.core.preset(preset)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self.out_cls = out_cls
        self.period_ns = round(self.cfg.dt * 1e9)
        self.timing = CallbackTiming(self._timing_thresholds())
        """Execution time of the input callbacks: opened after the first answer (it loads the kernels)."""
        self.sync: SampleSynchronizer[Measurement, References | None] = SampleSynchronizer(
            period_ns(rate, self.period_ns))
        self.guard = InputGuard(self.get_name(), policy=policy, bounds={
            SLIP_COMMAND: clamping_bounds(self.params.servo_s.T_max)})
        self._held: set[int] = set()
        """Stamps of the measurements answered from a held value (no fresh measurement for the watchdog)."""
        self.watchdog = Watchdog(period_ns=self.period_ns, max_periods=self.cfg.watchdog_periods,
                                 recover=self.cfg.watchdog_recover)
        self.pub = ros.create_publisher(self, out_topic)
        self.pub_diag = ros.create_publisher(self, DIAGNOSTICS)
        # Raw subscriptions: the node parses the CDR itself (ros.from_cdr, same checks as from_msg) instead of
        # having rclpy build a JointState first — a third of the per-tick cost of the graph (SPEC §10).
        ros.create_input_subscription(self, MEASUREMENT, self._on_measurement)
        ros.create_input_subscription(self, REFERENCES, self._on_references)
        # K2 feeds the slip controller's previous command forward (VelocityController.set_clamping_command);
        # the measurement of sample k waits for K3's answer to sample k-1, exactly as in the batch runner.
        self._k3: dict[int, float | None] | None = None
        self._queue: list[tuple[Measurement, References | None]] = []
        self._first_stamp: int | None = None
        if previous_slip_command:
            self._k3 = {}
            ros.create_input_subscription(self, SLIP_COMMAND, self._on_slip_command)
        self.answered = 0
        self.safe_reason = ""
        """Why the node answers with the safe torque when the watchdog does not ('' = it does not)."""
        self._last_wall = time.monotonic()
        self._last_stamp = -1
        self._trips = 0
        self._tripped = False
        self._reported_rejections = 0
        self.diagnostics = DiagnosticsSchedule(stall_s=self.stale_after_s, start_wall_s=self._last_wall)
        self.create_timer(WATCH_PERIOD_S, self._watch)

    def _timing_thresholds(self) -> TimingThresholds:
        """The ``diagnostics.execution_time.*`` parameters (defaults for the node's sample period)."""
        defaults = TimingThresholds.for_period(self.period_ns)
        given = {attr: parameters.declare(self, PARAMETERS[attr][0], getattr(defaults, attr), float,
                                          PARAMETERS[attr][1], floating_range=(1.0, 1e7))
                 for attr in ("execution_warn_us", "execution_error_us")}
        warn, error = given["execution_warn_us"], given["execution_error_us"]
        if warn > error:  # the range of each is checked by its declaration
            raise ConfigError(f"{self.get_name()}.{PARAMETERS['execution_warn_us'][0]}", warn,
                              f"above {PARAMETERS['execution_error_us'][0]} = {error:g} µs")
        return dataclasses.replace(defaults, **given)

    def _on_parameters_set(self, changed: list[Any]) -> None:
        for p in changed:
            if p.name == "stale_after_s":  # the only writable one (range-checked by its descriptor)
                self.stale_after_s = self.diagnostics.stall_s = float(p.value)

    def _check(self, topic: str, cls: type[_M], msg: Any, sender: str, foreign: bool) -> Decision:
        """The guard's verdict on one input (a ``STOP`` raises); a new kind of rejection is reported."""
        if isinstance(msg, (bytes, bytearray, memoryview)):
            parsed, stamp = ros.parse_input(cls, bytes(msg))  # type: ignore[type-var]
        else:  # a carrier message, as tests pass
            parsed = _parse(cls, msg)
            stamp = parsed.stamp_ns  # type: ignore[attr-defined]
        decision = self.guard.check(topic, parsed, stamp_ns=stamp, sender=sender, foreign=foreign)
        if decision.verdict is not Verdict.ACCEPT:
            ros.report_rejection(self, self.guard, decision, self._publish_diagnostics, self._last_stamp)
        return decision

    def _on_measurement(self, msg: Any, sender: str = "", foreign: bool = False) -> None:
        start = perf_counter_ns()
        try:
            d = self._check(MEASUREMENT, Measurement, msg, sender, foreign)
            self._last_wall = time.monotonic()
            if d.verdict is Verdict.ACCEPT:
                meas = d.message
            elif d.verdict is Verdict.HOLD and d.held is not None:
                stamp = _held_stamp(d)
                meas = dataclasses.replace(d.held, stamp_ns=stamp)
                self._held.add(stamp)
            else:
                return
            self._answer(self.sync.offer_measurement(meas.stamp_ns, meas))
        finally:
            self.timing.record(start)

    def _on_references(self, msg: Any, sender: str = "", foreign: bool = False) -> None:
        start = perf_counter_ns()
        try:
            d = self._check(REFERENCES, References, msg, sender, foreign)
            if d.verdict is Verdict.ACCEPT:
                self._answer(self.sync.offer_references(d.message.stamp_ns, d.message))
            elif d.verdict is Verdict.HOLD:  # the last good references (none yet: the safe torque) stand for it
                stamp = _held_stamp(d)
                held = dataclasses.replace(d.held, stamp_ns=stamp) if d.held is not None else None
                self._answer(self.sync.offer_references(stamp, held))  # type: ignore[arg-type]
        finally:
            self.timing.record(start)

    def _on_slip_command(self, msg: Any, sender: str = "", foreign: bool = False) -> None:
        assert self._k3 is not None
        start = perf_counter_ns()
        try:
            d = self._check(SLIP_COMMAND, SecondaryServoCommand, msg, sender, foreign)
            if d.verdict is Verdict.ACCEPT:
                self._k3[d.message.stamp_ns] = d.message.T
            elif d.verdict is Verdict.HOLD:  # K2's clamping command stays as it was
                self._k3[_held_stamp(d)] = None
            else:
                return
            self._answer([])
        finally:
            self.timing.record(start)

    def _answer(self, ready: list[tuple[Measurement, References | None]]) -> None:
        self._queue.extend(ready)
        while self._queue:
            meas, refs = self._queue[0]
            if self._first_stamp is None:
                self._first_stamp = meas.stamp_ns
            if self._k3 is not None and meas.stamp_ns != self._first_stamp:
                previous = meas.stamp_ns - self.period_ns
                if previous not in self._k3:
                    return  # K3's answer to the previous sample is still on its way
                clamping = self._k3.pop(previous)
                if clamping is not None:
                    self.core.set_clamping_command(clamping)
            self._queue.pop(0)
            t = meas.stamp_s
            if self._held and meas.stamp_ns in self._held:  # no fresh measurement: the watchdog's clock runs on
                self._held.discard(meas.stamp_ns)
                healthy = self.watchdog.check(meas.stamp_ns)
            else:
                healthy = self.watchdog.observe(meas.stamp_ns)  # answered at its own stamp, as in lockstep
            self._report_watchdog(meas.stamp_ns)
            if not healthy:
                torque = self.core.safe(t)
            elif refs is None:
                torque = self.core.safe(t)
                self.safe_reason = "no references yet"
            else:
                self.core.set_reference(refs)
                torque = self.core.update(t, meas)
                self.safe_reason = ""
            self._last_stamp = meas.stamp_ns
            self.pub.publish(ros.to_cdr(self.out_cls(stamp_ns=meas.stamp_ns, T=torque)))
            # the wall-clock watchdog counts from the end of an answer too: a slow answer of the node's own
            # (the first loads the compiled kernels, ~0.7 s, from whichever callback pairs the sample) leaves
            # measurements queued behind it, which is not a stopped input
            self._last_wall = time.monotonic()
            self.answered += 1
            if self.answered == 1:  # the first answer is start-up: what follows is measured
                self.timing.open()
            if self.diagnostics.on_sample(meas.stamp_ns, self._last_wall):
                self._publish_diagnostics(meas.stamp_ns, timing=True)

    def _watch(self) -> None:
        """No measurement for ``stale_after_s`` of wall time: trip the watchdog (nothing is published)."""
        if self.diagnostics.on_wall(time.monotonic()):  # sim time stands still: report on the wall clock
            self._publish_diagnostics(self._last_stamp, timing=True)
        last = self.watchdog.last_stamp_ns
        # armed from the second sample on: between the first two the plant waits for every node's first
        # answer (free-run) or the slowest answer (lockstep), which is start-up, not a stopped input
        if last is None or self.watchdog.tripped or self.answered < 2:
            return
        waited = time.monotonic() - self._last_wall
        if waited < self.stale_after_s:
            return
        # the node's clock while nothing arrives: the last stamp plus the wall time since it came
        if not self.watchdog.check(last + round(waited * 1e9)):
            self.watchdog.reason = (f"stale measurement: none for {waited:.3g} s of wall time "
                                    f"(stale_after_s {self.stale_after_s:g} s)")
            self._report_watchdog(self._last_stamp)

    def _report_watchdog(self, stamp_ns: int) -> None:
        """Log a trip (and publish /diagnostics stamped with the sample concerned) and the recovery, once each."""
        wd = self.watchdog
        if wd.trips != self._trips:
            self._trips = wd.trips
            self.get_logger().warning(f"{wd.reason}; answering with the safe torque until {wd.recover} fresh "
                                      "measurements in a row have come")
            self._publish_diagnostics(stamp_ns)
        elif self._tripped and not wd.tripped:
            self.get_logger().info(f"{wd.recover} fresh measurements in a row: safe state left")
        self._tripped = wd.tripped

    def mode(self, snap: Mapping[str, Any] | None = None) -> tuple[DiagnosticLevel, str]:
        """Level and mode: ``safe: <why>`` (WARN), ``on``, ``saturated`` or K3's switching reason (OK)."""
        snap = self.core.snapshot() if snap is None else snap
        if self.safe_reason and not self.watchdog.tripped:
            return DiagnosticLevel.WARN, f"safe: {self.safe_reason}"
        level, mode = part_status(snap, self.watchdog)
        if level == DiagnosticLevel.OK and not self.answered:
            return DiagnosticLevel.OK, "waiting for the first measurement"
        return level, mode

    def diagnostic_status(self, *, fresh_rejections: bool = False) -> DiagnosticStatus:
        """The node's /diagnostics status: mode as the message; mode, gains, state, watchdog and rejections
        as values. ``fresh_rejections``: inputs were rejected since the last status (WARN, and the message
        names them after the mode)."""
        snap = dict(self.core.snapshot())
        level, mode = self.mode(snap)
        message = mode
        if fresh_rejections:
            level, message = max(level, DiagnosticLevel.WARN), f"{mode}; {self.guard.summary()}"
        values = {"mode": mode}
        values.update({k: diagnostic_text(v) for k, v in self.gains(self.core, self.cfg).items()})
        if "mode" in snap:
            values["switching"] = str(snap.pop("mode"))
        values.update({k: diagnostic_text(v) for k, v in snap.items()})
        wd = self.watchdog
        values.update(answered=str(self.answered), watchdog_trips=str(wd.trips),
                      watchdog_periods=str(wd.max_periods), watchdog_recover=str(wd.recover),
                      stale_after_s=diagnostic_text(self.stale_after_s), input_policy=self.guard.policy.value)
        values.update(self.guard.diagnostic_values())
        return DiagnosticStatus(name=self.get_name(), level=level, message=message, values=values)

    def _publish_diagnostics(self, stamp_ns: int, *, timing: bool = False) -> None:
        """Publish the status stamped ``stamp_ns``; ``timing`` (the periodic statuses): with the timing
        window since the last one (an event's status reports the event only)."""
        rejected = self.guard.rejected()
        status = self.diagnostic_status(fresh_rejections=rejected != self._reported_rejections)
        self._reported_rejections = rejected
        statuses = self.timing.statuses(status, periodic=timing)
        self.pub_diag.publish(ros.to_msg(Diagnostics(stamp_ns=max(stamp_ns, 0), status=statuses)))
