"""A node that never answers makes the plant fail with a clear message instead of hanging."""

from __future__ import annotations

import time

import pytest
import rclpy

from empact_msgs_py import ros
from empact_msgs_py.lockstep import LockstepError
from empact_plant.nodes.plant_node import PlantNode

pytestmark = pytest.mark.ros


def _spin_until_error(executor, seconds: float) -> None:
    start = time.monotonic()
    while time.monotonic() - start < seconds:
        executor.spin_once(timeout_sec=0.05)


def test_plant_times_out_naming_the_silent_topic(ros_context, ros_executor) -> None:
    plant = PlantNode(ros_context, answers=["/empact/ratio_controller/command@1000"], lockstep_timeout_s=0.5,
                      min_subscribers=0, duration_s=1.0)
    silent = rclpy.create_node("silent_controller", context=ros_context)
    ros.create_publisher(silent, "/empact/ratio_controller/command")  # present in the graph, never answers
    ros_executor.add_node(plant)
    ros_executor.add_node(silent)
    start = time.monotonic()
    with pytest.raises(LockstepError, match=r"no answer from /empact/ratio_controller/command within 0\.5 s"):
        _spin_until_error(ros_executor, 20.0)
    assert time.monotonic() - start < 10.0
    assert plant.runner.samples_published == 1  # it published sample 0 and then waited


def test_plant_refuses_to_start_on_an_incomplete_graph(ros_context, ros_executor) -> None:
    plant = PlantNode(ros_context, answers=["/empact/slip_controller/command@1000"], lockstep_timeout_s=0.5,
                      min_subscribers=2, duration_s=1.0)
    ros_executor.add_node(plant)
    with pytest.raises(LockstepError, match=r"graph incomplete after 0\.5 s: 0 of 2 subscribers on "
                       r"/empact/measurement; no publisher on /empact/slip_controller/command"):
        _spin_until_error(ros_executor, 20.0)
    assert plant.runner.samples_published == 0
