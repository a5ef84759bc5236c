"""The ``velocity_controller`` node: K2, secondary servo speed ω_ms → T_ms (§5.4.1)."""

from __future__ import annotations

from typing import Any

from rclpy.context import Context

from empact_control.controllers import VelocityController
from empact_control.nodes.controller_node import ControllerNode
from empact_msgs_py import ros
from empact_msgs_py.types import SecondaryServoCommand

__all__ = ["main", "make_node"]


def make_node(context: Context | None = None, **overrides: Any) -> ControllerNode:
    """The K2 node on ``/empact/velocity_controller/command``."""
    return ControllerNode("velocity_controller", "/empact/velocity_controller/command", SecondaryServoCommand,
                          VelocityController, context, previous_slip_command=True, **overrides)


def main(args: list[str] | None = None) -> None:
    """Run the node."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
