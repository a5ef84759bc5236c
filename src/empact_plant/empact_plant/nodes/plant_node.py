"""The ``plant`` node: the simulated rig (or vehicle) on the graph's topics.

Publishes ``/empact/measurement`` and ``/empact/ground_truth`` every 1 ms of sim time, takes the servo
torque commands (one topic per controller, summed per servo), the motor commands, the TC command and
disturbance injections, and reports health on ``/diagnostics``.

Modes (parameter ``mode``):

* ``lockstep`` — publish sample k, wait until every topic in ``answers`` due at k has answered with a
  message stamped t_k, step, publish k+1. If an answer does not come within ``lockstep_timeout_s`` of
  wall time the node raises :class:`~empact_msgs_py.lockstep.LockstepError` naming the silent topics.
* ``free-run`` — step on a 1 kHz wall-clock timer with the latest commands (the real-time rig mode).

Every input goes through an :class:`~empact_msgs_py.guard.InputGuard`: a non-finite or misnamed message,
a servo torque beyond the servo's ±T_max, a duplicate or out-of-step answer, a message from another
run's namespace is rejected, counted and reported (topic, sender, count) on ``/diagnostics``; the
latched value is held. In lockstep a rejected answer of this run to the current sample counts as its
answer with the held value (WARN), or ends the run under ``input_policy: stop``.

``/diagnostics``: at the first sample and whenever sim time crosses a whole second, stamped with that
sample (deterministic in lockstep), once per new kind of rejection, at a lockstep stall, and on the
wall clock only while sim time stands still. The periodic statuses carry the timing of the last window
(:mod:`empact_msgs_py.timing`): the execution time of the plant's step and, in free-run, the period of
its tick, which raise the level to WARN or ERROR by the ``diagnostics.*`` thresholds.

Parameters: ``config`` (parameter set or YAML path), ``seed``, ``mode``, ``answers`` (``topic@rate_hz``
strings), ``duration_s`` (0 = run until stopped), ``lockstep_timeout_s``, ``min_subscribers``
(measurement subscribers to wait for before the first sample), ``start_delay_s``, ``initial`` (operating
point, YAML), ``input_policy`` (``hold`` | ``stop``), ``diagnostics.execution_time.warn_us`` /
``error_us`` and ``diagnostics.period.warn_us`` / ``error_us``
(:data:`empact_msgs_py.timing.PARAMETERS`).
"""

from __future__ import annotations

import time
from time import perf_counter_ns
from typing import Any

import yaml
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from empact_msgs_py import ros
from empact_msgs_py.guard import InputGuard, Policy, Rejection, Verdict, clamping_bounds, servo_bounds
from empact_msgs_py.lockstep import DIAGNOSTICS_STALL_S, DiagnosticsSchedule, LockstepError
from empact_msgs_py.timing import CallbackTiming, TimingThresholds, declare_thresholds
from empact_msgs_py.topics import (
    DIAGNOSTICS,
    DISTURBANCE,
    GROUND_TRUTH,
    MEASUREMENT,
    RATIO_COMMAND,
    SLIP_COMMAND,
    VELOCITY_COMMAND,
)
from empact_msgs_py.types import DiagnosticLevel, Diagnostics, DiagnosticStatus
from empact_plant.model import OperatingPoint, Plant, PlantCommand
from empact_plant.params import load_params
from empact_plant.runner import INPUT_TOPICS, PlantRunner

__all__ = ["PlantNode", "main", "parse_answers"]


def parse_answers(items: list[str]) -> dict[str, float]:
    """``["/empact/motor_command@100", ...]`` → ``{"/empact/motor_command": 100.0, ...}``."""
    out: dict[str, float] = {}
    for item in items:
        if not item:
            continue
        topic, sep, rate = item.partition("@")
        if not sep:
            raise ValueError(f"answer {item!r} must be 'topic@rate_hz'")
        try:
            out[topic] = float(rate)
        except ValueError:
            raise ValueError(f"answer {item!r}: rate {rate!r} is not a number") from None
    return out


