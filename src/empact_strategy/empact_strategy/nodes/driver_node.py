"""The ``driver`` node: a :class:`~empact_strategy.driver_core.DriverCore` on the graph (SPEC §3, §6).

Subscribes to ``/empact/measurement`` (raw: the stamp is read from the CDR header and only the due
samples are deserialized) and ``/empact/references``; at each due sample (the cycle's ``rate_hz``, 100 Hz
by default) it answers ``/empact/motor_command``, ``/empact/driver`` and ``/empact/disturbance`` stamped
like the measurement. It answers each sample *first*, from the strategy's references of its previous
sample (a :class:`~empact_msgs_py.lockstep.FeedbackSynchronizer` holds the measurement until they are
in; the first sample goes without); the strategy then answers the same sample from these driver
signals. The disturbance is zero throughout — a drive cycle injects none — and published so the plant
and the bag see the same topics as for a rig script. Health goes to ``/diagnostics`` once a second.

Run alone: ``python -m empact_strategy.nodes.driver_node --ros-args --params-file driver.yaml`` with
``scenario``, ``case`` and ``config`` parameters.
"""

from __future__ import annotations

import time
from typing import Any

from rclpy.context import Context
from rclpy.node import Node

from empact_msgs_py import ros
from empact_msgs_py.lockstep import FeedbackSynchronizer, period_ns
from empact_msgs_py.types import (
    DiagnosticLevel,
    Diagnostics,
    DiagnosticStatus,
    Disturbance,
    Measurement,
    References,
)
from empact_strategy.driver_core import DriverCore
from empact_strategy.nodes.common import core_from_parameters, due_measurement

__all__ = ["DriverNode", "main", "make_node"]

WAIT_WARN_S = 1.0
"""A due measurement waiting longer than this for the strategy's references [s of wall time] is a WARN."""


class DriverNode(Node):
    """Answers each due measurement from the strategy's references of the previous sample."""

    def __init__(self, core: DriverCore | None = None, context: Context | None = None, *,
                 name: str = "driver", control_period_ns: int = 1_000_000) -> None:
        super().__init__(name, context=context)
        self.core = core if core is not None else core_from_parameters(self, DriverCore)
        self.period_ns = period_ns(self.core.rate_hz, control_period_ns)
        self.sync: FeedbackSynchronizer[Measurement, References] = FeedbackSynchronizer()
        self.pub_motor = ros.create_publisher(self, "/empact/motor_command")
        self.pub_driver = ros.create_publisher(self, "/empact/driver")
        self.pub_dist = ros.create_publisher(self, "/empact/disturbance")
        self.pub_diag = ros.create_publisher(self, "/diagnostics")
        ros.create_subscription(self, "/empact/measurement", self._on_raw_measurement, raw=True)
        ros.create_subscription(self, "/empact/references", self._on_references)
        self.answered = 0
        self.finished = False
        self._last_stamp = -1
        self._waiting_since: float | None = None
        self.create_timer(1.0, self._publish_diagnostics)

    def _on_raw_measurement(self, data: bytes) -> None:
        meas = due_measurement(data, self.period_ns)
        if meas is not None:
            self._answer(self.sync.offer_measurement(meas.stamp_ns, meas))

    def _on_references(self, msg: Any) -> None:
        refs = References.from_msg(msg)
        self._answer(self.sync.offer_feedback(refs.stamp_ns, refs))

    def _answer(self, ready: list[tuple[Measurement, References | None]]) -> None:
        for meas, refs in ready:
            out = self.core.update(meas, refs)
            self.pub_motor.publish(out.motor.to_msg())
            self.pub_driver.publish(out.signals.to_msg())
            self.pub_dist.publish(Disturbance(stamp_ns=meas.stamp_ns).to_msg())
            self.answered += 1
            self._last_stamp = meas.stamp_ns
            self.finished = self.core.done(meas.stamp_ns)
        self._waiting_since = (self._waiting_since or time.monotonic()) if self.sync.pending() else None

    def _publish_diagnostics(self) -> None:
        values = {"answered": str(self.answered), "waiting": str(self.sync.pending()),
                  "cycle": self.core.config.cycle, "rate_hz": f"{self.core.rate_hz:g}"}
        level, message = DiagnosticLevel.OK, "ok"
        if self._waiting_since is not None and time.monotonic() - self._waiting_since > WAIT_WARN_S:
            level, message = DiagnosticLevel.WARN, "waiting for the strategy's references of the previous sample"
        status = DiagnosticStatus(name=self.get_name(), level=level, message=message, values=values)
        self.pub_diag.publish(Diagnostics(stamp_ns=max(self._last_stamp, 0), status=(status,)).to_msg())


def make_node(context: Context | None = None) -> DriverNode:
    """A driver node built from its ROS parameters ``scenario``, ``case`` and ``config`` (process mode)."""
    return DriverNode(context=context)


def main(args: list[str] | None = None) -> None:
    """Run the driver of a drive-cycle scenario as its own process."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
