"""The controller nodes' ROS parameters, /diagnostics and watchdog, on the test process's own domain.

Parameters: every ControllerConfig field is a typed, read-only ROS parameter whose descriptor (description,
range) is its schema entry's; a ``--params-file`` sets them over the ``controller_params`` file; an unknown
name or a bad value stops the node with one line.
Diagnostics: the mode is the message, the gains are values. Watchdog: a stopped input trips it without
an extra command; it recovers after ``watchdog_recover`` fresh samples.
"""

from __future__ import annotations

import dataclasses
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from empact_control.config import SCHEMA, ControllerConfig
from empact_control.errors import ConfigError
from empact_control.nodes import ratio_controller, slip_controller, velocity_controller
from empact_control.nodes.controller_node import ControllerNode
from empact_control.nodes.parameters import field_descriptions, field_kinds, field_ranges
from empact_msgs_py import ros
from empact_msgs_py.types import (
    DiagnosticLevel,
    Diagnostics,
    Measurement,
    PrimaryServoCommand,
    References,
    SecondaryServoCommand,
    ShiftMode,
)
from empact_ws.testing import spin_until

pytestmark = pytest.mark.ros

MS = 1_000_000
NODES = {"ratio_controller": ratio_controller, "velocity_controller": velocity_controller,
         "slip_controller": slip_controller}
COMMANDS = {"ratio_controller": ("/empact/ratio_controller/command", PrimaryServoCommand),
            "velocity_controller": ("/empact/velocity_controller/command", SecondaryServoCommand),
            "slip_controller": ("/empact/slip_controller/command", SecondaryServoCommand)}
GAINS = {"ratio_controller": ("k1_gain", "k1_velocity_ff", "k1_velocity_ff_up", "k1_accel_ff", "k1_stop_release",
                              "k1_stop_push"),
         "velocity_controller": ("k2_gain", "k2_clamping_compliance"),
         "slip_controller": ("k3_gain", "g_K3", "k3_gain_scheduled", "strategy")}
ROS_TYPES = {float: Parameter.Type.DOUBLE, int: Parameter.Type.INTEGER, bool: Parameter.Type.BOOL,
             str: Parameter.Type.STRING, tuple: Parameter.Type.DOUBLE_ARRAY}


def _meas(stamp_ns: int) -> Measurement:
    vals = dict.fromkeys((f.name for f in dataclasses.fields(Measurement) if f.name != "stamp_ns"), 0.0)
    vals.update(omega_p=200.0, omega_s=200.0, omega_d=200.0)
    return Measurement(stamp_ns=stamp_ns, **vals)


def _refs(stamp_ns: int) -> References:
    return References(stamp_ns=stamp_ns, r_g_ref=1.0, x_p_dot_ref=0.0, theta_mp_ref=1.0, nu_ref=0.008,
                      T_p_est=50.0, T_ice=50.0, tc_locked=True, shift_mode=ShiftMode.NORMAL)


class Rig(Node):
    """Plays plant and strategy: sends measurements and references, records commands and /diagnostics."""

    def __init__(self, context: Any, topic: str, cls: Any) -> None:
        super().__init__("test_rig", context=context)
        self.pub = {t: ros.create_publisher(self, t) for t in ("/empact/measurement", "/empact/references")}
        self.commands: list[Any] = []
        self.diagnostics: list[Any] = []
        ros.create_subscription(self, topic, lambda msg: self.commands.append(ros.from_msg(cls, msg)))
        ros.create_subscription(self, "/diagnostics", lambda msg: self.diagnostics.extend(
            ros.from_msg(Diagnostics, msg).status))

    def send(self, topic: str, obj: Any) -> None:
        self.pub[topic].publish(ros.to_msg(obj))


@pytest.fixture
def with_args(ros_domain: int) -> Iterator[Any]:
    """``with_args(*ros_args)``: a context initialised with ``--ros-args *ros_args`` on the test's domain."""
    contexts: list[Any] = []

    def make(*ros_args: str) -> Any:
        context = rclpy.Context()
        rclpy.init(args=["test", "--ros-args", *ros_args], context=context, domain_id=ros_domain)
        contexts.append(context)
        return context

    yield make
    for context in contexts:
        rclpy.try_shutdown(context=context)


def _write(path: Path, data: dict[str, Any]) -> str:
    path.write_text(yaml.safe_dump(data))
    return str(path)


