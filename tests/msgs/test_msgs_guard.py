"""The input guard and the diagnostics schedule, without ROS: what a node does with a bad message."""

from __future__ import annotations

import math
import time

import pytest

from empact_msgs_py.errors import MessageError
from empact_msgs_py.guard import REASONS, InputError, InputGuard, Policy, Verdict, servo_bounds
from empact_msgs_py.lockstep import DiagnosticsSchedule, LockstepError
from empact_msgs_py.ros import is_foreign, namespace_of
from empact_msgs_py.types import SecondaryServoCommand

TOPIC = "/empact/slip_controller/command"
K3 = "/empact_run_1/slip_controller"
MS = 1_000_000


def _guard(policy: Policy = Policy.HOLD) -> InputGuard:
    return InputGuard("velocity_controller", policy=policy, bounds={TOPIC: servo_bounds(0.829)})


def _cmd(stamp_ns: int, T: float) -> SecondaryServoCommand:
    return SecondaryServoCommand(stamp_ns=stamp_ns, T=T)


def _nan(stamp_ns: int) -> MessageError:
    """What parsing a NaN command raises (the stamp is still readable from the header)."""
    try:
        SecondaryServoCommand.from_arrays(stamp_ns, ["secondary_servo"], [], [], [math.nan])
    except MessageError as exc:
        return exc
    raise AssertionError("a NaN command was accepted")


def test_good_messages_are_accepted_and_remembered() -> None:
    guard = _guard()
    for k in range(3):
        d = guard.check(TOPIC, _cmd(k * MS, 0.1 * k), stamp_ns=k * MS, sender=K3)
        assert d.verdict is Verdict.ACCEPT
        assert d.message == _cmd(k * MS, 0.1 * k)
    assert guard.rejected() == 0
    assert guard.diagnostic_values() == {}
    assert guard.summary() == ""


def test_a_nan_of_a_new_sample_holds_the_last_good_value_and_is_counted() -> None:
    guard = _guard()
    guard.check(TOPIC, _cmd(0, 0.3), stamp_ns=0, sender=K3)
    d = guard.check(TOPIC, _nan(MS), stamp_ns=MS, sender=K3)
    assert d.verdict is Verdict.HOLD
    assert d.held == _cmd(0, 0.3)
    assert d.rejection is not None
    assert (d.rejection.topic, d.rejection.sender, d.rejection.reason, d.rejection.stamp_ns) == (
        TOPIC, K3, "malformed", MS)
    assert "is not finite" in d.rejection.detail
    assert guard.counts == {(TOPIC, "malformed"): 1}
    # the held value stands for 1 ms: a second message for it is a duplicate
    again = guard.check(TOPIC, _cmd(MS, 0.2), stamp_ns=MS, sender=K3)
    assert again.verdict is Verdict.DROP
    assert again.rejection is not None
    assert again.rejection.reason == "duplicate"
    values = guard.diagnostic_values()
    assert values[f"rejected {TOPIC}"] == "duplicate 1, malformed 1"
    assert values[f"last rejected {TOPIC}"].startswith(f"{TOPIC} from {K3} at t = 0.001 s: duplicate")


def test_a_torque_beyond_the_servo_limit_is_out_of_range_with_value_and_bound() -> None:
    guard = _guard()
    d = guard.check(TOPIC, _cmd(0, 1e6), stamp_ns=0, sender=K3)
    assert d.verdict is Verdict.HOLD
    assert d.held is None  # no good value yet: the consumer's own "none yet" applies
    assert d.rejection is not None
    assert d.rejection.reason == "out of range"
    assert d.rejection.detail == "SecondaryServoCommand.T = 1000000.0 outside [-0.829, 0.829]"
    assert guard.check(TOPIC, _cmd(MS, -0.829), stamp_ns=MS, sender=K3).verdict is Verdict.ACCEPT  # at the limit


def test_duplicates_and_older_stamps_are_dropped_not_fatal() -> None:
    guard = _guard(Policy.STOP)  # not even under stop: there is nothing to answer
    guard.check(TOPIC, _cmd(2 * MS, 0.1), stamp_ns=2 * MS, sender=K3)
    assert guard.check(TOPIC, _cmd(2 * MS, 0.1), stamp_ns=2 * MS, sender=K3).verdict is Verdict.DROP
    assert guard.check(TOPIC, _cmd(MS, 0.1), stamp_ns=MS, sender=K3).verdict is Verdict.DROP
    assert guard.check(TOPIC, _nan(MS), stamp_ns=MS, sender=K3).verdict is Verdict.DROP  # old and bad
    assert guard.counts == {(TOPIC, "duplicate"): 2, (TOPIC, "malformed"): 1}
    assert guard.last_rejection[TOPIC].detail.endswith("is not finite")
    guard.check(TOPIC, _cmd(MS, 0.1), stamp_ns=MS, sender=K3)
    assert guard.last_rejection[TOPIC].detail == "stamp 1000000 ns: sample already taken (latest 2000000 ns)"


