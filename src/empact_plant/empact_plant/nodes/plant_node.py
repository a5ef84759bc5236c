"""The ``plant`` node: the simulated rig (or vehicle) on the graph's topics.

Publishes ``/empact/measurement`` and ``/empact/ground_truth`` every 1 ms of sim time, takes the servo
torque commands (one topic per controller, summed per servo), the motor commands, the TC command and
disturbance injections, and reports health on ``/diagnostics``.

Modes (parameter ``mode``):

* ``lockstep`` — publish sample k, wait until every topic in ``answers`` due at k has answered with a
  message stamped t_k, step, publish k+1. If an answer does not come within ``lockstep_timeout_s`` of
  wall time the node raises :class:`~empact_msgs_py.lockstep.LockstepError` naming the silent topics.
* ``free-run`` — step on a 1 kHz wall-clock timer with the latest commands (the real-time rig mode).

Parameters: ``config`` (parameter set or YAML path), ``seed``, ``mode``, ``answers`` (``topic@rate_hz``
strings), ``duration_s`` (0 = run until stopped), ``lockstep_timeout_s``, ``min_subscribers``
(measurement subscribers to wait for before the first sample), ``start_delay_s``, ``initial`` (operating point, YAML).
"""

from __future__ import annotations

import time
from typing import Any

import yaml
from rclpy.context import Context
from rclpy.node import Node

from empact_msgs_py import ros
from empact_msgs_py.lockstep import LockstepError
from empact_msgs_py.types import DiagnosticLevel, Diagnostics, DiagnosticStatus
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

    def __init__(self, context: Context | None = None, *, plant: Any = None, **overrides: Any) -> None:
        super().__init__("plant", context=context,
                         parameter_overrides=[_param(k, v) for k, v in overrides.items()])
        from empact_plant.model import OperatingPoint, Plant, PlantCommand
        from empact_plant.params import load_params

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
        self.params = load_params(config)
        if plant is None:
            plant = Plant(self.params, seed=int(seed))
            plant.settle(OperatingPoint(**initial))
        self.runner = PlantRunner(plant, PlantCommand, answers if self.mode == "lockstep" else {},
                                  duration_s=duration or None, tc_lock_initial=bool(initial.get("tc_locked", True)))
        # free-run: the wall-clock ticks begin once every answering node has sent its first command (a
        # missing input counts as zero torque: stepping before the controllers answered unclamped the belt,
        # 35-76 % slip at the start of `empact run --realtime --processes`, whose nodes answer their first
        # sample only after loading their compiled kernels)
        self._first_inputs = tuple(answers) if self.mode == "free-run" else ()
        self.pub_meas = ros.create_publisher(self, "/empact/measurement")
        self.pub_truth = ros.create_publisher(self, "/empact/ground_truth")
        self.pub_diag = ros.create_publisher(self, "/diagnostics")
        for topic, cls in INPUT_TOPICS.items():
            ros.create_subscription(self, topic, self._make_callback(topic, cls), raw=True)
        self.started = False
        self.finished = False
        self.error: LockstepError | None = None
        self._last_progress = time.monotonic()
        self.create_timer(0.05, self._supervise)
        self.create_timer(1.0, self._publish_diagnostics)
        if self.mode == "free-run":
            self.create_timer(self.runner.plant.dt, self._free_run_tick)

    def _make_callback(self, topic: str, cls: type) -> Any:
        def callback(msg: Any) -> None:
            if self.finished:
                return  # the run is over: late answers (or a controller's safe command) change nothing
            typed: Any = ros.from_cdr(cls, msg)
            if self.runner.offer(topic, typed, lockstep=self.mode == "lockstep") and self.started:
                self._step()

        return callback

    def _publish(self, meas: Any, truth: Any) -> None:
        self.pub_meas.publish(ros.to_cdr(meas))  # serialized here: no JointState for rclpy to convert
        self.pub_truth.publish(ros.to_cdr(truth))
        self._last_progress = time.monotonic()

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
            if self._first_inputs:
                if not self.runner.inputs.has(self._first_inputs):
                    return
                self._first_inputs = ()
            self._step()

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
                self._publish_diagnostics()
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

    def _publish_diagnostics(self) -> None:
        counters = dict(getattr(self.runner.plant, "counters", {}) or {})
        level = DiagnosticLevel.ERROR if self.error else (
            DiagnosticLevel.WARN if any(counters.values()) else DiagnosticLevel.OK)
        message = str(self.error) if self.error else ("commands rejected or saturated" if level else "ok")
        values = {"mode": self.mode, "t_s": f"{self.runner.plant.t_ns * 1e-9:.3f}",
                  "samples": str(self.runner.samples_published)}
        values.update({k: str(v) for k, v in counters.items()})
        status = DiagnosticStatus(name="plant", level=level, message=message, values=values)
        self.pub_diag.publish(Diagnostics(stamp_ns=self.runner.plant.t_ns, status=(status,)).to_msg())


def _param(name: str, value: Any) -> Any:
    from rclpy.parameter import Parameter

    return Parameter(name, value=value)


def main(args: list[str] | None = None) -> None:
    """Run the plant node (``ros2 run empact_plant plant`` or ``python -m empact_plant.nodes.plant_node``)."""
    ros.run_node(PlantNode, args)


if __name__ == "__main__":
    main()