def _answered(rig: Rig, n: int) -> Callable[[], bool]:
    """Whether ``rig`` holds ``n`` commands."""
    return lambda: len(rig.commands) == n


def _run(executor: Any, node: ControllerNode, name: str, samples: int = 1) -> Rig:
    """Bring up a rig next to ``node``, answer sample 0 (with its references), then ``samples - 1`` more."""
    topic, cls = COMMANDS[name]
    rig = Rig(node.context, topic, cls)
    executor.add_node(node)
    executor.add_node(rig)
    spin_until(executor, lambda: all(p.get_subscription_count() > 0 for p in rig.pub.values())
               and node.pub.get_subscription_count() > 0, timeout_s=10.0, what="discovery")
    rig.send("/empact/references", _refs(0))
    for k in range(samples):
        rig.send("/empact/measurement", _meas(k * MS))
        spin_until(executor, _answered(rig, k + 1), timeout_s=5.0, what=f"answer to {k} ms",
                   seen=lambda: rig.commands)
    return rig


def test_every_config_field_is_a_typed_read_only_parameter(ros_context: Any) -> None:
    node = ratio_controller.make_node(ros_context, k1_gain=1, schedule_slip=[1, 2, 3, 4, 5])  # ints: coerced
    try:
        default, docs = ControllerConfig(), field_descriptions()
        for name, kind in field_kinds().items():
            param = node.get_parameter(name)
            assert param.type_ == ROS_TYPES[kind], name
            descriptor = node.describe_parameter(name)
            assert descriptor.read_only, name
            assert descriptor.description.startswith(SCHEMA[name].description), name
            assert descriptor.description == f"{docs[name]} Read-only: the controller is built at start.", name
            assert SCHEMA[name].provenance_text() in descriptor.description, name
            ranges = [(r.from_value, r.to_value) for r in descriptor.floating_point_range]
            assert ranges == ([field_ranges()[name]] if name in field_ranges() else []), name
            if name not in ("k1_gain", "schedule_slip"):
                expected = getattr(default, name)
                assert param.value == (list(expected) if kind is tuple else expected), name
        assert node.get_parameter("k1_gain").value == 1.0
        assert node.cfg.k1_gain == 1.0
        assert node.cfg.schedule_slip == (1.0, 2.0, 3.0, 4.0, 5.0)
        assert "Nyquist" not in node.describe_parameter("k3_gain").description  # its own entry
        assert "K3 integral gain" in node.describe_parameter("k3_gain").description
        assert field_ranges()["carry_factor"] == (0.0, math.inf)  # gt_eq<> 0: a ROS range, open above
        assert "k2_gain" not in field_ranges()  # gt<> 0 is strict; ROS ranges are inclusive
        assert not node.set_parameters([Parameter("k1_gain", value=2.0)])[0].successful  # read-only
        assert node.set_parameters([Parameter("stale_after_s", value=0.5)])[0].successful
        assert node.stale_after_s == 0.5
    finally:
        node.destroy_node()


def test_params_file_sets_gain_and_strategy_over_the_controller_params_file(with_args: Any, tmp_path: Path) -> None:
    cfg_file = _write(tmp_path / "controller.yaml", {"k3_gain": 200.0, "k3_zero_hz": 7.0})
    params = _write(tmp_path / "params.yaml", {"slip_controller": {"ros__parameters": {
        "controller_params": cfg_file, "k3_gain": 250, "strategy": "none", "watchdog_recover": 3}}})
    context = with_args("--params-file", params)
    node = slip_controller.make_node(context)
    executor = SingleThreadedExecutor(context=context)
    try:
        assert (node.cfg.k3_gain, node.cfg.k3_zero_hz, node.cfg.strategy) == (250.0, 7.0, "none")
        assert node.cfg.watchdog_recover == node.watchdog.recover == 3
        assert node.get_parameter("k3_gain").value == 250.0  # the params file over controller_params
        assert node.get_parameter("k3_zero_hz").value == 7.0  # controller_params over the default
        assert node.core.switch.cfg.strategy == "none"  # the core was built from it
        _run(executor, node, "slip_controller")
        status = node.diagnostic_status()
        assert status.level == DiagnosticLevel.OK
        assert status.values["switching"] == "on (no switching)"  # strategy none: K3's switching reason
        assert status.message == status.values["mode"]
        assert status.message in ("on (no switching)", "on (no switching); saturated")
        assert status.values["k3_gain"] == "250"
        assert status.values["strategy"] == "none"
        g = node.core.gain
        assert status.values["g_K3"] == f"{g:.6g}"
        assert status.values["k3_gain_scheduled"] == f"{250.0 * g:.6g}"
    finally:
        for n in list(executor.get_nodes()):
            executor.remove_node(n)
            n.destroy_node()
        executor.shutdown(timeout_sec=1.0)


