"""What the ``driver`` and ``strategy`` nodes share: the node frame and the cycle from ROS parameters."""

from __future__ import annotations

import time
from abc import ABCMeta, abstractmethod
from typing import Any, TypeVar

from rclpy.context import Context
from rclpy.node import Node

from empact_msgs_py import ros
from empact_msgs_py.lockstep import period_ns
from empact_msgs_py.types import DiagnosticLevel, Diagnostics, DiagnosticStatus, Measurement
from empact_strategy.config import CycleConfig
from empact_strategy.errors import ParameterError

__all__ = ["WAIT_WARN_S", "CycleNode", "core_from_parameters"]

C = TypeVar("C")


def core_from_parameters(node: Node, cls: type[C]) -> C:
    """Build a drive cycle's core (``cls(params, config)``) from the node's ROS parameters ``scenario``
    (name or file, required), ``case`` (default: the first) and ``config`` (plant parameter set,
    default: the scenario's), as ``--ros-args --params-file`` gives them in process mode."""
    from empact_plant.params import load_params
    from empact_ws.batch import load_scenario  # scenario files live in the workspace package

    scenario_name = str(ros.declare(node, "scenario", "", "scenario name or YAML file (drive-cycle source)",
                                    read_only=True))
    case_name = str(ros.declare(node, "case", "", "case of the scenario (empty: the first)", read_only=True))
    config = str(ros.declare(node, "config", "", "plant parameter set (empty: the scenario's)", read_only=True))
    if not scenario_name:
        raise ParameterError(f"{node.get_name()}.scenario", scenario_name, "is required")
    scenario = load_scenario(scenario_name)
    cases: dict[str, Any] = {c["name"]: c for c in scenario["cases"]}
    case = cases.get(case_name or scenario["cases"][0]["name"])
    if case is None:
        raise ParameterError(f"{node.get_name()}.case", case_name,
                             f"scenario {scenario['name']} has cases {sorted(cases)}")
    params = load_params(config or scenario["config"])
    return cls(params, CycleConfig.from_config(params, case["source"]))  # type: ignore[call-arg]


WAIT_WARN_S = 1.0
"""A due measurement waiting longer than this for its partner message [s of wall time] is a WARN."""


class CycleNode(Node, metaclass=ABCMeta):
    """What the ``driver`` and ``strategy`` nodes share: a drive-cycle core answering the due 1 kHz
    measurements (raw subscription, parsed only when due) once ``self.sync`` pairs them with the partner
    message; counters and a once-a-second ``/diagnostics`` that warns while a due sample waits.

    A subclass sets ``self.sync`` and its publishers, and implements the abstract :meth:`publish_answer`
    and :meth:`diagnostic_values` and sets :attr:`WAITING`.
    """

    WAITING = ""
    """The WARN message while a due sample waits for its partner."""

    def __init__(self, name: str, context: Context | None, core: Any, core_cls: type,
                 control_period_ns: int) -> None:
        super().__init__(name, context=context)
        self.core = core if core is not None else core_from_parameters(self, core_cls)
        self.period_ns = period_ns(self.core.rate_hz, control_period_ns)
        self.sync: Any = None
        self.pub_diag = ros.create_publisher(self, "/diagnostics")
        ros.create_subscription(self, "/empact/measurement", self._on_raw_measurement, raw=True)
        self.answered = 0
        self.finished = False
        self._last_stamp = -1
        self._waiting_since: float | None = None
        self.create_timer(1.0, self._publish_diagnostics)

    @abstractmethod
    def publish_answer(self, meas: Measurement, partner: Any) -> None:
        """Run the core on one ready sample and publish its messages."""

    @abstractmethod
    def diagnostic_values(self) -> dict[str, str]:
        """The node's own ``/diagnostics`` values."""

    def _on_raw_measurement(self, data: bytes) -> None:
        meas = ros.due_from_cdr(Measurement, data, self.period_ns)
        if meas is not None:
            self._answer(self.sync.offer_measurement(meas.stamp_ns, meas))

    def _answer(self, ready: list[tuple[Measurement, Any]]) -> None:
        for meas, partner in ready:
            self.publish_answer(meas, partner)
            self.answered += 1
            self._last_stamp = meas.stamp_ns
        self._waiting_since = (self._waiting_since or time.monotonic()) if self.sync.pending() else None

    def _publish_diagnostics(self) -> None:
        values = self.diagnostic_values()
        values.update(answered=str(self.answered), waiting=str(self.sync.pending()))
        level, message = DiagnosticLevel.OK, "ok"
        if self._waiting_since is not None and time.monotonic() - self._waiting_since > WAIT_WARN_S:
            level, message = DiagnosticLevel.WARN, self.WAITING
        status = DiagnosticStatus(name=self.get_name(), level=level, message=message, values=values)
        self.pub_diag.publish(Diagnostics(stamp_ns=max(self._last_stamp, 0), status=(status,)).to_msg())
