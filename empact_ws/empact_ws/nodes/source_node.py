"""A node that runs a :class:`~empact_msgs_py.protocols.Source` on the graph: a scenario script, or a recording
replayed by ``empact replay --rerun``. (A drive cycle runs as two nodes, ``driver`` and ``strategy``:
:mod:`empact_strategy.nodes`; this node can still run its composed :class:`DriveCycleSource`.)

At every sample where the source is due (its ``rate_hz``), the node answers the measurement with the
source's outputs, all stamped with the measurement's stamp: references, motor command, TC command and
disturbance on every due sample (a value the source did not renew is held and re-stamped), driver
signals whenever the source has produced any. Nothing bypasses the graph: the plant and the
controllers get all of it over topics, so the same scenario drives a real rig whose driver publishes
the plant's topics.

The measurement goes through an :class:`~empact_msgs_py.guard.InputGuard`: a rejected one (non-finite,
misnamed, duplicate, from another run's namespace) is counted and reported (topic, sender, count); one
that stands for a new due sample is answered from the last good measurement (or raises under
``input_policy: stop``). ``/diagnostics`` come at the first answered sample and whenever its sim time
crosses a whole second, stamped with that sample, at the first rejection of each kind, and on the wall
clock only while no sample comes for :data:`~empact_msgs_py.lockstep.DIAGNOSTICS_STALL_S`. The periodic
statuses carry the execution time of the callbacks of the due samples over the last window
(:mod:`empact_msgs_py.timing`, from the end of the first answer on), which raises the level by the ROS
parameters ``diagnostics.execution_time.warn_us`` / ``error_us`` (defaults: half and all of the source's
period).
"""

from __future__ import annotations

import dataclasses
import time
from time import perf_counter_ns

from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from empact_msgs_py import cdr, ros
from empact_msgs_py.guard import InputGuard, Policy, Verdict
from empact_msgs_py.lockstep import DIAGNOSTICS_STALL_S, DiagnosticsSchedule, is_due, period_ns
from empact_msgs_py.protocols import Source
from empact_msgs_py.timing import CallbackTiming, TimingThresholds, declare_thresholds
from empact_msgs_py.topics import DIAGNOSTICS, MEASUREMENT
from empact_msgs_py.types import DiagnosticLevel, Diagnostics, DiagnosticStatus, Measurement
from empact_plant.params import load_params
from empact_ws.errors import ScenarioError
from empact_ws.scenario import load_scenario
from empact_ws.scenario.sources import OUTPUT_TOPICS, SourceOutputs, make_source

__all__ = ["SourceNode", "main", "make_node"]


