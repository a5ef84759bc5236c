"""The recorder node in-process on an isolated domain: thousands of messages at high rate, none lost, in order."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_ws_bag_samples import MS, command, measurement, references

from empact_msgs_py import ros
from empact_msgs_py.topics import QosKind, spec_for_topic
from empact_ws.bag import bag_info, read_bag
from empact_ws.testing import spin_until

pytestmark = pytest.mark.ros

N = 3000


def test_recorder_keeps_every_message_in_order(ros_context: Any, tmp_path: Path) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from empact_msgs_py.types import DiagnosticLevel, Diagnostics, DiagnosticStatus
    from empact_ws.nodes.recorder_node import RecorderNode

    recorder = RecorderNode(bag=tmp_path / "bag", context=ros_context, extra_topics=["/extra/joints"],
                            custom_data={"empact.config": "rig-p2"})
    source = Node("source", context=ros_context)
    topics = ("/empact/measurement", "/empact/ratio_controller/command", "/empact/references", "/extra/joints")
    pubs = {t: source.create_publisher(JointState, t, ros.qos_profile(QosKind.STREAM)) for t in topics}
    diag_pub = ros.create_publisher(source, "/diagnostics")
    heard: list[Any] = []
    source.create_subscription(DiagnosticArray, "/diagnostics", heard.append, ros.qos_profile(QosKind.DIAGNOSTICS))

    def status(k: int, name: str) -> Any:
        st = DiagnosticStatus(name=name, level=DiagnosticLevel.OK, message="ok", values={"k": str(k)})
        return ros.to_msg(Diagnostics(stamp_ns=k * MS, status=(st,)))
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    executor.add_node(source)
    spin_until(executor, lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()), timeout_s=10,
               what="the recorder's subscriptions to match")

    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.01)

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    meas_msgs = [ros.to_msg(measurement(k)) for k in range(N)]
    cmd_msgs = [ros.to_msg(command(k, 0.001 * k)) for k in range(N)]
    t0 = time.perf_counter()
    try:
        for k in range(N):
            pubs["/empact/measurement"].publish(meas_msgs[k])
            pubs["/empact/ratio_controller/command"].publish(cmd_msgs[k])
            if k % 10 == 0:
                pubs["/empact/references"].publish(ros.to_msg(references(k)))
            if k == 5:
                pubs["/extra/joints"].publish(JointState(name=["x"], position=[1.0]))
            if k % 1000 == 0:  # two nodes reporting at one stamp, in either order: recorded sorted
                for name in (("b_node", "a_node") if k % 2000 else ("a_node", "b_node")):
                    diag_pub.publish(status(k, name))
            # flow control as in lockstep: never more than a few hundred samples ahead of the recorder
            while k - recorder.stats().messages["/empact/measurement"] > 500:
                time.sleep(0.0005)
        rate = 2 * N / (time.perf_counter() - t0)
        deadline = time.monotonic() + 20
        while recorder.stats().messages["/empact/measurement"] < N and time.monotonic() < deadline:
            time.sleep(0.01)
        deadline = time.monotonic() + 3  # the recorder's 1 Hz report reaches /diagnostics
        while not any(st.name == "recorder" for m in heard for st in m.status) and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        stop.set()
        spinner.join(timeout=5)
    executor.remove_node(recorder)
    executor.remove_node(source)
    stats = recorder.close()
    recorder.destroy_node()
    source.destroy_node()
    executor.shutdown(timeout_sec=1.0)

    assert stats.messages["/empact/measurement"] == N
    assert stats.messages["/empact/ratio_controller/command"] == N
    assert stats.messages["/empact/references"] == N // 10
    assert rate > 500, f"published only {rate:.0f} msg/s"
    log = read_bag(tmp_path / "bag", require=["/empact/measurement"])
    np.testing.assert_array_equal(log["/empact/measurement"]["stamp_ns"], np.arange(N) * MS)
    np.testing.assert_array_equal(log["/empact/measurement"]["theta_mp"], [measurement(k).theta_mp for k in range(N)])
    np.testing.assert_allclose(log["/empact/ratio_controller/command"]["T"], 0.001 * np.arange(N))
    np.testing.assert_array_equal(log["/empact/references"]["stamp_ns"], np.arange(0, N, 10) * MS)
    info = bag_info(tmp_path / "bag")
    assert info.topics["/extra/joints"] == ("sensor_msgs/msg/JointState", 1)
    assert info.custom_data == {"empact.config": "rig-p2"}
    mine = [st for m in heard for st in m.status if st.name == "recorder"]
    assert mine, "the recorder's own 1 Hz report is on /diagnostics"
    assert int({kv.key: kv.value for kv in mine[-1].values}["/empact/measurement"]) <= N
    diag = log["/diagnostics"]
    # its own report describes the file (wall-clock flushes) and is not recorded; the others are, in
    # (stamp, bytes) order whatever order they arrived in
    assert list(diag["name"]) == ["a_node", "b_node"] * 3
    np.testing.assert_array_equal(diag["stamp_ns"], np.repeat([0, 1000, 2000], 2) * MS)
    assert spec_for_topic("/empact/measurement").qos is QosKind.STREAM


def _start_recorder(bag: Path) -> Any:
    import os
    import subprocess
    import sys

    return subprocess.Popen([sys.executable, "-m", "empact_ws.nodes.recorder_node", "--ros-args", "-p",
                             f"bag:={bag}", "-p", "config:=rig-p2"], env=dict(os.environ),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _wait_for(cond: Any, what: str, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.05)


def test_recorder_process_sigint_closes_the_bag(tmp_path: Path) -> None:
    import signal

    proc = _start_recorder(tmp_path / "bag")
    try:
        _wait_for((tmp_path / "bag" / "bag.mcap").exists, "the recorder to open its bag")
        time.sleep(1.5)  # one 1 Hz report on /diagnostics
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    assert "bag closed" in out
    info = bag_info(tmp_path / "bag")
    assert info.custom_data["empact.config"] == "rig-p2"
    assert info.topics["/diagnostics"][1] == 0  # its own report is not recorded: it describes the file


def test_recorder_process_sigkill_loses_nothing_flushed(ros_context: Any, tmp_path: Path) -> None:
    import signal

    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from empact_ws.bag import recover

    proc = _start_recorder(tmp_path / "bag")
    node = Node("kill_source", context=ros_context)
    try:
        pub = node.create_publisher(JointState, "/empact/measurement", ros.qos_profile(QosKind.STREAM))
        _wait_for(lambda: pub.get_subscription_count() >= 1, "the recorder process to subscribe")
        for k in range(500):
            pub.publish(ros.to_msg(measurement(k)))
            time.sleep(0.0005)
        time.sleep(2.5)  # > one report period: the recorder has flushed everything it received
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    report = recover(tmp_path / "bag")
    assert report.messages["/empact/measurement"] == 500
    log = read_bag(tmp_path / "bag")
    np.testing.assert_array_equal(log["/empact/measurement"]["stamp_ns"], np.arange(500) * MS)