class PlantNode(Node):
    """ROS wrapper of :class:`empact_plant.runner.PlantRunner` over the plant core."""

    def __init__(self, context: Context | None = None, *, plant: Any = None, namespace: str = "",
                 **overrides: Any) -> None:
        super().__init__("plant", context=context, namespace=namespace or None,
                         parameter_overrides=[_param(k, v) for k, v in overrides.items()])
        config = ros.declare(self, "config", "rig-p2", "plant parameter set name or YAML file", read_only=True)
        seed = ros.declare(self, "seed", 0, "seed of the sensor-noise generator", read_only=True)
        self.mode = ros.declare(self, "mode", "lockstep", "lockstep | free-run", read_only=True)
        if self.mode not in ("lockstep", "free-run"):
            raise ValueError(f"parameter mode = {self.mode!r}: must be 'lockstep' or 'free-run'")
        answers = parse_answers(list(ros.declare(
            self, "answers", [""], "topics the plant waits for in lockstep, as 'topic@rate_hz'", read_only=True)))
        duration = float(ros.declare(self, "duration_s", 0.0, "sim time to run [s]; 0 = until stopped",
                                     floating_range=(0.0, 1e6)))
        self.timeout_s = float(ros.declare(self, "lockstep_timeout_s", 10.0,
                                           "wall time an answer may take before the run fails [s]",
                                           floating_range=(0.01, 3600.0)))
        self.min_subscribers = int(ros.declare(self, "min_subscribers", 1,
                                               "measurement subscribers to wait for before the first sample"))
        self.start_delay_s = float(ros.declare(self, "start_delay_s", 0.0,
                                               "wall time to let discovery settle once the graph is complete [s]",
                                               floating_range=(0.0, 60.0)))
        self._ready_since: float | None = None
        initial_text = ros.declare(self, "initial", "{r_g: 1.0, omega_p: 200.0, T_ms: 0.2, T_load: 0.0}",
                                   "initial operating point, a YAML mapping of OperatingPoint fields "
                                   "(r_g, omega_p, T_ms, T_load, tc_locked, nu)", read_only=True)
        initial = yaml.safe_load(initial_text)
        if not isinstance(initial, dict):
            raise ValueError(f"parameter initial = {initial_text!r}: must be a YAML mapping")
        policy = ros.declare(self, "input_policy", "hold",
                             "a rejected lockstep answer: 'hold' (the last good value answers) or 'stop' (the run "
                             "ends); free-run always holds", read_only=True)
        thresholds = declare_thresholds(
            lambda name, default, description: ros.declare(self, name, default, description, read_only=True,
                                                           floating_range=(1.0, 1e7)),
            TimingThresholds(), period=True, node=self.get_name())
        self.params = load_params(config)
        if policy not in tuple(Policy):
            raise ValueError(f"parameter input_policy = {policy!r}: must be 'hold' or 'stop'")
        servo_p, servo_s = servo_bounds(self.params.servo_p.T_max), servo_bounds(self.params.servo_s.T_max)
        self.guard = InputGuard("plant", policy=policy if self.mode == "lockstep" else Policy.HOLD, bounds={
            RATIO_COMMAND: servo_p, VELOCITY_COMMAND: servo_s,
            SLIP_COMMAND: clamping_bounds(self.params.servo_s.T_max),
            DISTURBANCE: {"p1": servo_p["T"], "p2": servo_s["T"]}})
        if plant is None:
            plant = Plant(self.params, seed=int(seed))
            plant.settle(OperatingPoint(**initial))
        self.runner = PlantRunner(plant, PlantCommand, answers if self.mode == "lockstep" else {},
                                  duration_s=duration or None, tc_lock_initial=bool(initial.get("tc_locked", True)))
        self.timing = CallbackTiming(thresholds, period_ns=round(self.runner.plant.dt * 1e9)
                                     if self.mode == "free-run" else None)
        """The step's execution time and, in free-run, the tick's period: opened after the first step (it
        loads the plant core's compiled kernels)."""
        # free-run: the wall-clock ticks begin once every answering node has sent its first command (a
        # missing input counts as zero torque: stepping before the controllers answered unclamped the belt,
        # 35-76 % slip at the start of `empact run --realtime --processes`, whose nodes answer their first
        # sample only after loading their compiled kernels)
        self._first_inputs = tuple(answers) if self.mode == "free-run" else ()
        self.pub_meas = ros.create_publisher(self, MEASUREMENT)
        self.pub_truth = ros.create_publisher(self, GROUND_TRUTH)
        self.pub_diag = ros.create_publisher(self, DIAGNOSTICS)
        for topic, cls in INPUT_TOPICS.items():
            ros.create_input_subscription(self, topic, self._make_callback(topic, cls))
        self.started = False
        self.samples_skipped = 0
        """Free-run: 1 ms periods of wall time in which the plant could not step (a late timer), so its sim
        time fell behind the wall clock by as many samples."""
        self._last_tick: float | None = None
        self.finished = False
        self.error: LockstepError | None = None
        self._last_progress = time.monotonic()
        self._held: Rejection | None = None
        self._reported_rejections = 0
        self.diagnostics = DiagnosticsSchedule(
            stall_s=self.timeout_s if self.mode == "lockstep" else DIAGNOSTICS_STALL_S, start_wall_s=time.monotonic())
        self.create_timer(0.05, self._supervise)
        self.create_timer(0.25, self._diagnostics_fallback)
        if self.mode == "free-run":
            self.create_timer(self.runner.plant.dt, self._free_run_tick)

    def _make_callback(self, topic: str, cls: type) -> Any:
        lockstep = self.mode == "lockstep"
        check, runner, accept = self.guard.check, self.runner, Verdict.ACCEPT

        def callback(data: bytes, sender: str, foreign: bool) -> None:
            if self.finished:
                return  # the run is over: late answers (or a controller's safe command) change nothing
            parsed, stamp = ros.parse_input(cls, data)
            decision = check(topic, parsed, stamp_ns=stamp, sender=sender, foreign=foreign,
                             expected_ns=runner.expected_ns(topic, lockstep=lockstep))
            if decision.verdict is accept:
                complete = runner.offer(topic, decision.message, lockstep=lockstep)
            else:
                complete = self._rejected(topic, decision, lockstep)
            if complete and self.started:
                start = perf_counter_ns()
                self._step()
                self.timing.record(start)

        return callback

    def _rejected(self, topic: str, decision: Any, lockstep: bool) -> bool:
        """Count and report a rejected input; hold (a lockstep answer: the last good value answers) or stop."""
        rejection = decision.rejection
        if decision.verdict is Verdict.STOP:
            self.error = self.guard.error(decision)
            self.get_logger().error(str(self.error))
            self._publish_diagnostics(rejection.stamp_ns)
            raise self.error
        complete = False
        if decision.verdict is Verdict.HOLD:
            self._held = rejection
            complete = self.runner.hold(topic, rejection.stamp_ns, lockstep=lockstep)
        new = self.guard.take_new()
        if new:
            for r in new:
                self.get_logger().warning(f"rejected input {r}; holding the last good value")
            self._publish_diagnostics(rejection.stamp_ns if rejection.stamp_ns is not None else self.runner.plant.t_ns)
        return complete

    def _publish(self, meas: Any, truth: Any) -> None:
        self.pub_meas.publish(ros.to_cdr(meas))  # serialized here: no JointState for rclpy to convert
        self.pub_truth.publish(ros.to_cdr(truth))
        self._last_progress = time.monotonic()
        if self.runner.samples_published == 2:  # the first step is over: what follows is measured
            self.timing.open()
        if self.diagnostics.on_sample(meas.stamp_ns, self._last_progress):
            self._publish_diagnostics(meas.stamp_ns, timing=True)

    def _diagnostics_fallback(self) -> None:
        """Sim time stands still (a stopped input in free-run, a stalled lockstep run): report on the wall clock."""
        if not self.finished and self.diagnostics.on_wall(time.monotonic()):
            self._publish_diagnostics(self.diagnostics.stamp_ns, timing=True)

    def _step(self) -> None:
        if self.finished:
            return
        meas, truth = self.runner.advance()
        if self.runner.finished():  # the sample at t_end is not published: N ms of sim time = N samples
            self.finished = True
            return
        self._publish(meas, truth)

    def _free_run_tick(self) -> None:
        if self.started and not self.finished:
            start = perf_counter_ns()
            if self._first_inputs:
                if not self.runner.inputs.has(self._first_inputs):
                    return
                self._first_inputs = ()
            now = time.monotonic()
            if self._last_tick is not None:
                self.samples_skipped += max(0, round((now - self._last_tick) / self.runner.plant.dt) - 1)
            self._last_tick = now
            self._step()
            self.timing.record_tick(start)

    def _supervise(self) -> None:
        if not self.started:
            if not self._graph_ready():
                self._ready_since = None
                if time.monotonic() - self._last_progress > self.timeout_s:
                    self.error = LockstepError(f"graph incomplete after {self.timeout_s:g} s: {self._graph_missing()}")
                    self.get_logger().error(str(self.error))
                    raise self.error
                return
            now = time.monotonic()
            if self._ready_since is None:
                self._ready_since = now
            if now - self._ready_since >= self.start_delay_s:
                self.started = True
                self._publish(*self.runner.first())
            return
        if self.mode == "lockstep" and not self.finished and not self.runner.barrier.ready():
            waited = time.monotonic() - self._last_progress
            if waited > self.timeout_s:
                missing = self.runner.barrier.missing()
                self.error = LockstepError(
                    f"lockstep stalled at t = {self.runner.barrier.stamp_ns * 1e-9:.3f} s: no answer from "
                    f"{', '.join(missing)} within {self.timeout_s:g} s")
                self.get_logger().error(str(self.error))
                self._publish_diagnostics(self.runner.barrier.stamp_ns)
                raise self.error

    def _graph_ready(self) -> bool:
        """Every expected subscriber of the samples and every answering publisher is in the graph."""
        return not self._graph_missing()

    def _graph_missing(self) -> str:
        """What the graph still lacks before the first sample ('' when complete)."""
        missing = []
        subscribers = self.pub_meas.get_subscription_count()
        if subscribers < self.min_subscribers:
            missing.append(f"{subscribers} of {self.min_subscribers} subscribers on /empact/measurement")
        missing += [f"no publisher on {t}" for t in sorted(self.runner.barrier.topics) if self.count_publishers(t) < 1]
        return "; ".join(missing)

    def _publish_diagnostics(self, stamp_ns: int | None = None, *, timing: bool = False) -> None:
        """The plant's status stamped ``stamp_ns`` (default: the plant's time): ERROR after a failure; WARN
        while commands are saturated or non-finite or inputs have been rejected since the last status.
        ``timing`` (the periodic statuses): with the timing window since the last one, whose verdict
        raises the level (an event's status reports the event only)."""
        counters = dict(getattr(self.runner.plant, "counters", {}) or {})
        rejected = self.guard.rejected()
        fresh = rejected != self._reported_rejections
        self._reported_rejections = rejected
        level = DiagnosticLevel.ERROR if self.error else (
            DiagnosticLevel.WARN if any(counters.values()) or fresh else DiagnosticLevel.OK)
        if self.error:
            message = str(self.error)
        elif fresh:
            held = f"; held for a lockstep answer: {self._held}" if self._held is not None else ""
            message = self.guard.summary() + held
        else:
            message = "commands saturated or non-finite" if level else "ok"
        self._held = None
        values = {"mode": self.mode, "t_s": f"{self.runner.plant.t_ns * 1e-9:.3f}",
                  "samples": str(self.runner.samples_published), "input_policy": self.guard.policy.value}
        if self.mode == "free-run":
            values["samples_skipped"] = str(self.samples_skipped)
        values.update({k: str(v) for k, v in counters.items()})
        values.update(self.guard.diagnostic_values())
        status = DiagnosticStatus(name=self.get_name(), level=level, message=message, values=values)
        statuses = self.timing.statuses(status, periodic=timing)
        stamp = self.runner.plant.t_ns if stamp_ns is None else stamp_ns
        self.pub_diag.publish(ros.to_msg(Diagnostics(stamp_ns=stamp, status=statuses)))


def _param(name: str, value: Any) -> Any:
    return Parameter(name, value=value)


def main(args: list[str] | None = None) -> None:
    """Run the plant node (``ros2 run empact_plant plant`` or ``python -m empact_plant.nodes.plant_node``)."""
    ros.run_node(PlantNode, args)


if __name__ == "__main__":
    main()
