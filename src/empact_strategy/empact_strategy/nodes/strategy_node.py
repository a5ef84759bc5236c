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

from rclpy.context import Context

from empact_msgs_py import ros
from empact_msgs_py.lockstep import SampleSynchronizer
from empact_msgs_py.types import DriverSignals, Measurement
from empact_strategy.nodes.common import CycleNode
from empact_strategy.strategy_core import StrategyCore

__all__ = ["StrategyNode", "main", "make_node"]


class StrategyNode(CycleNode):
    """Answers each due measurement from the driver's signals of the same stamp. ``finished`` is never
    set: the strategy answers until it is shut down (the driver ends with the cycle)."""

    WAITING = "waiting for the driver's signals of a due sample"

    def __init__(self, core: StrategyCore | None = None, context: Context | None = None, *,
                 name: str = "strategy", control_period_ns: int = 1_000_000) -> None:
        super().__init__(name, context, core, StrategyCore, control_period_ns)
        self.sync: SampleSynchronizer[Measurement, DriverSignals] = SampleSynchronizer(self.period_ns)
        self.pub_refs = ros.create_publisher(self, "/empact/references")
        self.pub_tc = ros.create_publisher(self, "/empact/tc_command")
        ros.create_subscription(self, "/empact/driver", self._on_driver, raw=True)

    def _on_driver(self, msg: bytes) -> None:
        signals = ros.from_cdr(DriverSignals, msg)
        self._answer(self.sync.offer_references(signals.stamp_ns, signals))

    def publish_answer(self, meas: Measurement, signals: DriverSignals | None) -> None:
        """The strategy's answer to one sample."""
        assert signals is not None  # every offered measurement is due: it waits for its own signals
        out = self.core.update(meas, signals)  # StampError if the stamps differ
        self.pub_refs.publish(ros.to_cdr(out.references))
        self.pub_tc.publish(ros.to_cdr(out.tc))

    def diagnostic_values(self) -> dict[str, str]:
        """The core's modes and state."""
        return {k: str(v) for k, v in self.core.snapshot().items()}


def make_node(context: Context | None = None) -> StrategyNode:
    """A strategy node built from its ROS parameters ``scenario``, ``case`` and ``config`` (process mode)."""
    return StrategyNode(context=context)


def main(args: list[str] | None = None) -> None:
    """Run the strategy of a drive-cycle scenario as its own process."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
