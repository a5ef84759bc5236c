"""The ``strategy`` node: a :class:`~empact_strategy.strategy_core.StrategyCore` on the graph (SPEC §3, §6).

Subscribes to ``/empact/measurement`` (raw: the stamp is read from the CDR header and only the due
samples are deserialized) and ``/empact/driver``; at each due sample (the cycle's ``rate_hz``, 100 Hz
by default) it answers ``/empact/references`` and ``/empact/tc_command`` stamped like the measurement,
once the driver's :class:`DriverSignals` of that very stamp have arrived (a
:class:`~empact_msgs_py.lockstep.SampleSynchronizer` buffers either side by stamp, so the answer never
depends on which topic the middleware delivers first and never uses a stale driver sample). Modes and
health go to ``/diagnostics`` once a second.

Run alone: ``python -m empact_strategy.nodes.strategy_node --ros-args --params-file strategy.yaml`` with
``scenario``, ``case`` and ``config`` parameters.
"""

from __future__ import annotations

import time
from typing import Any

from rclpy.context import Context
from rclpy.node import Node

from empact_msgs_py import ros
from empact_msgs_py.lockstep import SampleSynchronizer, period_ns
from empact_msgs_py.types import DiagnosticLevel, Diagnostics, DiagnosticStatus, DriverSignals, Measurement
from empact_strategy.nodes.common import core_from_parameters, due_measurement
from empact_strategy.strategy_core import StrategyCore

__all__ = ["StrategyNode", "main", "make_node"]

WAIT_WARN_S = 1.0
"""A due measurement waiting longer than this for its driver signals [s of wall time] is reported as WARN."""


class StrategyNode(Node):
    """Answers each due measurement from the driver's signals of the same stamp."""

    def __init__(self, core: StrategyCore | None = None, context: Context | None = None, *,
                 name: str = "strategy", control_period_ns: int = 1_000_000) -> None:
        super().__init__(name, context=context)
        self.core = core if core is not None else core_from_parameters(self, StrategyCore)
        self.period_ns = period_ns(self.core.rate_hz, control_period_ns)
        self.sync: SampleSynchronizer[Measurement, DriverSignals] = SampleSynchronizer(self.period_ns)
        self.pub_refs = ros.create_publisher(self, "/empact/references")
        self.pub_tc = ros.create_publisher(self, "/empact/tc_command")
        self.pub_diag = ros.create_publisher(self, "/diagnostics")
        ros.create_subscription(self, "/empact/measurement", self._on_raw_measurement, raw=True)
        ros.create_subscription(self, "/empact/driver", self._on_driver)
        self.answered = 0
        self.finished = False
        """Never set: the strategy answers until it is shut down (the driver ends with the cycle)."""
        self._last_stamp = -1
        self._waiting_since: float | None = None
        self.create_timer(1.0, self._publish_diagnostics)

    def _on_raw_measurement(self, data: bytes) -> None:
        meas = due_measurement(data, self.period_ns)
        if meas is not None:
            self._answer(self.sync.offer_measurement(meas.stamp_ns, meas))

    def _on_driver(self, msg: Any) -> None:
        signals = DriverSignals.from_msg(msg)
        self._answer(self.sync.offer_references(signals.stamp_ns, signals))

    def _answer(self, ready: list[tuple[Measurement, DriverSignals | None]]) -> None:
        for meas, signals in ready:
            assert signals is not None  # every offered measurement is due: it waits for its own signals
            out = self.core.update(meas, signals)  # StampError if the stamps differ
            self.pub_refs.publish(out.references.to_msg())
            self.pub_tc.publish(out.tc.to_msg())
            self.answered += 1
            self._last_stamp = meas.stamp_ns
        self._waiting_since = (self._waiting_since or time.monotonic()) if self.sync.pending() else None

    def _publish_diagnostics(self) -> None:
        values = {k: str(v) for k, v in self.core.snapshot().items()}
        values.update(answered=str(self.answered), waiting=str(self.sync.pending()))
        level, message = DiagnosticLevel.OK, "ok"
        if self._waiting_since is not None and time.monotonic() - self._waiting_since > WAIT_WARN_S:
            level, message = DiagnosticLevel.WARN, "waiting for the driver's signals of a due sample"
        status = DiagnosticStatus(name=self.get_name(), level=level, message=message, values=values)
        self.pub_diag.publish(Diagnostics(stamp_ns=max(self._last_stamp, 0), status=(status,)).to_msg())


def make_node(context: Context | None = None) -> StrategyNode:
    """A strategy node built from its ROS parameters ``scenario``, ``case`` and ``config`` (process mode)."""
    return StrategyNode(context=context)


def main(args: list[str] | None = None) -> None:
    """Run the strategy of a drive-cycle scenario as its own process."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
