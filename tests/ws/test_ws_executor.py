"""LeanExecutor keeps the rclpy Executor semantics the nodes rely on (issue 8).

Most tests run against both kinds of :func:`make_executor`, so the stock executor is the reference for
what each behaviour should look like.
"""

from __future__ import annotations

import itertools
import os
import threading
import time
from collections.abc import Iterator
from typing import Any, cast

import pytest
import rclpy
from builtin_interfaces.msg import Time
from rclpy.clock_type import ClockType
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Int32
from std_srvs.srv import SetBool

from empact_msgs_py.errors import ExecutorError
from empact_msgs_py.executor import LeanExecutor, make_executor
from empact_ws.errors import ConfigError

pytestmark = pytest.mark.ros

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture
def context() -> Iterator[Any]:
    """A fresh context on the test domain."""
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain = int(os.environ.get("EMPACT_TEST_DOMAIN") or 1 + os.getpid() % 100)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


class Env:
    """An executor and the nodes made for one test; cleaned up afterwards."""

    def __init__(self, executor: Executor, ctx: Any) -> None:
        self.executor = executor
        self.ctx = ctx
        self.nodes: list[Node] = []

    def node(self, name: str, **kwargs: Any) -> Node:
        node = Node(name, context=self.ctx, **kwargs)
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, cond: Any, timeout_s: float = 5.0) -> None:
        deadline = time.monotonic() + timeout_s
        while not cond():
            assert time.monotonic() < deadline, "condition not reached in time"
            self.executor.spin_once(timeout_sec=0.01)


SEMANTICS_KINDS = ("lean", "single")
"""The lean executor's semantics are checked against the stock one's; rclpy's EventsExecutor is upstream
(with limits of its own: no guard conditions, no message info) and has its own tests below."""


@pytest.fixture(params=SEMANTICS_KINDS)
def env(request: pytest.FixtureRequest, context: Any) -> Iterator[Env]:
    e = Env(make_executor(request.param, context), context)
    try:
        yield e
    finally:
        e.executor.shutdown(timeout_sec=2.0)
        for node in e.nodes:
            node.destroy_node()


@pytest.fixture
def lean(context: Any) -> Iterator[Env]:
    e = Env(LeanExecutor(context=context), context)
    try:
        yield e
    finally:
        e.executor.shutdown(timeout_sec=2.0)
        for node in e.nodes:
            node.destroy_node()


