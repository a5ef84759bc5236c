"""One bad message does not stop the graph (SPEC §11): NaN, inf, wrongly named joints, values beyond a
physical bound and duplicates on each input topic are rejected, counted and reported on /diagnostics
with topic, sender and count while the run goes on; under ``input_policy: stop`` the lockstep run ends
with one line naming topic and sender. Messages of another run's namespace are never used."""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import pytest
import rclpy
from _graph_harness import NAMESPACE, Graph, graph
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from empact_msgs_py import ros
from empact_msgs_py.lockstep import LockstepError
from empact_msgs_py.types import (
    DiagnosticLevel,
    DiagnosticStatus,
    DriverSignals,
    Measurement,
    SecondaryServoCommand,
    unchecked,
)

pytestmark = pytest.mark.ros

MS = 1_000_000
DURATION_S = 1.2
BAD_AT_NS = 500 * MS
"""The sample the bad answer stands for."""
OLD_NS = 300 * MS
"""The stamp of an injected message: a sample every node has taken by the time it is sent (at 0.5 s)."""
K3_TOPIC = "/empact/slip_controller/command"
K3_SENDER = f"{NAMESPACE}/slip_controller"


def _joint_state(stamp_ns: int, names: list[str], position: list[float], velocity: list[float],
                 effort: list[float]) -> bytes:
    msg = JointState(name=names, position=position, velocity=velocity, effort=effort)
    msg.header.stamp = ros.stamp_from_ns(stamp_ns)
    return bytes(serialize_message(msg))


def _bad_k3(kind: str, stamp_ns: int) -> bytes:
    """K3's answer at ``stamp_ns`` made bad in one way."""
    if kind == "nan":
        return _joint_state(stamp_ns, ["secondary_servo"], [], [], [math.nan])
    if kind == "inf":
        return _joint_state(stamp_ns, ["secondary_servo"], [], [], [math.inf])
    if kind == "joint":
        return _joint_state(stamp_ns, ["primary_servo"], [], [], [0.1])
    if kind == "negative":  # in the servo's range, but K3 never opens the clamping
        return ros.to_cdr(SecondaryServoCommand(stamp_ns=stamp_ns, T=-0.5))
    assert kind == "huge"
    return ros.to_cdr(SecondaryServoCommand(stamp_ns=stamp_ns, T=1e3))


REASON = {"nan": "malformed", "inf": "malformed", "joint": "malformed", "huge": "out of range",
          "negative": "out of range"}
DETAIL = {"nan": "= nan: is not finite", "inf": "= inf: is not finite", "joint": "expected joints",
          "huge": "SecondaryServoCommand.T = 1000.0 outside [0, 0.829]",
          "negative": "SecondaryServoCommand.T = -0.5 outside [0, 0.829]"}


class FakeK3:
    """The slip controller of the run, answering every sample with the settled holding torque, except
    the sample at :data:`BAD_AT_NS`, which it answers with a bad message of ``kind``."""

    def __init__(self, g: Graph, kind: str) -> None:
        self.node = g.add(rclpy.create_node("slip_controller", namespace=NAMESPACE, context=g.context))
        self.pub = ros.create_publisher(self.node, K3_TOPIC)
        self.hold = float(g.plan["presets"]["slip_controller"])
        self.kind = kind
        ros.create_subscription(self.node, "/empact/measurement", self._answer, raw=True)

    def _answer(self, data: bytes) -> None:
        stamp = ros.from_cdr(Measurement, data).stamp_ns
        if stamp == BAD_AT_NS:
            self.pub.publish(_bad_k3(self.kind, stamp))
        else:
            self.pub.publish(ros.to_cdr(SecondaryServoCommand(stamp_ns=stamp, T=self.hold)))


def _reports(statuses: list[tuple[int, DiagnosticStatus]], topic: str, reason: str, sender: str,
             count: int = 1) -> list[tuple[int, DiagnosticStatus]]:
    """The WARN statuses that report ``count`` rejections of ``reason`` on ``topic`` by ``sender``."""
    return [(stamp, s) for stamp, s in statuses
            if s.level == DiagnosticLevel.WARN and f"{reason} {count}" in s.values.get(f"rejected {topic}", "")
            and f"{topic} from {sender}" in s.values.get(f"last rejected {topic}", "")]