@pytest.mark.parametrize(("overrides", "key", "problem"), [
    ({"strategy": "bogus"}, "strategy", "must be one of"),
    ({"k2_gain": -1.0}, "k2_gain", "must be > 0"),
    ({"k2_gian": 1.0}, "k2_gian", "unknown parameter (did you mean k2_gain?)"),
    ({"preset_T": "abc"}, "preset_T", "must be a finite number"),
    ({"watchdog_periods": 2.5}, "watchdog_periods", "must be an integer"),
    ({"stale_after_s": 0.0}, "stale_after_s", "must be in [0.001, 3600]"),
    ({"schedule_low": [1.0]}, "schedule_low", "finite gains > 0"),
    ({"carry_factor": -0.5}, "carry_factor", "must be >= 0 (0 = no floor)"),  # the schema's words, not the range's
    ({"k3_pole_hz": 600.0}, "k3_pole_hz", "must be below the Nyquist frequency 500.0 Hz"),
])
def test_a_bad_parameter_names_the_node_and_the_key(ros_context: Any, overrides: dict[str, Any], key: str,
                                                     problem: str) -> None:
    with pytest.raises(ConfigError, match=f"velocity_controller.{key} ") as err:
        velocity_controller.make_node(ros_context, **overrides)
    assert problem in str(err.value)
    assert "\n" not in str(err.value)


def _node_process(name: str, *ros_args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", f"empact_control.nodes.{name}", "--ros-args", *ros_args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ))


@pytest.mark.parametrize(("params", "ros_args", "key", "value"), [
    ({"strategy": "bogus"}, (), "slip_controller.strategy", "'bogus'"),
    ({"k3_gian": 250.0}, (), "slip_controller.k3_gian", "250.0"),
    ({}, ("-p", "preset_T:=abc"), "slip_controller.preset_T", "'abc'"),
    ({}, ("-p", "stale_after_s:=0.0"), "slip_controller.stale_after_s", "0.0"),
])
def test_the_executable_stops_with_one_line(tmp_path: Path, params: dict[str, Any], ros_args: tuple[str, ...],
                                            key: str, value: str) -> None:
    path = _write(tmp_path / "params.yaml", {"/**": {"ros__parameters": {"config": "rig-p2", **params}}})
    proc = _node_process("slip_controller", "--params-file", path, *ros_args)
    _, err = proc.communicate(timeout=30.0)
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 1, err
    assert len(lines) == 1, err
    assert f"{key} = {value}: " in lines[0]


def test_the_executable_takes_its_gains_from_the_params_file(ros_context: Any, ros_executor: Any,
                                                             tmp_path: Path) -> None:
    path = _write(tmp_path / "params.yaml", {"ratio_controller": {"ros__parameters": {"k1_gain": 0.25}}})
    listener = rclpy.create_node("diagnostics_listener", context=ros_context)
    got: list[Any] = []
    ros.create_subscription(listener, "/diagnostics", lambda msg: got.extend(
        s for s in ros.from_msg(Diagnostics, msg).status if s.name == "ratio_controller"))
    ros_executor.add_node(listener)
    proc = _node_process("ratio_controller", "--params-file", path)
    try:
        spin_until(ros_executor, lambda: bool(got) or proc.poll() is not None, timeout_s=20.0,
                   what="the node's /diagnostics")
        assert got, proc.communicate()[1]
        status = got[0]
        assert status.values["k1_gain"] == "0.25"
        assert status.level == DiagnosticLevel.OK
        assert status.message == status.values["mode"] == "waiting for the first measurement"
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=10.0)
    assert proc.returncode == 0, err