def _matched(pub: Any, n: int = 1, timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    while pub.get_subscription_count() < n:
        assert time.monotonic() < deadline, f"{pub.topic_name}: no subscriber matched"
        time.sleep(0.005)


def _loopback(node: Any, topic: str) -> tuple[list[int], Any]:
    """A reliable Int32 subscription of ``node`` on ``topic`` collecting the data, and a matched publisher."""
    got: list[int] = []
    node.create_subscription(Int32, topic, lambda m: got.append(cast(Any, m).data), RELIABLE)
    pub = node.create_publisher(Int32, topic, RELIABLE)
    _matched(pub)
    return got, pub


def test_make_executor_kinds(context: Any) -> None:
    lean = make_executor("lean", context)
    single = make_executor("single", context)
    try:
        assert isinstance(lean, LeanExecutor)
        assert isinstance(single, SingleThreadedExecutor)
        assert lean.context is context
        with pytest.raises(ExecutorError, match=r"'multi'.*lean, events, single"):
            make_executor("multi", context)
        with pytest.raises(ExecutorError, match="max_take_per_pass"):
            LeanExecutor(context=context, max_take_per_pass=0)
    finally:
        lean.shutdown()
        single.shutdown()


def test_timer_spin_margin_is_validated(context: Any) -> None:
    with pytest.raises(ExecutorError, match="timer_spin_us"):
        LeanExecutor(context=context, timer_spin_us=-1.0)
    with pytest.raises(ExecutorError, match="timer_spin_us"):
        LeanExecutor(context=context, timer_spin_us=float("nan"))
    with pytest.raises(ExecutorError, match="needs the lean executor"):
        make_executor("single", context, timer_spin_us=100.0)


def test_timer_spin_margin_ends_the_wait_early_then_polls(context: Any) -> None:
    """With a margin the blocking wait ends that long before the timer is due; the timer still fires once
    per period, from the polling that follows."""
    ex = LeanExecutor(context=context, timer_spin_us=100_000.0)  # 100 ms margin on a 200 ms timer
    node = Node("spin_margin", context=context)
    fired: list[float] = []
    try:
        ex.add_node(node)
        node.create_timer(0.2, lambda: fired.append(time.monotonic()))
        start = time.monotonic()
        ex.spin_once(timeout_sec=5.0)
        first_return = time.monotonic() - start
        assert not fired, "the timer fired before it was due"
        assert first_return < 0.15  # without the margin this wait would block the full 200 ms
        polls = 1
        while len(fired) < 3:
            assert time.monotonic() - start < 5.0, "timer did not fire"
            ex.spin_once(timeout_sec=5.0)
            polls += 1
        assert polls > 10  # the last 100 ms of each period were polled, not blocked
        periods = [b - a for a, b in itertools.pairwise(fired)]
        assert all(0.19 <= p <= 0.3 for p in periods), periods
    finally:
        ex.shutdown(timeout_sec=2.0)
        node.destroy_node()


def test_graph_timer_spin_default_follows_the_mode() -> None:
    from empact_ws.run.graph import FREE_RUN_TIMER_SPIN_US, GraphOptions, timer_spin_us

    assert timer_spin_us(GraphOptions(scenario="shift")) == 0.0
    assert timer_spin_us(GraphOptions(scenario="shift", lockstep=False, executor="lean")) == FREE_RUN_TIMER_SPIN_US
    assert timer_spin_us(GraphOptions(scenario="shift", lockstep=False, executor="lean",
                                      processes=True)) == FREE_RUN_TIMER_SPIN_US
    assert timer_spin_us(GraphOptions(scenario="shift", lockstep=False, executor="lean", timer_spin_us=50.0)) == 50.0
    # rclpy's executors have no margin: none by default, a clear error (before bring-up) when asked for one
    for kind in ("events", "single"):
        assert timer_spin_us(GraphOptions(scenario="shift", lockstep=False, executor=kind)) == 0.0
        assert timer_spin_us(GraphOptions(scenario="shift", lockstep=False, executor=kind, processes=True)) == 0.0
        with pytest.raises(ConfigError, match=f"--timer-spin-us 50: needs the lean executor, not '{kind}'"):
            timer_spin_us(GraphOptions(scenario="shift", lockstep=False, executor=kind, timer_spin_us=50.0))


def test_wall_timer_fires_at_its_period(env: Env) -> None:
    node = env.node("timed")
    stamps: list[float] = []
    node.create_timer(0.02, lambda: stamps.append(time.monotonic()))
    start = time.monotonic()
    env.spin_until(lambda: len(stamps) >= 15)
    elapsed = time.monotonic() - start
    # 15 periods of 20 ms: 0.30 s; a loaded 2-core machine may add scheduling delay, never remove it.
    assert 0.28 <= elapsed <= 1.0
    periods = sorted(b - a for a, b in itertools.pairwise(stamps))
    assert periods[len(periods) // 2] == pytest.approx(0.02, abs=0.004)


def test_sim_time_timer_follows_clock_messages(env: Env) -> None:
    node = env.node("sim", parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
    assert node.get_clock().clock_type == ClockType.ROS_TIME
    fired: list[int] = []
    node.create_timer(0.010, lambda: fired.append(node.get_clock().now().nanoseconds))
    clock_node = env.node("clock_source")
    pub = clock_node.create_publisher(ClockMsg, "/clock", 10)
    _matched(pub)
    seen: list[int] = []
    probe = env.node("clock_probe")
    probe.create_subscription(ClockMsg, "/clock", lambda m: seen.append(cast(Any, m).clock.nanosec), 10)
    _matched(pub, 2)
    for ms in range(1, 101):
        pub.publish(ClockMsg(clock=Time(sec=0, nanosec=ms * 1_000_000)))
        env.spin_until(lambda ms=ms: bool(seen) and seen[-1] == ms * 1_000_000)
    env.spin_until(lambda: len(fired) >= 10, timeout_s=2.0)
    for _ in range(5):  # no wall-clock firing: sim time stands still now
        env.executor.spin_once(timeout_sec=0.02)
    # A 10 ms timer over 100 ms of sim time fires 10 times, each at a multiple of 10 ms.
    assert len(fired) == 10
    assert all(t % 10_000_000 == 0 for t in fired), fired


def test_subscription_gets_every_message_in_order(env: Env) -> None:
    node = env.node("pubsub")
    got, pub = _loopback(node, "/seq")
    for i in range(600):  # a burst larger than one pass may take, smaller than the queue
        pub.publish(Int32(data=i))
    env.spin_until(lambda: len(got) >= 600)
    assert got == list(range(600))


@pytest.fixture
def events(context: Any) -> Iterator[Env]:
    e = Env(make_executor("events", context), context)
    try:
        yield e
    finally:
        e.executor.shutdown(timeout_sec=2.0)
        for node in e.nodes:
            node.destroy_node()


def test_events_serves_timers_and_subscriptions_in_order(events: Env) -> None:
    node = events.node("pubsub")
    ticks: list[float] = []
    node.create_timer(0.02, lambda: ticks.append(time.monotonic()))
    got, pub = _loopback(node, "/seq")
    for i in range(600):
        pub.publish(Int32(data=i))
    events.spin_until(lambda: len(got) >= 600 and len(ticks) >= 5)
    assert got == list(range(600))


def test_events_spin_once_runs_every_ready_callback_not_one(events: Env) -> None:
    """One ``spin_once`` is a pass over what comes within its timeout, like the lean executor's."""
    node = events.node("burst")
    got, pub = _loopback(node, "/burst")
    for i in range(50):
        pub.publish(Int32(data=i))
    events.executor.spin_once(timeout_sec=0.2)
    assert got == list(range(50))


def test_events_gives_a_message_info_callback_none_for_the_info(events: Env) -> None:
    """Jazzy's EventsExecutor passes no message info (a callback that takes one got a null argument and
    the spin failed): such a subscription gets ``None`` instead, in order, raw bytes as they came."""
    node = events.node("info")
    got: list[tuple[bytes, Any]] = []
    def on_message(data: bytes, info: Any) -> None:
        got.append((data, info))

    node.create_subscription(Int32, "/info", cast(Any, on_message), RELIABLE, raw=True)
    pub = node.create_publisher(Int32, "/info", RELIABLE)
    _matched(pub)
    for i in range(3):
        pub.publish(Int32(data=i))
    events.spin_until(lambda: len(got) >= 3)
    assert [info for _, info in got] == [None, None, None]
    assert [int.from_bytes(data[4:8], "little") for data, _ in got] == [0, 1, 2]


def test_events_propagates_a_callback_exception(events: Env) -> None:
    node = events.node("raiser")

    def boom() -> None:
        raise ValueError("from the callback")

    node.create_timer(0.01, boom)
    with pytest.raises(ValueError, match="from the callback"):
        events.spin_until(lambda: False, timeout_s=2.0)


def test_lean_drains_a_burst_in_one_pass(lean: Env) -> None:
    node = lean.node("burst")
    got, pub = _loopback(node, "/burst")
    lean.executor.spin_once(timeout_sec=0.05)  # builds the wait set
    for i in range(50):
        pub.publish(Int32(data=i))
    time.sleep(0.05)
    lean.executor.spin_once(timeout_sec=1.0)
    assert got == list(range(50))


def test_guard_condition_wakes_a_blocked_spin(env: Env) -> None:
    node = env.node("guarded")
    woke = threading.Event()
    gc = node.create_guard_condition(woke.set)
    thread = threading.Thread(target=env.executor.spin, daemon=True)
    thread.start()
    time.sleep(0.1)  # spin is now blocked in its wait (no timers, nothing published)
    assert not woke.is_set()
    gc.trigger()
    assert woke.wait(2.0), "guard condition callback did not run"
    assert env.executor.shutdown(timeout_sec=2.0)
    thread.join(2.0)
    assert not thread.is_alive()


def test_entities_created_while_spinning_join_the_wait_set(env: Env) -> None:
    node = env.node("late")
    thread = threading.Thread(target=env.executor.spin, daemon=True)
    thread.start()
    time.sleep(0.05)
    ticks = threading.Event()
    node.create_timer(0.01, ticks.set)  # wakes the executor, which rebuilds its wait set
    assert ticks.wait(2.0), "timer created while spinning never fired"
    assert env.executor.shutdown(timeout_sec=2.0)
    thread.join(2.0)
    assert not thread.is_alive()


def test_shutdown_from_another_thread_stops_spin(env: Env) -> None:
    node = env.node("busy")
    count = [0]
    node.create_timer(0.001, lambda: count.__setitem__(0, count[0] + 1))
    errors: list[BaseException] = []

    def run() -> None:
        try:
            env.executor.spin()
        except BaseException as e:  # pragma: no cover - reported below
            errors.append(e)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    time.sleep(0.1)
    assert env.executor.shutdown(timeout_sec=2.0)
    thread.join(2.0)
    assert not thread.is_alive()
    assert errors == []
    assert count[0] > 10
    frozen = count[0]
    time.sleep(0.03)
    assert count[0] == frozen  # nothing runs after shutdown returned


def test_context_shutdown_ends_spin(env: Env) -> None:
    env.node("ctx")
    errors: list[BaseException] = []

    def run() -> None:
        try:
            env.executor.spin()
        except ExternalShutdownException as e:
            errors.append(e)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    time.sleep(0.05)
    rclpy.shutdown(context=env.ctx)
    thread.join(2.0)
    assert not thread.is_alive()
    # Both executors either return or raise ExternalShutdownException; nothing else escapes.
    assert all(isinstance(e, ExternalShutdownException) for e in errors)


def test_destroy_node_while_spinning(env: Env) -> None:
    doomed = env.node("doomed")
    keeper = env.node("keeper")
    count = [0]
    doomed.create_timer(0.002, lambda: None)
    doomed.create_subscription(Int32, "/d", lambda m: None, RELIABLE)
    keeper.create_timer(0.002, lambda: count.__setitem__(0, count[0] + 1))
    errors: list[BaseException] = []

    def run() -> None:
        try:
            env.executor.spin()
        except BaseException as e:  # pragma: no cover - reported below
            errors.append(e)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    time.sleep(0.05)
    doomed.destroy_node()
    env.nodes.remove(doomed)
    before = count[0]
    time.sleep(0.1)
    assert count[0] > before  # the other node's timer keeps firing
    assert env.executor.shutdown(timeout_sec=2.0)
    thread.join(2.0)
    assert not thread.is_alive()
    assert errors == []


def test_destroy_subscription_from_its_callback(env: Env) -> None:
    node = env.node("selfdestruct")
    got: list[int] = []
    holder: list[Any] = []

    def once(msg: Int32) -> None:
        got.append(msg.data)
        node.destroy_subscription(holder[0])

    holder.append(node.create_subscription(Int32, "/once", once, RELIABLE))
    pub = node.create_publisher(Int32, "/once", RELIABLE)
    _matched(pub)
    for i in range(5):
        pub.publish(Int32(data=i))
    env.spin_until(lambda: bool(got))
    for _ in range(5):
        env.executor.spin_once(timeout_sec=0.01)
    assert got == [0]


def test_remove_node_stops_its_callbacks(env: Env) -> None:
    node = env.node("removed")
    count = [0]
    node.create_timer(0.002, lambda: count.__setitem__(0, count[0] + 1))
    env.spin_until(lambda: count[0] >= 2)
    env.executor.remove_node(node)
    frozen = count[0]
    for _ in range(5):
        env.executor.spin_once(timeout_sec=0.01)
    assert count[0] == frozen


def test_spin_until_future_complete(env: Env) -> None:
    node = env.node("future")
    future = rclpy.task.Future()
    count = [0]

    def tick() -> None:
        count[0] += 1
        if count[0] == 3:
            future.set_result("three")

    node.create_timer(0.005, tick)
    env.executor.spin_until_future_complete(future, timeout_sec=5.0)
    assert future.result() == "three"
    assert count[0] == 3
    never = rclpy.task.Future()
    start = time.monotonic()
    env.executor.spin_until_future_complete(never, timeout_sec=0.1)
    assert not never.done()
    assert 0.09 <= time.monotonic() - start < 1.0


def test_create_task_and_coroutine_callbacks(env: Env) -> None:
    node = env.node("async")
    got: list[int] = []
    gate = rclpy.task.Future()

    async def on_msg(msg: Int32) -> None:
        await gate  # suspends until the task below completes the gate
        got.append(msg.data)

    node.create_subscription(Int32, "/co", cast(Any, on_msg), RELIABLE)
    pub = node.create_publisher(Int32, "/co", RELIABLE)
    _matched(pub)
    pub.publish(Int32(data=7))
    for _ in range(5):
        env.executor.spin_once(timeout_sec=0.01)
    assert got == []
    task = env.executor.create_task(lambda: gate.set_result(None) or 42)
    env.executor.spin_until_future_complete(task, timeout_sec=2.0)
    assert task.result() == 42
    env.spin_until(lambda: got == [7])


def test_service_and_client(env: Env) -> None:
    server = env.node("server")
    client_node = env.node("client")

    def serve(req: Any, resp: Any) -> Any:
        resp.success = not req.data
        resp.message = f"got {req.data}"
        return resp

    server.create_service(SetBool, "/flip", serve)
    client = client_node.create_client(SetBool, "/flip")
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(SetBool.Request(data=True))
    env.executor.spin_until_future_complete(future, timeout_sec=5.0)
    assert future.done()
    assert future.result().success is False
    assert future.result().message == "got True"


def test_callback_exception_propagates(env: Env) -> None:
    node = env.node("raises")
    got: list[int] = []

    def cb(msg: Int32) -> None:
        if msg.data == 1:
            raise ValueError("bad message 1")
        got.append(msg.data)

    node.create_subscription(Int32, "/raise", cb, RELIABLE)
    pub = node.create_publisher(Int32, "/raise", RELIABLE)
    _matched(pub)
    for i in range(3):
        pub.publish(Int32(data=i))
    with pytest.raises(ValueError, match="bad message 1"):
        env.spin_until(lambda: False, timeout_s=5.0)
    env.spin_until(lambda: got == [0, 2])  # the executor keeps working after the exception


def test_timer_exception_propagates_and_guard_trigger_survives(lean: Env) -> None:
    node = lean.node("timer_raises")
    woke: list[int] = []
    gc = node.create_guard_condition(lambda: woke.append(1))

    armed = [False]

    def boom() -> None:
        if armed[0]:
            raise RuntimeError("timer boom")

    tmr = node.create_timer(0.005, boom)
    lean.executor.spin_once(timeout_sec=0.05)  # builds the wait set
    armed[0] = True
    time.sleep(0.01)
    gc.trigger()  # ready in the same pass as the timer, whose callback raises first
    with pytest.raises(RuntimeError, match="timer boom"):
        lean.spin_until(lambda: False, timeout_s=2.0)
    tmr.cancel()
    lean.spin_until(lambda: woke == [1], timeout_s=1.0)


def test_qos_events_reach_their_callbacks(env: Env) -> None:
    """A best-effort publisher and a reliable subscriber are incompatible: both sides hear of it."""
    from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks

    node = env.node("qos")
    sub_events: list[Any] = []
    pub_events: list[Any] = []
    node.create_subscription(Int32, "/qos", lambda m: None, RELIABLE,
                             event_callbacks=SubscriptionEventCallbacks(incompatible_qos=sub_events.append))
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    node.create_publisher(Int32, "/qos", best_effort,
                          event_callbacks=PublisherEventCallbacks(incompatible_qos=pub_events.append))
    env.spin_until(lambda: bool(sub_events) and bool(pub_events), timeout_s=5.0)
    assert sub_events[0].total_count >= 1
    assert pub_events[0].total_count >= 1


def test_context_shutdown_releases_the_wait_set(lean: Env) -> None:
    node = lean.node("released")
    node.create_timer(0.001, lambda: None)
    node.create_subscription(Int32, "/rel", lambda m: None, RELIABLE)
    lean.executor.spin_once(timeout_sec=0.01)
    plan = cast(Any, lean.executor)._plan
    assert plan is not None
    assert plan.thread is not None
    assert plan.thread.is_alive()  # the cold-set helper (services, QoS events)
    rclpy.shutdown(context=lean.ctx)
    assert cast(Any, lean.executor)._plan is None
    assert not plan.thread.is_alive()


def test_shutdown_from_a_callback(env: Env) -> None:
    node = env.node("quitter")
    count = [0]

    def tick() -> None:
        count[0] += 1
        if count[0] == 3:
            assert env.executor.shutdown(timeout_sec=1.0)

    node.create_timer(0.002, tick)
    thread = threading.Thread(target=env.executor.spin, daemon=True)
    thread.start()
    thread.join(3.0)
    assert not thread.is_alive()
    assert count[0] == 3
    assert env.executor.get_nodes() == []


@pytest.mark.parametrize("variant", ["lean", "single", "floor"])
def test_lockstep_pattern_of_the_benchmark(variant: str) -> None:
    """The benchmark's graph pattern completes every tick and records every message with each loop."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
    try:
        import bench_messaging
    finally:
        sys.path.pop(0)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain = int(os.environ.get("EMPACT_TEST_DOMAIN") or 1 + os.getpid() % 100)
    run = bench_messaging.run_variant(variant, 100, domain)
    assert len(run["stamps_ns"]) == 101  # ticks 0..100, each published after all three answers to the last
    assert run["recorded"] == 5 * 101  # the raw recorder took every message of the five topics


_SIGINT_CHILD = """
import sys
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from empact_msgs_py.executor import make_executor
rclpy.init(domain_id=int(sys.argv[2]))  # the global context, with rclpy's signal handlers
executor = make_executor(sys.argv[1], None)
node = Node("sigint_child")
node.create_timer(0.01, lambda: None)
executor.add_node(node)
print("spinning", flush=True)
try:
    executor.spin()
    print("returned", flush=True)
except ExternalShutdownException:
    print("external-shutdown", flush=True)
except KeyboardInterrupt:
    print("keyboard-interrupt", flush=True)
"""


@pytest.mark.parametrize("kind", SEMANTICS_KINDS)  # rclpy 7.1's EventsExecutor.spin() does not return at SIGINT
def test_sigint_stops_spin_like_the_stock_executor(kind: str) -> None:
    import signal
    import subprocess
    import sys

    domain = os.environ.get("EMPACT_TEST_DOMAIN") or str(1 + os.getpid() % 100)
    child = subprocess.Popen([sys.executable, "-c", _SIGINT_CHILD, kind, domain], stdout=subprocess.PIPE,
                             text=True, env={**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "spinning"
        time.sleep(0.2)
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=10)
    finally:
        child.kill()
    # Jazzy's handler shuts the context down and re-raises SIGINT as KeyboardInterrupt in the main thread.
    assert out.strip() == "keyboard-interrupt"  # what the stock executor does, within the 10 s
    assert child.returncode == 0