class SourceNode(Node):
    """Publishes a source's outputs in answer to the measurements at its rate."""

    def __init__(self, name: str, source: Source, context: Context | None = None, *,
                 tc_lock_initial: bool = True, control_period_ns: int = 1_000_000, namespace: str = "",
                 input_policy: str = "hold") -> None:
        super().__init__(name, context=context, namespace=namespace or None)
        if input_policy not in tuple(Policy):
            raise ScenarioError(f"{name}: input_policy {input_policy!r} must be 'hold' or 'stop'")
        self.outputs = SourceOutputs(source, tc_lock_initial=tc_lock_initial)
        self.period_ns = period_ns(source.rate_hz, control_period_ns)
        self.guard = InputGuard(name, policy=input_policy)
        self.timing = CallbackTiming(declare_thresholds(
            lambda key, default, description: ros.declare(self, key, default, description, read_only=True,
                                                          floating_range=(1.0, 1e7)),
            TimingThresholds.for_period(self.period_ns), node=name))
        self.pubs = {name: ros.create_publisher(self, topic) for name, topic in OUTPUT_TOPICS.items()}
        self.pub_diag = ros.create_publisher(self, DIAGNOSTICS)
        # Raw: a source due at 100 Hz parses the 1 kHz measurement only on the samples it answers.
        ros.create_input_subscription(self, MEASUREMENT, self._on_raw_measurement)
        self.answered = 0
        self.finished = False
        self._last_stamp = -1
        self._reported_rejections = 0
        self.diagnostics = DiagnosticsSchedule(stall_s=DIAGNOSTICS_STALL_S, start_wall_s=time.monotonic())
        self.create_timer(0.25, self._diagnostics_fallback)

    def _on_raw_measurement(self, data: bytes, sender: str = "", foreign: bool = False) -> None:
        if not foreign:  # only the due samples are parsed (and checked): the others are not this node's
            stamp = cdr.header_stamp_ns(data)
            if stamp is not None and not is_due(stamp, self.period_ns):
                return
        start = perf_counter_ns()  # timed: the callbacks of the due samples
        try:
            self._on_due_measurement(data, sender, foreign)
        finally:
            self.timing.record(start)

    def _on_due_measurement(self, data: bytes, sender: str, foreign: bool) -> None:
        parsed, stamp = ros.parse_input(Measurement, data)
        d = self.guard.check(MEASUREMENT, parsed, stamp_ns=stamp, sender=sender, foreign=foreign)
        if d.verdict is Verdict.ACCEPT:
            meas = d.message
        else:
            ros.report_rejection(self, self.guard, d, self._publish_diagnostics,
                                 stamp if stamp is not None else self._last_stamp)
            if d.verdict is not Verdict.HOLD or d.held is None:
                return
            meas = dataclasses.replace(d.held, stamp_ns=stamp)
        if not is_due(meas.stamp_ns, self.period_ns):
            return
        for name, value in self.outputs.answer(meas).items():
            self.pubs[name].publish(ros.to_cdr(value))
        self.answered += 1
        if self.answered == 1:  # the first answer is start-up: what follows is measured
            self.timing.open()
        self._last_stamp = meas.stamp_ns
        self.finished = self.outputs.source.done(meas.stamp_ns)
        if self.diagnostics.on_sample(meas.stamp_ns, time.monotonic()):
            self._publish_diagnostics(meas.stamp_ns, timing=True)

    def _diagnostics_fallback(self) -> None:
        """No sample for :data:`DIAGNOSTICS_STALL_S` (a stopped input): report on the wall clock."""
        if self.diagnostics.on_wall(time.monotonic()):
            self._publish_diagnostics(self._last_stamp, timing=True)

    def _publish_diagnostics(self, stamp_ns: int, *, timing: bool = False) -> None:
        """OK, or WARN with the rejections since the last status; values: rate, answered, rejections;
        ``timing`` (the periodic statuses): and the timing window since the last one, whose verdict raises
        the level (an event's status reports the event only)."""
        rejected = self.guard.rejected()
        fresh = rejected != self._reported_rejections
        self._reported_rejections = rejected
        level, message = (DiagnosticLevel.WARN, self.guard.summary()) if fresh else (DiagnosticLevel.OK, "ok")
        values = {"rate_hz": f"{self.outputs.source.rate_hz:g}", "answered": str(self.answered),
                  "input_policy": self.guard.policy.value, **self.guard.diagnostic_values()}
        status = DiagnosticStatus(name=self.get_name(), level=level, message=message, values=values)
        statuses = self.timing.statuses(status, periodic=timing)
        self.pub_diag.publish(ros.to_msg(Diagnostics(stamp_ns=max(stamp_ns, 0), status=statuses)))


def make_node(context: Context | None = None, *, namespace: str = "") -> SourceNode:
    """A source node built from ROS parameters ``scenario``, ``case``, ``config``, ``name`` and
    ``input_policy`` (process mode)."""
    probe = Node("_source_params", context=context, automatically_declare_parameters_from_overrides=True)
    try:
        names = ["scenario", "case", "config", "name", "input_policy"]
        get = {p.name: p.value for p in probe.get_parameters([n for n in names if probe.has_parameter(n)])
               if p.type_ != Parameter.Type.NOT_SET}
    finally:
        probe.destroy_node()
    if "scenario" not in get:
        raise ScenarioError("source node: parameter 'scenario' is required")
    scenario = load_scenario(str(get["scenario"]))
    cases = {c["name"]: c for c in scenario["cases"]}
    case = cases.get(str(get.get("case") or scenario["cases"][0]["name"]))
    if case is None:
        raise ScenarioError(f"source node: scenario {scenario['name']} has no case {get.get('case')!r}; "
                            f"cases: {sorted(cases)}")
    params = load_params(str(get.get("config") or scenario["config"]))
    source = make_source(params, case)
    tc = bool(case["initial"].get("tc_locked", True))
    return SourceNode(str(get.get("name") or "scenario"), source, context, tc_lock_initial=tc, namespace=namespace,
                      input_policy=str(get.get("input_policy") or "hold"))


def main(args: list[str] | None = None) -> None:
    """Run a scenario's source as its own process."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
