"""The ``slip_controller`` node: K3 + clamping feedforward, |ν̂| → T_ms (§4.3, §6.1.1–6.3)."""

from __future__ import annotations

from typing import Any

from rclpy.context import Context

from empact_control.controllers import SlipController
from empact_control.nodes.controller_node import ControllerNode
from empact_msgs_py import ros
from empact_msgs_py.types import SecondaryServoCommand

__all__ = ["main", "make_node"]


def make_node(context: Context | None = None, **overrides: Any) -> ControllerNode:
    """The K3 node on ``/empact/slip_controller/command``."""
    return ControllerNode("slip_controller", "/empact/slip_controller/command", SecondaryServoCommand,
                          SlipController, context, **overrides)


def main(args: list[str] | None = None) -> None:
    """Run the node."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