@pytest.mark.parametrize("kind", ["nan", "inf", "joint", "huge", "negative"])
def test_a_bad_lockstep_answer_is_held_and_the_run_goes_on(ros_context: Any, kind: str) -> None:
    with graph(ros_context, "disturbance", DURATION_S, without=("slip_controller",)) as g:
        FakeK3(g, kind)
        g.spin()
        assert g.plant.runner.samples_published == round(DURATION_S * 1000)
        for name in ("plant", "velocity_controller"):  # both take K3's command
            got = _reports(g.monitor.of(name), K3_TOPIC, REASON[kind], K3_SENDER)
            assert got, (name, g.monitor.of(name))
            stamp, status = got[0]
            assert stamp == BAD_AT_NS  # the event status, stamped with the sample it concerns
            assert f"{K3_TOPIC} from {K3_SENDER} ({REASON[kind]})" in status.message
            assert DETAIL[kind] in status.values[f"last rejected {K3_TOPIC}"]
        plant_event = _reports(g.monitor.of("plant"), K3_TOPIC, REASON[kind], K3_SENDER)[0][1]
        assert "held for a lockstep answer" in plant_event.message
        # the periodic status at 1 s still counts it
        periodic = [s for stamp, s in g.monitor.of("plant") if stamp == 1000 * MS]
        assert periodic
        assert periodic[-1].values[f"rejected {K3_TOPIC}"] == f"{REASON[kind]} 1"


def test_under_policy_stop_a_bad_answer_ends_the_run_naming_topic_and_sender(ros_context: Any) -> None:
    with graph(ros_context, "disturbance", DURATION_S, without=("slip_controller",),
               plant={"input_policy": "stop"}) as g:
        FakeK3(g, "nan")
        with pytest.raises(LockstepError) as err:
            g.spin()
    text = str(err.value)
    assert "\n" not in text
    assert text.startswith(f"plant: rejected input, policy stop: {K3_TOPIC} from {K3_SENDER} at t = 0.500 s: "
                           "malformed: SecondaryServoCommand.secondary_servo.effort (T) = nan: is not finite")


# -- a bad message from an extra publisher of the run, on every input topic -----------------------------

CONSUMERS = {
    "/empact/measurement": ("ratio_controller", "velocity_controller", "slip_controller", "scenario"),
    "/empact/references": ("ratio_controller", "velocity_controller", "slip_controller"),
    "/empact/ratio_controller/command": ("plant",),
    "/empact/velocity_controller/command": ("plant",),
    "/empact/slip_controller/command": ("plant", "velocity_controller"),
    "/empact/motor_command": ("plant",),
    "/empact/tc_command": ("plant",),
    "/empact/disturbance": ("plant",),
}
"""Who takes each topic in the disturbance scenario's graph (a rig script: one ``scenario`` node)."""

def _message(topic: str, stamp: int, first: float = 0.0, *, bad_name: bool = False) -> bytes:
    """A message of ``topic`` at ``stamp``: every value 0 but the first, ``first``; the first joint (or
    signal) renamed ``bogus`` with ``bad_name``. Built unchecked, serialized as any publisher would."""
    from empact_msgs_py.topics import spec_for_topic

    cls: Any = spec_for_topic(topic).message
    n = len([f for f in dataclasses.fields(cls) if f.name != "stamp_ns"])
    names, position, velocity, effort = unchecked(cls, stamp, [first] + [0.0] * (n - 1)).to_arrays()
    if bad_name:
        names = ["bogus", *names[1:]]
    return _joint_state(stamp, names, position, velocity, effort)


def _injected(topic: str, kind: str, stamp: int) -> bytes:
    if kind == "nan":
        return _message(topic, stamp, math.nan)
    if kind == "inf":
        return _message(topic, stamp, -math.inf)
    if kind == "joint":
        return _message(topic, stamp, bad_name=True)
    if kind == "huge":
        return _message(topic, stamp, 1e6)
    assert kind == "duplicate"
    return _message(topic, stamp)


SERVO_TOPICS = ("/empact/ratio_controller/command", "/empact/velocity_controller/command", K3_TOPIC)


def _plan_injections(topic: str) -> list[tuple[int, str, int]]:
    """(when [ns of the run's sim time], kind, stamp of the message): NaN, inf, a wrong joint name, a
    duplicate and (servo commands) a torque beyond the servo's limit, each for a sample every node of the
    graph has taken by then (all on the 10 ms grid, due for every node)."""
    plan = [(500 * MS, "nan", 300 * MS), (600 * MS, "inf", 310 * MS), (700 * MS, "joint", 320 * MS),
            (800 * MS, "duplicate", 330 * MS)]
    if topic in SERVO_TOPICS:
        plan.append((900 * MS, "huge", 340 * MS))
    return plan


def _injector(g: Graph, topic: str, plan: list[tuple[int, str, int]],
              message: Any = _injected) -> list[int]:
    """An extra publisher of the run on ``topic`` sending ``plan`` as the run reaches each moment."""
    injector = g.add(rclpy.create_node("injector", namespace=NAMESPACE, context=g.context))
    pub = ros.create_publisher(injector, topic)
    sent: list[int] = []
    todo = {when: (kind, stamp) for when, kind, stamp in plan}

    def inject(meas: Measurement) -> None:
        if meas.stamp_ns in todo:
            kind, stamp = todo.pop(meas.stamp_ns)
            pub.publish(message(topic, kind, stamp))
            sent.append(stamp)

    g.monitor.on_measurement.append(inject)
    return sent