def test_an_unreadable_stamp_is_dropped() -> None:
    guard = _guard(Policy.STOP)
    d = guard.check(TOPIC, _nan(0), stamp_ns=None, sender=K3)
    assert d.verdict is Verdict.DROP
    assert d.rejection is not None
    assert str(d.rejection).startswith(f"{TOPIC} from {K3}: malformed: ")


def test_policy_stop_names_topic_and_sender_in_one_line() -> None:
    guard = _guard(Policy.STOP)
    d = guard.check(TOPIC, _nan(0), stamp_ns=0, sender=K3)
    assert d.verdict is Verdict.STOP
    err = guard.error(d)
    assert isinstance(err, InputError)
    assert isinstance(err, LockstepError)
    text = str(err)
    assert "\n" not in text
    assert text.startswith(f"velocity_controller: rejected input, policy stop: {TOPIC} from {K3} at t = 0.000 s: "
                           "malformed: SecondaryServoCommand.secondary_servo.effort (T) = nan: is not finite")


def test_a_foreign_message_is_never_held_and_never_stops() -> None:
    guard = _guard(Policy.STOP)
    d = guard.check(TOPIC, _cmd(0, 0.1), stamp_ns=0, sender="/empact_run_2/slip_controller", foreign=True)
    assert d.verdict is Verdict.DROP
    assert d.rejection is not None
    assert d.rejection.reason == "foreign"
    # ours for the same stamp is still taken
    assert guard.check(TOPIC, _cmd(0, 0.2), stamp_ns=0, sender=K3).verdict is Verdict.ACCEPT
    assert guard.summary() == f"rejected 1 input(s): {TOPIC} from /empact_run_2/slip_controller (foreign)"


def test_expected_stamp_rejects_an_answer_to_another_sample() -> None:
    guard = _guard()
    d = guard.check(TOPIC, _cmd(5 * MS, 0.1), stamp_ns=5 * MS, sender=K3, expected_ns=3 * MS)
    assert d.verdict is Verdict.DROP
    assert d.rejection is not None
    assert (d.rejection.reason, d.rejection.detail) == ("out of step", "stamp 5000000 ns, the node is at 3000000 ns")
    # a bad answer to another sample is not held for the current one
    assert guard.check(TOPIC, _nan(4 * MS), stamp_ns=4 * MS, sender=K3, expected_ns=3 * MS).verdict is Verdict.DROP
    assert guard.check(TOPIC, _nan(3 * MS), stamp_ns=3 * MS, sender=K3, expected_ns=3 * MS).verdict is Verdict.HOLD
    assert guard.check(TOPIC, _cmd(4 * MS, 0.1), stamp_ns=4 * MS, sender=K3, expected_ns=-1).verdict is Verdict.DROP


def test_each_new_kind_of_rejection_is_reported_once() -> None:
    guard = _guard()
    guard.check(TOPIC, _nan(0), stamp_ns=0, sender=K3)
    assert [r.reason for r in guard.take_new()] == ["malformed"]
    guard.check(TOPIC, _nan(MS), stamp_ns=MS, sender=K3)
    assert guard.take_new() == []
    guard.check(TOPIC, _cmd(MS, 0.1), stamp_ns=MS, sender=K3)
    assert [r.reason for r in guard.take_new()] == ["duplicate"]
    assert guard.rejected(TOPIC) == 3
    assert guard.rejected("/empact/references") == 0


@pytest.mark.parametrize("reason", REASONS)
def test_every_reason_reads_in_the_summary(reason: str) -> None:
    guard = _guard()
    guard._reject(TOPIC, K3, reason, "detail", 0, None)
    assert guard.summary() == f"rejected 1 input(s): {TOPIC} from {K3} ({reason})"


