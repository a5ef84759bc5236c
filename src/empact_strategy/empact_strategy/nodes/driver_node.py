"""The ``driver`` node: a :class:`~empact_strategy.driver_core.DriverCore` on the graph (SPEC §3, §6).

Subscribes to ``/empact/measurement`` (raw: the stamp is read from the CDR header and only the due
samples are deserialized) and ``/empact/references``; at each due sample (the cycle's ``rate_hz``, 100 Hz
by default) it answers ``/empact/motor_command``, ``/empact/driver`` and ``/empact/disturbance`` stamped
like the measurement. It answers each sample *first*, from the strategy's references of its previous
sample (a :class:`~empact_msgs_py.lockstep.FeedbackSynchronizer` holds the measurement until they are
in; the first sample goes without); the strategy then answers the same sample from these driver
signals. The disturbance is zero throughout — a drive cycle injects none — and published so the plant
and the bag see the same topics as for a rig script.
Health goes to ``/diagnostics`` every second of sim time; rejected inputs are counted and reported
(:class:`~empact_strategy.nodes.common.CycleNode`).

Run alone: ``python -m empact_strategy.nodes.driver_node --ros-args --params-file driver.yaml`` with
``source`` (the case's resolved source mapping) and ``config`` parameters.
"""

from __future__ import annotations

from rclpy.context import Context

from empact_msgs_py import ros
from empact_msgs_py.lockstep import FeedbackSynchronizer
from empact_msgs_py.topics import DISTURBANCE, DRIVER, MOTOR_COMMAND, REFERENCES
from empact_msgs_py.types import Disturbance, Measurement, References
from empact_strategy.driver_core import DriverCore
from empact_strategy.nodes.common import CycleNode

__all__ = ["DriverNode", "main", "make_node"]


class DriverNode(CycleNode):
    """Answers each due measurement from the strategy's references of the previous sample."""

    WAITING = "waiting for the strategy's references of the previous sample"
    PARTNER = (REFERENCES, References)

    def __init__(self, core: DriverCore | None = None, context: Context | None = None, *,
                 name: str = "driver", control_period_ns: int = 1_000_000, namespace: str = "",
                 input_policy: str | None = None) -> None:
        super().__init__(name, context, core, DriverCore, control_period_ns, namespace=namespace,
                         input_policy=input_policy)
        self.sync: FeedbackSynchronizer[Measurement, References | None] = FeedbackSynchronizer()
        self.pub_motor = ros.create_publisher(self, MOTOR_COMMAND)
        self.pub_driver = ros.create_publisher(self, DRIVER)
        self.pub_dist = ros.create_publisher(self, DISTURBANCE)

    def offer_partner(self, stamp_ns: int, partner: References | None) -> list[tuple[Measurement, References | None]]:
        """The strategy's references (``None``: rejected before any good one; the driver goes without)."""
        return self.sync.offer_feedback(stamp_ns, partner)

    def publish_answer(self, meas: Measurement, refs: References | None) -> None:
        """The driver's answer to one sample."""
        out = self.core.update(meas, refs)
        self.pub_motor.publish(ros.to_cdr(out.motor))
        self.pub_driver.publish(ros.to_cdr(out.signals))
        self.pub_dist.publish(ros.to_cdr(Disturbance(stamp_ns=meas.stamp_ns)))
        self.finished = self.core.done(meas.stamp_ns)

    def diagnostic_values(self) -> dict[str, str]:
        """Cycle and rate."""
        return {"cycle": self.core.config.cycle, "rate_hz": f"{self.core.rate_hz:g}"}


def make_node(context: Context | None = None, *, namespace: str = "") -> DriverNode:
    """A driver node built from its ROS parameters ``source`` and ``config`` (process mode)."""
    return DriverNode(context=context, namespace=namespace)


def main(args: list[str] | None = None) -> None:
    """Run the driver of a drive-cycle scenario as its own process."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