@pytest.mark.parametrize("topic", list(CONSUMERS))
def test_injected_bad_messages_are_rejected_counted_and_reported(ros_context: Any, topic: str) -> None:
    plan = _plan_injections(topic)
    with graph(ros_context, "disturbance", DURATION_S) as g:
        sent = _injector(g, topic, plan)
        g.spin()
        assert len(sent) == len(plan)
        assert g.plant.runner.samples_published == round(DURATION_S * 1000)
        sender = f"{NAMESPACE}/injector"
        counts = f"duplicate 1, malformed 3{', out of range 1' if topic in SERVO_TOPICS else ''}"
        for name in CONSUMERS[topic]:
            statuses = g.monitor.of(name)
            # one WARN at once, stamped with the sample the message concerns, naming topic and sender
            first = _reports(statuses, topic, "malformed", sender)
            assert first, (name, [s for s in statuses if s[1].level])
            assert first[0][0] == 300 * MS
            assert f"{topic} from {sender} at t = 0.300 s: malformed: " in first[0][1].values[f"last rejected {topic}"]
            # every kind counted in the status of sim time 1 s
            periodic = [s for stamp, s in statuses if stamp == 1000 * MS]
            assert periodic, name
            assert periodic[-1].values[f"rejected {topic}"] == counts, name
            assert sender in periodic[-1].values[f"last rejected {topic}"]


@pytest.mark.parametrize("topic", ["/empact/references", "/empact/slip_controller/command", "/empact/measurement"])
def test_free_run_keeps_running_through_bad_messages(ros_context: Any, topic: str) -> None:
    """``empact run disturbance --realtime``: NaN, inf, a wrong joint name and a duplicate do not stop it."""
    plan = _plan_injections(topic)
    with graph(ros_context, "disturbance", DURATION_S, lockstep=False) as g:
        sent = _injector(g, topic, plan)
        g.spin()
        assert len(sent) == len(plan)  # every injection moment was reached: the run went on
        assert g.plant.runner.plant.t_ns >= round(DURATION_S * 1e9)
        sender = f"{NAMESPACE}/injector"
        for name in CONSUMERS[topic]:
            statuses = g.monitor.of(name)
            assert _reports(statuses, topic, "malformed", sender), name
            counted = g.nodes[name].guard.counts
            assert counted[(topic, "malformed")] == 3, (name, counted)
            assert counted[(topic, "duplicate")] >= 1, (name, counted)


# -- another run's publishers -------------------------------------------------------------------------


def test_a_second_graph_on_the_domain_is_kept_out(ros_context: Any) -> None:
    """A publisher of another run's namespace answering every sample (what a second graph on the domain
    does) is rejected as foreign, reported at WARN with its full name, and changes nothing in the run."""
    with graph(ros_context, "disturbance", 0.6) as clean:
        clean.spin()
        expected = list(clean.monitor.measurements)
    with graph(ros_context, "disturbance", 0.6) as g:
        other = g.add(rclpy.create_node("slip_controller", namespace="/empact_run_other", context=g.context))
        pubs = {t: ros.create_publisher(other, t) for t in ("/empact/slip_controller/command", "/empact/references")}

        def answer(data: bytes) -> None:
            stamp = ros.from_cdr(Measurement, data).stamp_ns
            pubs["/empact/slip_controller/command"].publish(ros.to_cdr(SecondaryServoCommand(stamp_ns=stamp, T=0.5)))
            if stamp % (10 * MS) == 0:
                pubs["/empact/references"].publish(_message("/empact/references", stamp, 1.0))

        ros.create_subscription(other, "/empact/measurement", answer, raw=True)
        g.spin()
        assert g.monitor.measurements == expected  # bit for bit the clean run
        for topic, names in (("/empact/slip_controller/command", ("plant", "velocity_controller")),
                             ("/empact/references", ("ratio_controller", "velocity_controller", "slip_controller"))):
            for name in names:
                statuses = g.monitor.of(name)
                assert [s for _, s in statuses if s.level == DiagnosticLevel.WARN
                        and f"{topic} from /empact_run_other/slip_controller at t = " in s.values.get(
                            f"last rejected {topic}", "")], (name, topic)
        assert g.nodes["plant"].guard.counts[("/empact/slip_controller/command", "foreign")] >= 500


