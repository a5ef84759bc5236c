"""The ``slip_controller`` node: K3 + clamping feedforward, |ν̂| → T_ms (§4.3, §6.1.1–6.3)."""

from __future__ import annotations

from typing import Any

from rclpy.context import Context

from empact_control.config import ControllerConfig
from empact_control.controllers import SlipController
from empact_control.nodes.controller_node import ControllerNode
from empact_msgs_py import ros
from empact_msgs_py.topics import SLIP_COMMAND
from empact_msgs_py.types import SecondaryServoCommand

__all__ = ["gains", "main", "make_node"]


def gains(core: SlipController, cfg: ControllerConfig) -> dict[str, Any]:
    """K3's gains for /diagnostics: ``k3_gain`` and the schedule's g_K3 of the last sample (§6.2), their
    product (the integral gain in use, unless ``k3_model`` replaces the manual K3) and the strategy."""
    out: dict[str, Any] = {"k3_gain": cfg.k3_gain, "g_K3": core.gain}
    if not cfg.k3_model:
        out["k3_gain_scheduled"] = cfg.k3_gain * core.gain
    out.update(k3_model=cfg.k3_model, strategy=cfg.strategy)
    return out


def make_node(context: Context | None = None, *, namespace: str = "", **overrides: Any) -> ControllerNode:
    """The K3 node on ``/empact/slip_controller/command`` (in ``namespace``: the run's, or ``/``)."""
    return ControllerNode("slip_controller", SLIP_COMMAND, SecondaryServoCommand,
                          SlipController, context, gains=gains, namespace=namespace, **overrides)


def main(args: list[str] | None = None) -> None:
    """Run the node."""
    ros.run_node(make_node, args)


if __name__ == "__main__":
    main()
