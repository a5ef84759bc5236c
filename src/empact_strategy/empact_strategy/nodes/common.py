"""What the ``driver`` and ``strategy`` nodes share: the raw 1 kHz measurement and the cycle from ROS parameters."""

from __future__ import annotations

import struct
from typing import Any, TypeVar

from rclpy.node import Node

from empact_msgs_py import ros
from empact_msgs_py.lockstep import is_due
from empact_msgs_py.types import Measurement
from empact_strategy.config import CycleConfig
from empact_strategy.errors import ParameterError

__all__ = ["core_from_parameters", "due_measurement"]

_STAMP = struct.Struct("<iI")
"""header.stamp (sec, nanosec) of a ``JointState`` in little-endian CDR: right after the 4-byte encapsulation."""

C = TypeVar("C")


def due_measurement(data: bytes, period_ns: int) -> Measurement | None:
    """The measurement in a raw subscription's bytes if its sample is due at ``period_ns``, else ``None``.

    The stamp is read from the CDR header, so the 1 kHz measurement is parsed (:func:`empact_msgs_py.ros.from_cdr`,
    the checks of ``from_msg``) only on the samples a 100 Hz node answers.
    """
    if len(data) >= 12 and data[1] == 1:  # little-endian CDR: the stamp without parsing the rest
        sec, nanosec = _STAMP.unpack_from(data, 4)
        if not is_due(sec * 1_000_000_000 + nanosec, period_ns):
            return None
    meas = ros.from_cdr(Measurement, data)
    return meas if is_due(meas.stamp_ns, period_ns) else None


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