def test_a_node_in_the_root_namespace_accepts_every_sender(ros_context: Any) -> None:
    """Users' own harnesses run the nodes in ``/``: a publisher of any namespace is heard."""
    with graph(ros_context, "disturbance", 0.3, namespace="/") as g:
        injector = g.add(rclpy.create_node("injector", namespace="/elsewhere", context=g.context))
        pub = ros.create_publisher(injector, "/empact/tc_command")
        sent: list[int] = []

        def inject(meas: Measurement) -> None:
            if meas.stamp_ns == 200 * MS and not sent:
                pub.publish(_message("/empact/tc_command", 100 * MS))  # a duplicate: heard, so rejected as one
                sent.append(1)

        g.monitor.on_measurement.append(inject)
        g.spin()
        counts = g.plant.guard.counts
        assert counts == {("/empact/tc_command", "duplicate"): 1}, counts


# -- the driver and strategy nodes (a drive cycle) ---------------------------------------------------------


def _drive_cycle_message(topic: str, kind: str, stamp: int) -> bytes:
    if topic == "/empact/driver" and kind == "huge":  # the throttle position beyond its 0…1
        return ros.to_cdr(DriverSignals(stamp_ns=stamp, v_ref=0.0, v=0.0, throttle=7.0, T_e_demand=0.0,
                                        T_brake=0.0, T_e=0.0, omega_e=80.0, a_brake=0.0))
    return _injected(topic, kind, stamp)


@pytest.mark.parametrize(("topic", "consumers", "counts"), [
    ("/empact/driver", ("strategy",), "duplicate 1, malformed 3, out of range 1"),
    ("/empact/references", ("driver",), "duplicate 1, malformed 3"),
    ("/empact/measurement", ("driver", "strategy"), "duplicate 1, malformed 3")])
def test_the_drive_cycle_nodes_reject_count_and_report(ros_context: Any, topic: str, consumers: tuple[str, ...],
                                                       counts: str) -> None:
    plan = _plan_injections(topic)
    if topic == "/empact/driver":
        plan.append((900 * MS, "huge", 340 * MS))
    with graph(ros_context, "ftp72", DURATION_S) as g:
        sent = _injector(g, topic, plan, _drive_cycle_message)
        g.spin()
        assert len(sent) == len(plan)
        assert g.plant.runner.samples_published == round(DURATION_S * 1000)
        for name in consumers:
            statuses = g.monitor.of(name)
            assert _reports(statuses, topic, "malformed", f"{NAMESPACE}/injector"), statuses
            periodic = [s for stamp, s in statuses if stamp == 1000 * MS]
            assert periodic[-1].values[f"rejected {topic}"] == counts, name
            if topic == "/empact/driver":
                assert "DriverSignals.throttle = 7.0 outside [0, 1]" in periodic[-1].values[f"last rejected {topic}"]


# -- a controller on its own: held, then safe ---------------------------------------------------------


def test_held_measurements_turn_into_the_safe_torque_after_watchdog_periods(ros_context: Any, ros_executor: Any
                                                                             ) -> None:
    """Bad measurements are answered from the last good one until the watchdog's ``watchdog_periods``
    have passed without a fresh one; then the safe torque goes out, until ``watchdog_recover`` good ones."""
    from test_ros_controller_params import _meas, _refs, _run

    from empact_control.nodes import ratio_controller

    node = ratio_controller.make_node(ros_context, watchdog_periods=5, watchdog_recover=2)
    rig = _run(ros_executor, node, "ratio_controller", samples=2)
    raw = rig.pub["/empact/measurement"]

    def answer(data: bytes, n: int) -> float:
        raw.publish(data)
        deadline = time.monotonic() + 5.0
        while len(rig.commands) < n and time.monotonic() < deadline:
            ros_executor.spin_once(timeout_sec=0.01)
        assert len(rig.commands) == n, rig.commands
        return float(rig.commands[-1].T)

    held = [answer(_message("/empact/measurement", k * MS, math.nan), k + 1) for k in range(2, 7)]
    assert all(t != 0.0 for t in held)  # K1 acts on the held measurement (θ_mp,ref = 1 rad)
    assert not node.watchdog.tripped
    assert answer(_message("/empact/measurement", 7 * MS, math.nan), 8) == 0.0  # 6 ms without a fresh one
    assert node.watchdog.tripped
    assert node.mode()[1] == "safe: no measurement for 6.0 ms (limit 5.0 ms)"
    assert [c.stamp_ns for c in rig.commands] == [k * MS for k in range(8)]  # one answer per sample
    # the first fresh one closes the gap of 7 ms (still safe); watchdog_recover = 2 more: on again
    assert [answer(ros.to_cdr(_meas(k * MS)), k + 1) for k in (8, 9)] == [0.0, 0.0]
    rig.send("/empact/references", _refs(10 * MS))  # 10 ms: a sample of the references too
    answer(ros.to_cdr(_meas(10 * MS)), 11)
    assert not node.watchdog.tripped
    assert answer(ros.to_cdr(_meas(11 * MS)), 12) != 0.0  # bumplessly from the safe torque
    assert node.guard.counts == {("/empact/measurement", "malformed"): 6}
