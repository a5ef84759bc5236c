"""The ``velocity_controller`` node: K2, secondary servo speed ω_ms → T_ms (§5.4.1)."""

from __future__ import annotations

from typing import Any

from rclpy.context import Context

from empact_control.config import ControllerConfig
from empact_control.controllers import VelocityController
from empact_control.nodes.controller_node import ControllerNode
from empact_msgs_py import ros
from empact_msgs_py.topics import VELOCITY_COMMAND
from empact_msgs_py.types import SecondaryServoCommand

__all__ = ["gains", "main", "make_node"]


def gains(core: VelocityController, cfg: ControllerConfig) -> dict[str, Any]:
    """K2's gains for /diagnostics: not scheduled, so the configured ones are the ones in use."""
    del core
    return {"k2_gain": cfg.k2_gain, "k2_clamping_compliance": cfg.k2_clamping_compliance}


def make_node(context: Context | None = None, *, namespace: str = "", **overrides: Any) -> ControllerNode:
    """The K2 node on ``/empact/velocity_controller/command`` (in ``namespace``: the run's, or ``/``)."""
    return ControllerNode("velocity_controller", VELOCITY_COMMAND, SecondaryServoCommand,
                          VelocityController, context, gains=gains, previous_slip_command=True,
                          namespace=namespace, **overrides)


def main(args: list[str] | None = None) -> None:
    """Run the node."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
