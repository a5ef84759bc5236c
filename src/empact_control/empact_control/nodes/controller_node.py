"""A controller node: answers every measurement with its torque command, stamped like it.

Shared by ``ratio_controller`` (K1), ``velocity_controller`` (K2) and ``slip_controller`` (K3). The
node pairs each measurement with the references of its sample (:class:`SampleSynchronizer`: when the
strategy is due at a sample, the measurement waits for that sample's references), calls the core's
``set_reference`` / ``update`` and publishes. Before the first references arrive and while the
watchdog is tripped the core's ``safe`` torque goes out instead.

Watchdog: a wall-clock timer checks that measurements keep coming; after ``stale_after_s`` without one
(the plant died or stalled) the controller publishes its safe torque and reports it on /diagnostics.

Parameters: ``config`` (plant parameter set), ``controller_params`` (YAML of ControllerConfig keys, or
empty for defaults), ``references_rate_hz`` (rate of /empact/references), ``stale_after_s``,
``preset_T`` (bumpless start from the settled plant's holding torque).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, TypeVar

from rclpy.context import Context
from rclpy.node import Node

from empact_control.config import ControllerConfig
from empact_msgs_py import ros
from empact_msgs_py.lockstep import SampleSynchronizer, period_ns
from empact_msgs_py.types import (
    DiagnosticLevel,
    Diagnostics,
    DiagnosticStatus,
    Measurement,
    References,
    SecondaryServoCommand,
)
from empact_plant.params import load_params

__all__ = ["ControllerNode"]

_M = TypeVar("_M")


def _parse(cls: type[_M], msg: Any) -> _M:
    """The typed message from a raw subscription's bytes (or from a carrier message, as tests pass)."""
    if isinstance(msg, (bytes, bytearray, memoryview)):
        return ros.from_cdr(cls, bytes(msg))  # type: ignore[type-var, no-any-return]
    return cls.from_msg(msg)  # type: ignore[attr-defined, no-any-return]


class ControllerNode(Node):
    """Generic K-node: ``make(params, cfg)`` builds the core controller object."""

    def __init__(self, name: str, out_topic: str, out_cls: type, make: Callable[[Any, ControllerConfig], Any],
                 context: Context | None = None, *, previous_slip_command: bool = False, **overrides: Any) -> None:
        from rclpy.parameter import Parameter

        super().__init__(name, context=context,
                         parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        config = ros.declare(self, "config", "rig-p2", "plant parameter set name or YAML file", read_only=True)
        cfg_file = ros.declare(self, "controller_params", "", "YAML file of controller parameters ('' = defaults)",
                               read_only=True)
        rate = float(ros.declare(self, "references_rate_hz", 100.0, "rate of /empact/references [Hz]",
                                 read_only=True))
        self.stale_after_s = float(ros.declare(self, "stale_after_s", 2.0,
                                               "wall time without a measurement before the safe state [s]",
                                               floating_range=(0.001, 3600.0)))
        self.params = load_params(config)
        self.cfg = ControllerConfig.from_yaml(cfg_file) if cfg_file else ControllerConfig()
        self.core = make(self.params, self.cfg)
        preset = float(ros.declare(self, "preset_T", 0.0,
                                   "torque the controller starts from (the settled plant's holding torque) [N·m]",
                                   read_only=True))
        if preset:
            self.core.preset(preset)
        self.out_cls = out_cls
        self.sync: SampleSynchronizer[Measurement, References] = SampleSynchronizer(
            period_ns(rate, round(self.cfg.dt * 1e9)))
        self.pub = ros.create_publisher(self, out_topic)
        self.pub_diag = ros.create_publisher(self, "/diagnostics")
        # Raw subscriptions: the node parses the CDR itself (ros.from_cdr, same checks as from_msg) instead of
        # having rclpy build a JointState first — a third of the per-tick cost of the graph (SPEC §10).
        ros.create_subscription(self, "/empact/measurement", self._on_measurement, raw=True)
        ros.create_subscription(self, "/empact/references", self._on_references, raw=True)
        # K2 feeds the slip controller's previous command forward (VelocityController.set_clamping_command);
        # the measurement of sample k waits for K3's answer to sample k-1, exactly as in the batch runner.
        self._k3: dict[int, float] | None = None
        self._queue: list[tuple[Measurement, References | None]] = []
        self._first_stamp: int | None = None
        if previous_slip_command:
            self._k3 = {}
            ros.create_subscription(self, "/empact/slip_controller/command", self._on_slip_command, raw=True)
        self.answered = 0
        self.safe_reason = ""
        self._last_wall = time.monotonic()
        self._last_stamp = -1
        self.create_timer(0.05, self._watch)
        self.create_timer(1.0, self._publish_diagnostics)

    def _on_measurement(self, msg: Any) -> None:
        meas = _parse(Measurement, msg)
        self._last_wall = time.monotonic()
        self._answer(self.sync.offer_measurement(meas.stamp_ns, meas))

    def _on_references(self, msg: Any) -> None:
        refs = _parse(References, msg)
        self._answer(self.sync.offer_references(refs.stamp_ns, refs))

    def _on_slip_command(self, msg: Any) -> None:
        assert self._k3 is not None
        cmd = _parse(SecondaryServoCommand, msg)
        self._k3[cmd.stamp_ns] = cmd.T
        self._answer([])

    def _answer(self, ready: list[tuple[Measurement, References | None]]) -> None:
        self._queue.extend(ready)
        while self._queue:
            meas, refs = self._queue[0]
            if self._first_stamp is None:
                self._first_stamp = meas.stamp_ns
            if self._k3 is not None and meas.stamp_ns != self._first_stamp:
                previous = meas.stamp_ns - round(self.cfg.dt * 1e9)
                if previous not in self._k3:
                    return  # K3's answer to the previous sample is still on its way
                self.core.set_clamping_command(self._k3.pop(previous))
            self._queue.pop(0)
            t = meas.stamp_s
            if refs is None:
                torque = self.core.safe(t)
                self.safe_reason = "no references yet"
            else:
                self.core.set_reference(refs)
                torque = self.core.update(t, meas)
                self.safe_reason = ""
            self._last_stamp = meas.stamp_ns
            self.pub.publish(ros.to_cdr(self.out_cls(stamp_ns=meas.stamp_ns, T=torque)))
            self.answered += 1

    def _watch(self) -> None:
        if self._last_stamp < 0 or time.monotonic() - self._last_wall < self.stale_after_s:
            return
        if self.safe_reason.startswith("stale"):
            return
        self.safe_reason = f"stale measurement: none for {self.stale_after_s:g} s of wall time"
        torque = self.core.safe(self._last_stamp * 1e-9)
        self.pub.publish(self.out_cls(stamp_ns=self._last_stamp, T=torque).to_msg())
        self.get_logger().warning(f"{self.safe_reason}; safe torque {torque:.3f} N·m")
        self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        snap = {k: str(v) for k, v in self.core.snapshot().items()}
        snap["answered"] = str(self.answered)
        level = DiagnosticLevel.WARN if self.safe_reason else DiagnosticLevel.OK
        status = DiagnosticStatus(name=self.get_name(), level=level, message=self.safe_reason or "ok", values=snap)
        self.pub_diag.publish(Diagnostics(stamp_ns=max(self._last_stamp, 0), status=(status,)).to_msg())