@pytest.mark.parametrize("name", list(NODES))
def test_diagnostics_carry_the_gains_and_the_mode(ros_context: Any, ros_executor: Any, name: str) -> None:
    node = NODES[name].make_node(ros_context)
    rig = _run(ros_executor, node, name)
    spin_until(ros_executor, lambda: any(s.name == name for s in rig.diagnostics), timeout_s=3.0,
               what="/diagnostics")
    status = next(s for s in rig.diagnostics if s.name == name)
    assert status.level == DiagnosticLevel.OK
    assert status.message == status.values["mode"]
    assert status.message != "ok"
    for key in GAINS[name]:
        assert key in status.values, key
    cfg = node.cfg
    if name == "ratio_controller":
        assert status.values["k1_gain"] == f"{cfg.k1_gain:.6g}"
        assert status.message in ("on", "saturated")
    elif name == "velocity_controller":
        assert status.values["k2_gain"] == f"{cfg.k2_gain:.6g}"
        assert status.message in ("on", "saturated")
    else:
        assert status.values["k3_gain"] == f"{cfg.k3_gain:.6g}"
        assert status.values["g_K3"] == f"{node.core.gain:.6g}"
        # the first sample's ν̂ (θ_mp = θ_ms = 0) is far off ν_ref, so K3 may answer at its limit
        assert status.message.startswith(status.values["switching"]) or status.message == "saturated"
    assert status.values["answered"] == "1"
    assert (status.values["watchdog_periods"], status.values["watchdog_recover"]) == ("5", "10")


def test_no_references_yet_is_a_safe_mode(ros_context: Any, ros_executor: Any) -> None:
    node = ratio_controller.make_node(ros_context, references_rate_hz=1.0)  # sample 1 ms is not due
    topic, cls = COMMANDS["ratio_controller"]
    rig = Rig(ros_context, topic, cls)
    ros_executor.add_node(node)
    ros_executor.add_node(rig)
    spin_until(ros_executor, lambda: rig.pub["/empact/measurement"].get_subscription_count() > 0
               and node.pub.get_subscription_count() > 0, timeout_s=10.0, what="discovery")
    rig.send("/empact/measurement", _meas(MS))
    spin_until(ros_executor, lambda: len(rig.commands) == 1, timeout_s=5.0, what="the safe answer")
    assert rig.commands[0].T == 0.0
    status = node.diagnostic_status()
    assert (status.level, status.message) == (DiagnosticLevel.WARN, "safe: no references yet")


def test_watchdog_trips_without_an_extra_command_and_recovers_after_watchdog_recover(
        ros_context: Any, ros_executor: Any) -> None:
    node = ratio_controller.make_node(ros_context, stale_after_s=0.2, watchdog_recover=3)
    rig = _run(ros_executor, node, "ratio_controller", samples=2)
    healthy = rig.commands[-1].T
    assert healthy != 0.0  # θ_mp,ref = 1 rad: K1 acts; its safe torque is 0

    end = time.monotonic() + 0.6  # the input stops for 3 × stale_after_s of wall time
    while time.monotonic() < end:
        ros_executor.spin_once(timeout_sec=0.02)
    assert node.watchdog.tripped
    assert node.watchdog.trips == 1
    level, mode = node.mode()
    assert level == DiagnosticLevel.WARN
    assert mode.startswith("safe: stale measurement: none for ")
    assert "of wall time (stale_after_s 0.2 s)" in mode
    assert any(s.level == DiagnosticLevel.WARN and s.message == mode for s in rig.diagnostics)  # at the trip
    assert [c.stamp_ns for c in rig.commands] == [0, MS]  # nothing published for an answered sample

    for k in range(2, 5):  # watchdog_recover = 3 fresh samples: the first two safe, the third on again
        rig.send("/empact/measurement", _meas(k * MS))
        spin_until(ros_executor, _answered(rig, k + 1), timeout_s=5.0, what=f"answer to {k} ms")
        assert rig.commands[-1].stamp_ns == k * MS
        assert node.watchdog.tripped == (k < 4)
    assert [c.T for c in rig.commands[2:4]] == [0.0, 0.0]
    assert not node.core.in_safe  # K1 on again, bumplessly from its safe torque 0
    assert node.mode()[0] == DiagnosticLevel.OK
    rig.send("/empact/measurement", _meas(5 * MS))
    spin_until(ros_executor, lambda: len(rig.commands) == 6, timeout_s=5.0, what="answer to 5 ms")
    assert rig.commands[-1].T != 0.0

    rig.send("/empact/measurement", _meas(11 * MS))  # a gap of 6 samples > watchdog_periods = 5
    spin_until(ros_executor, lambda: len(rig.commands) == 7, timeout_s=5.0, what="answer to 11 ms")
    assert rig.commands[-1].T == 0.0
    assert node.watchdog.trips == 2
    assert node.mode()[1].startswith("safe: missing measurements: gap of 6.0 ms")