def test_a_bad_policy_or_limit_is_refused() -> None:
    with pytest.raises(ValueError, match="input policy 'ignore' must be one of hold, stop"):
        InputGuard("plant", policy="ignore")
    with pytest.raises(ValueError, match="must be finite and > 0"):
        servo_bounds(math.inf)


@pytest.mark.parametrize(("own", "sender", "foreign"), [
    ("/", "/empact_run_2/plant", False),  # a node in / accepts everyone
    ("", "/plant", False),
    ("/empact_run_1", "/empact_run_1/plant", False),
    ("/empact_run_1", "/empact_run_2/plant", True),
    ("/empact_run_1", "/plant", True),
    ("/empact_run_1", "/empact_run_1/sub/plant", True),
    ("/empact_run_1", "unknown publisher 01ab", True),
])
def test_is_foreign(own: str, sender: str, foreign: bool) -> None:
    assert is_foreign(own, sender) is foreign


def test_namespace_of() -> None:
    assert namespace_of("/empact_run_1/plant") == "/empact_run_1"
    assert namespace_of("/plant") == "/"


def test_diagnostics_are_due_on_sim_time() -> None:
    sched = DiagnosticsSchedule(stall_s=2.0, start_wall_s=0.0)
    due = [k * MS for k in range(0, 3001, 10) if sched.on_sample(k * MS, wall_s=k * 1e-6)]
    assert due == [0, 1000 * MS, 2000 * MS, 3000 * MS]
    assert sched.stamp_ns == 3000 * MS
    assert not sched.on_sample(3000 * MS, wall_s=1.0)  # the same sample again


def test_a_sample_that_skips_the_whole_second_still_reports() -> None:
    sched = DiagnosticsSchedule(stall_s=2.0, start_wall_s=0.0)
    assert sched.on_sample(990 * MS, 0.0)
    assert sched.on_sample(1010 * MS, 0.0)  # crossed 1 s between two samples
    assert not sched.on_sample(1990 * MS, 0.0)


def test_the_wall_clock_reports_only_while_sim_time_stands_still() -> None:
    sched = DiagnosticsSchedule(stall_s=2.0, start_wall_s=100.0)
    assert not sched.on_wall(101.9)  # starting up
    assert sched.on_wall(102.0)  # nothing for stall_s: one now
    assert not sched.on_wall(102.5)
    assert sched.on_wall(103.0)  # then once per period
    sched.on_sample(0, wall_s=103.2)
    assert not sched.on_wall(104.0)  # samples again
    assert sched.on_wall(105.2)
    with pytest.raises(LockstepError, match="must be > 0"):
        DiagnosticsSchedule(stall_s=1.0, start_wall_s=0.0, period_ns=0)


class _FakeNode:
    """What create_input_subscription asks of a node: its namespace, the topic's publishers (as discovery
    names them so far), a subscription and a timer (both captured, called by the test)."""

    def __init__(self, namespace: str) -> None:
        self.namespace = namespace
        self.publishers: list[object] = []
        self.callback: object = None
        self.timers: list[object] = []

    def get_namespace(self) -> str:
        return self.namespace

    def get_publishers_info_by_topic(self, topic: str) -> list[object]:
        del topic
        return list(self.publishers)

    def create_subscription(self, msg_type: object, topic: str, callback: object, qos: object, *,
                            raw: bool) -> object:
        del msg_type, topic, qos, raw
        self.callback = callback
        return object()

    def create_timer(self, period_s: float, callback: object) -> object:
        del period_s
        self.timers.append(callback)
        return object()


def _endpoint(name: str, namespace: str, gid: bytes) -> object:
    from types import SimpleNamespace

    return SimpleNamespace(node_name=name, node_namespace=namespace, endpoint_gid=list(gid))


@pytest.mark.parametrize(("publisher_ns", "foreign"), [("/empact_run_1", False), ("/empact_run_2", True)])
def test_a_message_of_an_undiscovered_publisher_waits_for_its_name(publisher_ns: str, foreign: bool) -> None:
    from empact_msgs_py import ros

    node = _FakeNode("/empact_run_1")
    got: list[tuple[bytes, str, bool]] = []
    ros.create_input_subscription(node, TOPIC, lambda data, sender, f: got.append((data, sender, f)))
    on_message = node.callback
    gid = bytes(range(16))
    on_message(b"first", {"publisher_gid": gid})  # type: ignore[operator]
    on_message(b"second", {"publisher_gid": gid})  # type: ignore[operator]
    assert got == []  # held, in order, until discovery names the node
    assert len(node.timers) == 1
    node.publishers = [_endpoint("slip_controller", publisher_ns, gid)]
    node.timers[0]()  # type: ignore[operator]
    sender = f"{publisher_ns}/slip_controller"
    assert got == [(b"first", sender, foreign), (b"second", sender, foreign)]
    on_message(b"third", {"publisher_gid": gid})  # type: ignore[operator]
    assert got[-1] == (b"third", sender, foreign)


