"""The ``ratio_controller`` node: K1, primary servo angle θ_mp → T_mp (§5.4.1, §6.1.1)."""

from __future__ import annotations

from typing import Any

from rclpy.context import Context

from empact_control.config import ControllerConfig
from empact_control.controllers import RatioController
from empact_control.nodes.controller_node import ControllerNode
from empact_msgs_py import ros
from empact_msgs_py.topics import RATIO_COMMAND
from empact_msgs_py.types import PrimaryServoCommand

__all__ = ["gains", "main", "make_node"]


def gains(core: RatioController, cfg: ControllerConfig) -> dict[str, Any]:
    """K1's gains for /diagnostics: not scheduled, so the configured ones are the ones in use."""
    del core
    return {"k1_gain": cfg.k1_gain, "k1_velocity_ff": cfg.k1_velocity_ff,
            "k1_velocity_ff_up": cfg.k1_velocity_ff_up or cfg.k1_velocity_ff, "k1_accel_ff": cfg.k1_accel_ff,
            "k1_stop_release": cfg.k1_stop_release, "k1_stop_push": cfg.k1_stop_push, "k1_model": cfg.k1_model}


def make_node(context: Context | None = None, *, namespace: str = "", **overrides: Any) -> ControllerNode:
    """The K1 node on ``/empact/ratio_controller/command`` (in ``namespace``: the run's, or ``/``)."""
    return ControllerNode("ratio_controller", RATIO_COMMAND, PrimaryServoCommand,
                          RatioController, context, gains=gains, namespace=namespace, **overrides)


def main(args: list[str] | None = None) -> None:
    """Run the node."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
