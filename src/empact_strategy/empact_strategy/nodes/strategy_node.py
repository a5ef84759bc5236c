"""The ``strategy`` node: a :class:`~empact_strategy.strategy_core.StrategyCore` on the graph (SPEC §3, §6).

Subscribes to ``/empact/measurement`` (raw: the stamp is read from the CDR header and only the due
samples are deserialized) and ``/empact/driver``; at each due sample (the cycle's ``rate_hz``, 100 Hz
by default) it answers ``/empact/references`` and ``/empact/tc_command`` stamped like the measurement,
once the driver's :class:`DriverSignals` of that very stamp have arrived (a
:class:`~empact_msgs_py.lockstep.SampleSynchronizer` buffers either side by stamp, so the answer never
depends on which topic the middleware delivers first and never uses a stale driver sample). Modes and
health go to ``/diagnostics`` every second of sim time; rejected inputs are counted and reported
(:class:`~empact_strategy.nodes.common.CycleNode`).

Run alone: ``python -m empact_strategy.nodes.strategy_node --ros-args --params-file strategy.yaml`` with
``source`` (the case's resolved source mapping) and ``config`` parameters.
"""

from __future__ import annotations

from rclpy.context import Context

from empact_msgs_py import ros
from empact_msgs_py.lockstep import SampleSynchronizer
from empact_msgs_py.topics import DRIVER, REFERENCES, TC_COMMAND
from empact_msgs_py.types import DriverSignals, Measurement
from empact_strategy.nodes.common import CycleNode
from empact_strategy.strategy_core import StrategyCore

__all__ = ["THROTTLE_BOUNDS", "StrategyNode", "main", "make_node"]

THROTTLE_BOUNDS = {"throttle": (0.0, 1.0)}
"""The driver signals' physical bound: the throttle position φ is 0…1 (:class:`DriverSignals`)."""


class StrategyNode(CycleNode):
    """Answers each due measurement from the driver's signals of the same stamp. ``finished`` is never
    set: the strategy answers until it is shut down (the driver ends with the cycle)."""

    WAITING = "waiting for the driver's signals of a due sample"
    PARTNER = (DRIVER, DriverSignals)

    def __init__(self, core: StrategyCore | None = None, context: Context | None = None, *,
                 name: str = "strategy", control_period_ns: int = 1_000_000, namespace: str = "",
                 input_policy: str | None = None) -> None:
        super().__init__(name, context, core, StrategyCore, control_period_ns, namespace=namespace,
                         bounds=THROTTLE_BOUNDS, input_policy=input_policy)
        self.sync: SampleSynchronizer[Measurement, DriverSignals] = SampleSynchronizer(self.period_ns)
        self.pub_refs = ros.create_publisher(self, REFERENCES)
        self.pub_tc = ros.create_publisher(self, TC_COMMAND)

    def offer_partner(self, stamp_ns: int, partner: DriverSignals | None
                      ) -> list[tuple[Measurement, DriverSignals | None]]:
        """The driver's signals of a sample; rejected ones before any good one leave the sample waiting
        (the strategy cannot answer without them)."""
        return self.sync.offer_references(stamp_ns, partner) if partner is not None else []

    def publish_answer(self, meas: Measurement, signals: DriverSignals | None) -> None:
        """The strategy's answer to one sample."""
        assert signals is not None  # every offered measurement is due: it waits for its own signals
        out = self.core.update(meas, signals)  # StampError if the stamps differ
        self.pub_refs.publish(ros.to_cdr(out.references))
        self.pub_tc.publish(ros.to_cdr(out.tc))

    def diagnostic_values(self) -> dict[str, str]:
        """The core's modes and state."""
        return {k: str(v) for k, v in self.core.snapshot().items()}


def make_node(context: Context | None = None, *, namespace: str = "") -> StrategyNode:
    """A strategy node built from its ROS parameters ``source`` and ``config`` (process mode)."""
    return StrategyNode(context=context, namespace=namespace)


def main(args: list[str] | None = None) -> None:
    """Run the strategy of a drive-cycle scenario as its own process."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