def test_an_undiscovered_publisher_counts_as_foreign_after_the_wait(monkeypatch: pytest.MonkeyPatch) -> None:
    from empact_msgs_py import ros

    clock = [100.0]
    monkeypatch.setattr(time, "monotonic", lambda: clock[0])
    node = _FakeNode("/empact_run_1")
    got: list[tuple[bytes, str, bool]] = []
    ros.create_input_subscription(node, TOPIC, lambda data, sender, f: got.append((data, sender, f)))
    node.callback(b"m", {"publisher_gid": bytes(16)})  # type: ignore[operator]
    clock[0] += ros.UNDISCOVERED_S - 0.1
    node.timers[0]()  # type: ignore[operator]
    assert got == []
    clock[0] += 0.2
    node.timers[0]()  # type: ignore[operator]
    assert len(got) == 1
    assert got[0][2] is True
    assert got[0][1].startswith("unknown publisher 0000")


def test_the_held_messages_are_released_at_the_end_of_a_run_not_dropped() -> None:
    """A run shorter than discovery (a 1 s graph started beside another): what is held when the recorder
    closes is delivered — a named sender's as usual, an unnamed one's as foreign."""
    from empact_msgs_py import ros

    node = _FakeNode("/empact_run_1")
    got: list[tuple[bytes, str, bool]] = []
    ros.create_input_subscription(node, TOPIC, lambda data, sender, f: got.append((data, sender, f)))
    node.callback(b"m", {"publisher_gid": bytes(16)})  # type: ignore[operator]
    assert ros.holding(node)
    ros.release_held(node)
    assert not ros.holding(node)
    assert got == [(b"m", f"unknown publisher {bytes(16).hex()} (not discovered by the end of the run)", True)]
    ros.release_held(node)  # nothing left: nothing delivered twice
    assert len(got) == 1


def test_without_publisher_ids_the_topics_publishers_name_the_sender() -> None:
    """rclpy's own executors pass no publisher id: the topic's publishers decide — one run's are accepted or
    kept out, unnamed ones are waited for, and this run's beside another's stop the run with one line."""
    from empact_msgs_py import ros

    node = _FakeNode("/empact_run_1")
    got: list[tuple[bytes, str, bool]] = []
    ros.create_input_subscription(node, TOPIC, lambda data, sender, f: got.append((data, sender, f)))
    node.publishers = [_endpoint("_NODE_NAME_UNKNOWN_", "/", bytes(16))]
    node.callback(b"held", None)  # type: ignore[operator]
    assert got == []
    assert ros.holding(node)
    node.publishers = [_endpoint("plant", "/empact_run_1", bytes(16))]
    node.timers[0]()  # type: ignore[operator]
    assert got == [(b"held", "/empact_run_1/plant", False)]
    node.publishers.append(_endpoint("plant", "/empact_run_2", bytes(range(16))))
    senders = ros._senders(node)
    senders.refreshed[TOPIC] = -1e9  # the publishers are asked again
    with pytest.raises(ros.AmbiguousSenderError, match=r"another run publishes on this domain too "
                       r"\(/empact_run_2/plant, beside /empact_run_1\).*--executor lean"):
        node.callback(b"mixed", None)  # type: ignore[operator]
    node.publishers = [_endpoint("plant", "/empact_run_2", bytes(range(16)))]
    senders.refreshed[TOPIC] = -1e9
    node.callback(b"theirs", None)  # type: ignore[operator]
    assert got[-1] == (b"theirs", "/empact_run_2/plant", True)


def test_a_node_in_the_root_namespace_never_waits() -> None:
    from empact_msgs_py import ros

    node = _FakeNode("/")
    got: list[tuple[bytes, str, bool]] = []
    ros.create_input_subscription(node, TOPIC, lambda data, sender, f: got.append((data, sender, f)))
    node.callback(b"m", {"publisher_gid": bytes(16)})  # type: ignore[operator]
    assert got == [(b"m", f"unknown publisher {bytes(16).hex()} (not yet discovered)", False)]
    assert node.timers == []
