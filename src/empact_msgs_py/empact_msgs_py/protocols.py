"""The seams between the ROS-free cores, shared by the batch runner and the graph's nodes.

A run is a plant, the CVT component controller (K1, K2, K3) and a *source*: whatever produces the
references, the motor commands, the TC command and the disturbances — a scripted rig experiment
(``disturbance``, ``shift``, …) or the strategy + driver of a drive cycle (``ftp72``, ``audi-a3``).
The batch runner calls these objects in a loop; in the ROS graph, a node wraps each one and the same
outputs travel over the topics of :mod:`empact_msgs_py.topics`.

Timing rule (lockstep, SPEC §3): at sample k the plant has published the measurement stamped t_k;
every object due at k answers with outputs stamped t_k; the plant applies them (zero-order hold) and
integrates to t_{k+1}. Objects running at 100 Hz answer every tenth sample; between answers their
last output holds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from empact_msgs_py.types import (
    Disturbance,
    DriverSignals,
    GroundTruth,
    Measurement,
    MotorCommand,
    References,
    TcCommand,
)

__all__ = ["Source", "SourceOutput"]


@dataclass(frozen=True, slots=True)
class SourceOutput:
    """What a source answers at one sample; ``None`` means "no new value, keep the last one"."""

    references: References | None = None
    motor: MotorCommand | None = None
    tc: TcCommand | None = None
    disturbance: Disturbance | None = None
    driver: DriverSignals | None = None


class Source(Protocol):
    """Producer of references and rig commands (a scenario script or strategy + driver)."""

    rate_hz: float
    """How often :meth:`update` is due (1000 for scripted rig experiments, 100 for strategy/driver)."""

    def reset(self) -> None:
        """Back to the state at t = 0."""

    def update(self, measurement: Measurement, truth: GroundTruth | None) -> SourceOutput:
        """Answer the measurement stamped t_k (``truth`` is ``None`` on a real rig)."""

    def done(self, stamp_ns: int) -> bool:
        """Whether the experiment is over at ``stamp_ns``."""
