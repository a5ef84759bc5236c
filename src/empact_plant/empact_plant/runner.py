"""What the plant node does between messages, without ROS: latch commands, wait, step.

:class:`PlantRunner` holds the plant core, the latest value of every input topic (zero-order hold) and
the lockstep :class:`~empact_msgs_py.lockstep.AnswerBarrier`. The node feeds it every message it
receives and publishes what :meth:`PlantRunner.advance` returns. The batch runner does not need it:
it calls the core directly in the same order.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from empact_msgs_py.lockstep import AnswerBarrier
from empact_msgs_py.topics import DISTURBANCE, MOTOR_COMMAND, RATIO_COMMAND, SLIP_COMMAND, TC_COMMAND, VELOCITY_COMMAND
from empact_msgs_py.types import (
    Disturbance,
    GroundTruth,
    Measurement,
    MotorCommand,
    PrimaryServoCommand,
    SecondaryServoCommand,
    TcCommand,
)

__all__ = ["INPUT_TOPICS", "LatchedInputs", "PlantRunner"]

INPUT_TOPICS: Mapping[str, type] = {
    RATIO_COMMAND: PrimaryServoCommand,
    VELOCITY_COMMAND: SecondaryServoCommand,
    SLIP_COMMAND: SecondaryServoCommand,
    MOTOR_COMMAND: MotorCommand,
    TC_COMMAND: TcCommand,
    DISTURBANCE: Disturbance,
}
"""Every topic the plant takes commands from, with its message type."""


@dataclass(slots=True)
class LatchedInputs:
    """The latest value of each input (zero-order hold); servo contributions are summed per servo."""

    values: dict[str, Any] = field(default_factory=dict)
    tc_lock_initial: bool = True

    def update(self, topic: str, msg: Any) -> None:
        """Latch the newest message of ``topic``."""
        self.values[topic] = msg

    def has(self, topics: Iterable[str]) -> bool:
        """Whether every one of ``topics`` has delivered a message."""
        return all(t in self.values for t in topics)

    def command_fields(self) -> dict[str, float | bool]:
        """Fields of the plant command from what is latched (missing inputs count as zero torque)."""
        v = self.values
        motor = v.get(MOTOR_COMMAND)
        dist = v.get(DISTURBANCE)
        tc = v.get(TC_COMMAND)
        t_mp = v.get(RATIO_COMMAND)
        t_k2 = v.get(VELOCITY_COMMAND)
        t_k3 = v.get(SLIP_COMMAND)
        return {
            "T_mp": t_mp.T if t_mp is not None else 0.0,
            "T_ms": (t_k2.T if t_k2 is not None else 0.0) + (t_k3.T if t_k3 is not None else 0.0),
            "T_S1": motor.T_S1 if motor is not None else 0.0,
            "T_S2": motor.T_S2 if motor is not None else 0.0,
            "tc_lock": tc.lock if tc is not None else self.tc_lock_initial,
            "p1": dist.p1 if dist is not None else 0.0,
            "p2": dist.p2 if dist is not None else 0.0,
            "T_load": dist.T_load if dist is not None else 0.0,
        }


class PlantRunner:
    """Lockstep or free-run stepping of a plant core.

    ``plant`` follows the plant API (``measure()``, ``step(cmd)``, ``t_ns``); ``make_command`` builds
    its command object from the latched fields; ``answers`` maps the topics the plant waits for in
    lockstep to their rates [Hz] (empty in free-run). ``duration_s`` ends the run (``None``: never).
    """

    def __init__(self, plant: Any, make_command: Any, answers: Mapping[str, float], *,
                 duration_s: float | None = None, tc_lock_initial: bool = True) -> None:
        unknown = sorted(set(answers) - set(INPUT_TOPICS))
        if unknown:
            raise ValueError(f"the plant takes no commands on {unknown}; its inputs are {sorted(INPUT_TOPICS)}")
        self.plant = plant
        self.make_command = make_command
        self.inputs = LatchedInputs(tc_lock_initial=tc_lock_initial)
        self.barrier = AnswerBarrier(answers, round(plant.dt * 1e9))
        self.end_ns = None if duration_s is None or math.isinf(duration_s) else round(duration_s * 1e9)
        self.samples_published = 0

    def first(self) -> tuple[Measurement, GroundTruth]:
        """The sample at the current time (published once at start)."""
        meas, truth = self.plant.measure()
        self.barrier.start(meas.stamp_ns)
        self.samples_published += 1
        return meas, truth

    def expected_ns(self, topic: str, *, lockstep: bool) -> int | None:
        """The only stamp a message of ``topic`` may carry now: in lockstep the current sample's for a
        topic the sample still waits for, -1 (none) for one it does not; ``None`` (any) otherwise."""
        if not lockstep or topic not in self.barrier.topics:
            return None
        return self.barrier.stamp_ns if self.barrier.waits_for(topic) else -1

    def offer(self, topic: str, msg: Any, *, lockstep: bool) -> bool:
        """Take a message; in lockstep return whether the current sample is complete."""
        self.inputs.update(topic, msg)
        if not lockstep:
            return False
        if topic in self.barrier.topics:
            self.barrier.offer(topic, msg.stamp_ns)
        return self.barrier.ready()

    def hold(self, topic: str, stamp_ns: int, *, lockstep: bool) -> bool:
        """A rejected message of ``topic`` stands for the sample stamped ``stamp_ns``: the latched value is
        kept (zero-order hold) and, in lockstep, counts as that sample's answer; return whether the
        current sample is complete."""
        if not lockstep:
            return False
        if topic in self.barrier.topics:
            self.barrier.offer(topic, stamp_ns)
        return self.barrier.ready()

    def finished(self) -> bool:
        """Whether the run has reached its duration."""
        return self.end_ns is not None and self.plant.t_ns >= self.end_ns

    def advance(self) -> tuple[Measurement, GroundTruth]:
        """Apply the latched commands for one period and return the next sample.

        The sample at the end of the run (:meth:`finished` true) is not published, so it is not
        counted in ``samples_published``: N ms of simulated time are N samples.
        """
        meas, truth = self.plant.step(self.make_command(**self.inputs.command_fields()))
        self.barrier.start(meas.stamp_ns)
        if not self.finished():
            self.samples_published += 1
        return meas, truth
