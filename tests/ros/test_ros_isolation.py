"""Parallel test runs on one machine do not hear each other (each leases its own DDS domain)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import empact_msgs_py as m
from empact_msgs_py import ros
from empact_msgs_py.topics import spec_for_topic
from empact_ws.testing import lease_domain, spin_until

pytestmark = pytest.mark.ros

PUBLISHER = Path(__file__).with_name("_isolation_publisher.py")


def _start(which: str, seconds: float) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, str(PUBLISHER), which, str(seconds)], stdout=subprocess.PIPE,
                            text=True, env=dict(os.environ))


def _listen(executor, context, seconds: float) -> list[object]:
    import time

    import rclpy

    node = rclpy.create_node(f"listener_{int(time.monotonic() * 1e6)}", context=context)
    spec = spec_for_topic("/empact/measurement")
    got: list[object] = []
    node.create_subscription(ros.carrier_type(m.Measurement), spec.name, got.append, ros.qos_profile(spec.qos))
    executor.add_node(node)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    return got


def test_leases_are_exclusive() -> None:
    a = lease_domain()
    b = lease_domain(start=a.domain_id)  # asks for the same id first
    try:
        assert a.domain_id != b.domain_id
    finally:
        a.release()
        b.release()


def test_another_run_is_not_heard_but_the_same_domain_is(ros_domain, ros_context, ros_executor) -> None:
    other = _start("own", 6.0)  # a second "test run": leases its own domain
    try:
        assert other.stdout is not None
        other_domain = int(other.stdout.readline())
        assert other_domain != ros_domain
        assert _listen(ros_executor, ros_context, 3.0) == []
    finally:
        other.wait(timeout=30)

    same = _start(str(ros_domain), 6.0)  # positive control: the same domain is heard
    try:
        import rclpy

        node = rclpy.create_node("listener_same", context=ros_context)
        spec = spec_for_topic("/empact/measurement")
        got: list[object] = []
        node.create_subscription(ros.carrier_type(m.Measurement), spec.name, got.append,
                                 ros.qos_profile(spec.qos))
        ros_executor.add_node(node)
        spin_until(ros_executor, lambda: len(got) >= 5, timeout_s=20.0, what="messages on the same domain",
                   seen=lambda: len(got))
    finally:
        same.wait(timeout=30)
