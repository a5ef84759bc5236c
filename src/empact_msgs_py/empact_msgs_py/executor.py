"""A lean single-threaded rclpy executor for the 1 kHz graph (SPEC §10, issue 8).

Why: for the graph's per-tick message pattern rclpy's ``SingleThreadedExecutor`` spends most of a tick
in its own bookkeeping — every iteration it rebuilds the wait set over every entity of every node (one
``with handle`` each, a new ``_rclpy.WaitSet``; a default node has seven parameter/type services and
several QoS event handlers), wraps every callback in a ``Task`` around a coroutine, and executes one
callback per wait. :class:`LeanExecutor` keeps the public semantics and avoids that:

* the entity tables, the held handles and the wait sets are built once per *graph change* (a node
  added or removed, an entity created or destroyed: anything that calls :meth:`wake`); an iteration
  only re-arms the *hot* wait set — subscriptions, timers, guard conditions — since ``rcl_wait``
  nulls the entries that were not ready;
* the *cold* entities (services, clients, QoS events, other waitables) sit in a second wait set that a
  helper thread waits on; when one is ready it wakes the spinning thread through a guard condition and
  the spinning thread runs it, so they cost nothing per iteration yet still wake the executor at once
  (subscription QoS events are polled at 10 Hz instead, see :data:`COLD_POLL_NS`);
* after a wait, every ready timer fires, every ready subscription is drained (up to
  ``max_take_per_pass`` messages each) and every triggered guard condition's callback runs, in one pass
  and inline: a plain function is called directly, with no ``Task`` or coroutine;
* coroutine callbacks, services, clients and waitables go through the base class's ``Task`` machinery
  unchanged, so ``async`` callbacks, ``create_task`` and futures work as before;
* shutdown (of the executor or of the context) and ``destroy_node`` while spinning stop cleanly, and an
  exception raised by a callback propagates out of ``spin_once``/``spin`` as with the stock executor.

Measured by ``bench/bench_messaging.py`` (see bench/README.md): ~150 µs per lockstep tick against ~910 µs
for the stock executor and ~135 µs for a bare wait-set loop over the same subscriptions.

Differences from ``SingleThreadedExecutor``, all harmless for a single thread:

* ``spin_once`` executes everything that is ready in one pass, not one callback;
* callback groups are not consulted for the inline callbacks (one thread runs one callback at a time,
  so every group's exclusion holds anyway); a suspended coroutine callback does not block the other
  callbacks of its mutually exclusive group;
* handles of the entities in the wait sets stay "in use" between iterations, so an entity destroyed
  while the executor holds it is freed at the next rebuild (triggered by the destroy itself), at
  :meth:`LeanExecutor.shutdown`, or when the context shuts down;
* subscription QoS events (incompatible QoS/type, lost messages) reach their callbacks within 0.1 s.

Use :func:`make_executor` to choose between ``"lean"`` (default for ``empact run``) and the stock
``"single"`` for comparison.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import inspect
import math
import os
import struct
import sys
import threading
import time
import warnings
from collections.abc import Callable
from contextlib import ExitStack, suppress
from typing import TYPE_CHECKING, Any, cast

from rclpy.context import Context
from rclpy.event_handler import EventHandler, QoSSubscriptionEventType
from rclpy.exceptions import InvalidHandle
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor, TimeoutObject
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.task import Future, Task
from rclpy.utilities import timeout_sec_to_nsec
from rclpy.waitable import NumberOfEntities

from empact_msgs_py.errors import ExecutorError

if TYPE_CHECKING:
    from rclpy.node import Node

__all__ = ["COLD_POLL_NS", "DEFAULT_EXECUTOR", "EXECUTOR_KINDS", "LeanExecutor", "RawTaker", "make_executor"]



COLD_POLL_NS = 100_000_000
"""Polling period of the subscriptions' QoS events [ns] (10 Hz; see ``_Plan._cold_loop``). They only
report QoS/type mismatches and lost messages, which the default callbacks log."""

EXECUTOR_KINDS: tuple[str, ...] = ("lean", "events", "single")
"""Executor kinds :func:`make_executor` knows: ``lean`` (:class:`LeanExecutor`, the default), ``events``
(rclpy's C++ ``rclpy.experimental.EventsExecutor``) and ``single`` (rclpy's ``SingleThreadedExecutor``)."""

DEFAULT_EXECUTOR = "lean"
"""The executor of ``empact run`` and the node executables. Not rclpy's EventsExecutor, though it is the
faster (bench/bench_all.py): Jazzy's passes no message info, so a node cannot tell which publisher sent a
message, and DDS delivers a second run's messages on the same domain seconds before the ROS graph lists
its publishers — they would be taken as this run's. The lean executor reads each message's publisher id
and keeps them out (tests/ws/test_ws_run_foreign.py)."""


def make_executor(kind: str, context: Context | None = None, *, timer_spin_us: float = 0.0) -> Executor:
    """An executor of ``kind`` (see :data:`EXECUTOR_KINDS`) on ``context`` (default: rclpy's global).

    ``timer_spin_us`` is the lean executor's busy-wait margin before a timer is due (see
    :class:`LeanExecutor`); the stock executor has none, so it must be 0 there.
    """
    if kind == "lean":
        return LeanExecutor(context=context, timer_spin_us=timer_spin_us)
    if timer_spin_us:
        raise ExecutorError(f"timer_spin_us={timer_spin_us:g} needs the lean executor, not {kind!r}")
    if kind == "single":
        return SingleThreadedExecutor(context=context)
    if kind == "events":
        return cast(Executor, _EventsExecutor(context))
    raise ExecutorError(f"executor kind {kind!r} is unknown; choose one of {', '.join(EXECUTOR_KINDS)}")


class _EventsExecutor:
    """rclpy's C++ ``EventsExecutor`` with the subscriptions it cannot serve adapted as nodes are added.

    Jazzy's EventsExecutor (rclpy 7.1) passes no message info: a callback that takes one
    (``Subscription.CallbackType.WithMessageInfo``) gets a null argument and the spin fails. Such a
    subscription is switched to message-only with a wrapper that passes ``None`` for the info, so the
    project's input subscriptions fall back to naming the sender from the topic's publishers
    (:func:`empact_msgs_py.ros.sender_of`). Everything else is the upstream executor's.
    """

    def __init__(self, context: Context | None) -> None:
        # it enables faulthandler on sys.stderr, which needs a file descriptor (pytest's capsys has none)
        with contextlib.redirect_stderr(sys.stderr if _has_fileno(sys.stderr) else sys.__stderr__):
            self._ex = EventsExecutor(context=context)

    def add_node(self, node: Node) -> bool:
        """Adapt ``node``'s subscriptions that take message info, then add it."""
        _adapt(node)
        return bool(self._ex.add_node(node))

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Run every event that comes within ``timeout_sec`` (not one callback, as the C++ ``spin_once``: a
        Python round trip per callback costs the 1 kHz graph a share of every tick), like the lean
        executor's pass; ``None`` waits for one event. Subscriptions created since the last pass are adapted."""
        for node in self._ex.get_nodes():
            _adapt(node)
        if timeout_sec is None:
            self._ex.spin_once()
        else:
            self._ex.spin_until_future_complete(Future(), timeout_sec=timeout_sec)

    def spin_until_future_complete(self, future: Future, timeout_sec: float | None = None) -> None:
        """As rclpy's, with the subscriptions adapted first."""
        for node in self._ex.get_nodes():
            _adapt(node)
        self._ex.spin_until_future_complete(future, timeout_sec=timeout_sec)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._ex, name)


def _has_fileno(stream: Any) -> bool:
    try:
        stream.fileno()
    except (AttributeError, OSError, ValueError):  # io.UnsupportedOperation is both an OSError and a ValueError
        return False
    return True


def _without_info(callback: Callable[[Any, Any], None], msg: Any) -> None:
    callback(msg, None)


def _adapt(node: Node) -> None:
    """Switch ``node``'s subscriptions that take message info to message-only, passing ``None`` for it."""
    for sub in node.subscriptions:
        if sub._callback_type is Subscription.CallbackType.WithMessageInfo:
            sub.callback = functools.partial(_without_info, sub.callback)
            sub._callback_type = Subscription.CallbackType.MessageOnly


class _SubEntry:
    """One subscription as the inline dispatch needs it.

    A raw subscription whose callback takes the message info is taken through
    :class:`RawTaker`, whose info also carries the ``publisher_gid`` that Jazzy's
    rclpy leaves out (the nodes name the sender of a rejected message and refuse other runs' from it).
    """

    __slots__ = ("handle", "is_async", "msg_type", "raw", "sub", "taker", "with_info")

    def __init__(self, sub: Subscription) -> None:
        self.sub = sub
        self.handle = sub.handle
        self.msg_type = sub.msg_type
        self.raw = sub.raw
        self.with_info = sub._callback_type is not Subscription.CallbackType.MessageOnly
        self.is_async = inspect.iscoroutinefunction(sub.callback)
        self.taker: RawTaker | None = (RawTaker(sub.handle.pointer) if self.raw and self.with_info and _HAS_TAKER
                                       else None)


class _Plan:
    """The wait sets and entity tables of one graph configuration, with their handles held.

    Two wait sets: the *hot* one (subscriptions, timers, guard conditions) is re-armed and waited on by
    the spinning thread every iteration; the *cold* one (services, clients, QoS events, other
    waitables: seven services and several event handlers per node, almost never ready) is waited on by
    a helper thread, which raises a flag and triggers a guard condition in the hot set when something
    in it is ready, then sleeps until the spinning thread has dispatched it. The cold entities thus cost
    nothing per iteration and still wake the executor at once.
    """

    def __init__(self, executor: LeanExecutor) -> None:
        self.stack = ExitStack()
        self.thread: threading.Thread | None = None
        self.stop = False
        self.cold_flag = threading.Event()
        self.resume = threading.Event()
        self.cold_error: BaseException | None = None
        self.cold_work: list[tuple[Any, Node, str]] = []
        try:
            self._build(executor)
        except BaseException:
            self.close()
            raise

    def _hold(self, handle: Any) -> bool:
        try:
            self.stack.enter_context(handle)
        except InvalidHandle:
            return False
        return True

    def _build(self, ex: LeanExecutor) -> None:
        self.subs: dict[int, _SubEntry] = {}
        self.timers: dict[int, Any] = {}
        self.guards: dict[int, Any] = {}
        self.services: dict[int, tuple[Any, Node]] = {}
        self.clients: dict[int, tuple[Any, Node]] = {}
        self.events: list[tuple[Any, Any, Node]] = []
        self.sub_events: list[tuple[Any, Any, Node]] = []
        self.waitables: list[tuple[Any, Node]] = []
        sub_h: list[Any] = []
        tmr_h: list[Any] = []
        gc_h: list[Any] = []
        srv_h: list[Any] = []
        cli_h: list[Any] = []
        extra = NumberOfEntities()
        for node in ex.get_nodes():
            for sub in node.subscriptions:
                if self._hold(sub.handle):
                    self.subs[sub.handle.pointer] = _SubEntry(sub)
                    sub_h.append(sub.handle)
            for tmr in node.timers:
                if self._hold(tmr.handle):
                    self.timers[tmr.handle.pointer] = tmr
                    tmr_h.append(tmr.handle)
            for gc in node.guards:
                if self._hold(gc.handle):
                    self.guards[gc.handle.pointer] = gc
                    gc_h.append(gc.handle)
            for srv in node.services:
                if self._hold(srv.handle):
                    self.services[srv.handle.pointer] = (srv, node)
                    srv_h.append(srv.handle)
            for cli in node.clients:
                if self._hold(cli.handle):
                    self.clients[cli.handle.pointer] = (cli, node)
                    cli_h.append(cli.handle)
            for wt in node.waitables:
                event = getattr(wt, "_EventHandler__event", None) if type(wt) is EventHandler else None
                if not self._hold(wt):
                    continue
                if event is not None and isinstance(getattr(wt, "event_type", None), QoSSubscriptionEventType):
                    self.sub_events.append((event, wt, node))
                elif event is not None:
                    self.events.append((event, wt, node))
                else:
                    self.waitables.append((wt, node))
                    extra += wt.get_num_entities()
        # The executor's own guard (graph changes, new tasks, shutdown) and the SIGINT guard wake the
        # wait but have no callback: None marks them.
        self.control: set[int] = set()
        for gc in (ex._guard, ex._sigint_gc):
            if gc is not None and self._hold(gc.handle):
                self.guards[gc.handle.pointer] = None
                self.control.add(gc.handle.pointer)
                gc_h.append(gc.handle)
        ctx = ex.context.handle
        if ctx is None:
            raise InvalidHandle("LeanExecutor: the context is already destroyed")
        self.stack.enter_context(ctx)
        self.sub_handles = tuple(sub_h)
        self.timer_handles = tuple(tmr_h)
        self.service_handles = tuple(srv_h)
        self.client_handles = tuple(cli_h)
        self.event_handles = tuple(e[0] for e in self.events)
        self.sub_event_handles = tuple(e[0] for e in self.sub_events)
        has_cold = bool(srv_h or cli_h or self.events or self.sub_events or self.waitables)
        if has_cold:
            self.cold_stop_gc = self._guard_condition(ctx)  # wakes the helper to stop it
            self.cold_ready_gc = self._guard_condition(ctx)  # the helper wakes the hot wait
            self.guards[self.cold_ready_gc.pointer] = None
            gc_h.append(self.cold_ready_gc)
            self.cold_ws = _rclpy.WaitSet(
                extra.num_subscriptions, 1 + extra.num_guard_conditions, extra.num_timers,
                len(cli_h) + extra.num_clients, len(srv_h) + extra.num_services,
                len(self.events) + extra.num_events, ctx)
            self.stack.callback(self.cold_ws.destroy_when_not_in_use)
            self.poll_ws = _rclpy.WaitSet(0, 0, 0, 0, 0, len(self.sub_events), ctx)
            self.stack.callback(self.poll_ws.destroy_when_not_in_use)
        self.guard_handles = tuple(gc_h)
        self.ws = _rclpy.WaitSet(len(sub_h), len(gc_h), len(tmr_h), 0, 0, 0, ctx)
        self.stack.callback(self.ws.destroy_when_not_in_use)
        if has_cold:
            self.thread = threading.Thread(target=self._cold_loop, name="LeanExecutor-cold", daemon=True)
            self.thread.start()

    def _guard_condition(self, ctx: Any) -> Any:
        gc = _rclpy.GuardCondition(ctx)
        self.stack.callback(gc.destroy_when_not_in_use)
        self.stack.enter_context(gc)
        return gc

    def arm(self) -> None:
        """Re-add every hot entity: ``rcl_wait`` nulls the entries that were not ready."""
        ws = self.ws
        ws.clear_entities()
        add = ws.add_subscription
        for h in self.sub_handles:
            add(h)
        add = ws.add_guard_condition
        for h in self.guard_handles:
            add(h)
        add = ws.add_timer
        for h in self.timer_handles:
            add(h)

    def _cold_loop(self) -> None:
        """Helper thread: wait on the cold set, poll the subscription events, hand over what is ready.

        A subscription's QoS events share the DDS reader's status condition with its data, so a wait set
        holding them wakes on every message; they are polled every :data:`COLD_POLL_NS` instead.
        """
        ws, poll = self.cold_ws, self.poll_ws
        try:
            while not self.stop:
                ws.clear_entities()
                ws.add_guard_condition(self.cold_stop_gc)
                for h in self.event_handles:  # events first, so event handler i has event index i
                    ws.add_event(h)
                for h in self.service_handles:
                    ws.add_service(h)
                for h in self.client_handles:
                    ws.add_client(h)
                for wt, _node in self.waitables:
                    wt.add_to_wait_set(ws)
                ws.wait(COLD_POLL_NS if self.sub_events else -1)
                if self.stop:
                    return
                work: list[tuple[Any, Node, str]] = []
                for ptr in ws.get_ready_entities("client"):
                    if ptr in self.clients:
                        work.append((*self.clients[ptr], "client"))
                for ptr in ws.get_ready_entities("service"):
                    if ptr in self.services:
                        work.append((*self.services[ptr], "service"))
                for i, (_h, wt, node) in enumerate(self.events):
                    if ws.is_ready("event", i):
                        work.append((wt, node, "event"))
                for wt, node in self.waitables:
                    if wt.is_ready(ws):
                        work.append((wt, node, "waitable"))
                if self.sub_events:
                    poll.clear_entities()
                    for h in self.sub_event_handles:
                        poll.add_event(h)
                    poll.wait(0)
                    for i, (_h, wt, node) in enumerate(self.sub_events):
                        if poll.is_ready("event", i):
                            work.append((wt, node, "event"))
                if work:
                    self._hand_over(work)
        except BaseException as e:  # reported by the spinning thread at its next pass
            if not self.stop:
                self.cold_error = e
                self._hand_over([])

    def _hand_over(self, work: list[tuple[Any, Node, str]]) -> None:
        self.cold_work = work
        self.resume.clear()
        if self.stop:  # close() sets stop before resume, so one of the two is seen
            return
        self.cold_flag.set()
        self.cold_ready_gc.trigger_guard_condition()
        self.resume.wait()

    def close(self) -> None:
        """Stop the helper thread, then release every handle (the helper waits on some of them)."""
        self.stop = True
        thread = self.thread
        if thread is not None and thread.is_alive():
            self.resume.set()
            with suppress(InvalidHandle):
                self.cold_stop_gc.trigger_guard_condition()
            if thread is not threading.current_thread():
                thread.join(10.0)
                if thread.is_alive():  # never seen; leaking the handles beats freeing them under rcl_wait
                    warnings.warn("LeanExecutor: cold-set helper thread did not stop; handles leaked",
                                  RuntimeWarning, stacklevel=2)
                    return
        self.stack.close()


class LeanExecutor(Executor):
    """Single-threaded executor that builds its wait set once per graph change and dispatches inline.

    Construct it like rclpy's executors: ``LeanExecutor(context=ctx)``. ``max_take_per_pass`` bounds the
    messages taken from one subscription in one pass (the rest are taken in the next pass), so one
    flooded topic cannot starve timers.

    ``timer_spin_us`` > 0 makes timers punctual at the cost of CPU: the blocking wait ends that many
    microseconds before the next timer is due, and the rest is polled (``rcl_wait`` with a zero timeout),
    so a timer fires within a poll (~10 µs) of its deadline instead of within the OS's wake-up latency
    (on the 2-core CI machine the p99 lateness of a bare 1 ms sleep is ~0.18 ms). Free-run mode uses it;
    it costs about ``timer_spin_us`` of busy CPU per timer period.
    """

    def __init__(self, *, context: Context | None = None, max_take_per_pass: int = 1000,
                 timer_spin_us: float = 0.0) -> None:
        if max_take_per_pass < 1:
            raise ExecutorError(f"LeanExecutor max_take_per_pass must be >= 1, got {max_take_per_pass}")
        if not (math.isfinite(timer_spin_us) and 0.0 <= timer_spin_us <= 1e6):
            raise ExecutorError(f"LeanExecutor timer_spin_us must be in [0, 1e6] µs, got {timer_spin_us}")
        self._timer_spin_ns = round(timer_spin_us * 1e3)
        self._plan: _Plan | None = None
        self._dirty = True
        self._spin_lock = threading.Lock()
        self._spin_thread: int | None = None
        self._finish_shutdown = False
        self._max_take = int(max_take_per_pass)
        super().__init__(context=context)
        # Context.ok() takes a lock (~2 µs); the shutdown callback keeps this flag instead.
        self._context_ok = self._context.ok()
        self._context.on_shutdown(self._on_context_shutdown)

    # -- graph changes -------------------------------------------------------------------------------

    def wake(self) -> None:
        """Wake the executor and rebuild its wait set (something was created, destroyed or shut down)."""
        self._dirty = True
        super().wake()

    def add_node(self, node: Node) -> bool:
        """Add ``node``; its entities join the wait set at the next iteration."""
        self._dirty = True
        return super().add_node(node)

    def remove_node(self, node: Node) -> None:
        """Remove ``node``; its entities leave the wait set at the next iteration."""
        self._dirty = True
        super().remove_node(node)

    def _poke(self) -> None:
        """Wake the wait without a rebuild (a future completed)."""
        guard = self._guard
        if guard is not None:
            with suppress(InvalidHandle):
                guard.trigger()

    def _on_context_shutdown(self) -> None:
        """Release the held handles now if nobody spins (runs under the context's lock: no ``ok()``)."""
        self._context_ok = False
        self._dirty = True
        self._poke()
        if self._spin_lock.acquire(blocking=False):
            try:
                self._release()
            finally:
                self._spin_lock.release()

    def _release(self) -> None:
        plan, self._plan = self._plan, None
        if plan is not None:
            plan.close()

    # -- spinning ------------------------------------------------------------------------------------

    def spin(self) -> None:
        """Execute callbacks until the executor or its context is shut down."""
        while self._context_ok and not self._is_shutdown:
            self._spin_once_impl(-1, None)

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait up to ``timeout_sec`` (``None``/negative: forever, 0: not at all) and run all ready work."""
        self._spin_once_impl(timeout_sec_to_nsec(timeout_sec), None)

    def spin_once_until_future_complete(
        self, future: Future, timeout_sec: float | TimeoutObject | None = None
    ) -> None:
        """As :meth:`spin_once`, returning early once ``future`` is done."""
        future.add_done_callback(lambda _f: self._poke())
        seconds = timeout_sec.timeout if isinstance(timeout_sec, TimeoutObject) else timeout_sec
        self._spin_once_impl(timeout_sec_to_nsec(seconds), future.done)

    def spin_until_future_complete(self, future: Future, timeout_sec: float | None = None) -> None:
        """Execute callbacks until ``future`` is done, ``timeout_sec`` passed, or shutdown."""
        future.add_done_callback(lambda _f: self._poke())
        if timeout_sec is None or timeout_sec < 0:
            while self._context_ok and not self._is_shutdown and not future.done():
                self._spin_once_impl(-1, future.done)
            return
        end = time.monotonic_ns() + int(timeout_sec * 1e9)
        while self._context_ok and not self._is_shutdown and not future.done():
            left = end - time.monotonic_ns()
            if left <= 0:
                return
            self._spin_once_impl(left, future.done)

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        """Stop spinning, release every held handle and destroy the executor's guard conditions.

        Called from another thread while spinning, it waits up to ``timeout_sec`` (``None``: forever)
        for the current pass to finish; called from a callback, the pass ends after that callback.
        """
        with self._shutdown_lock:
            self._is_shutdown = True
        self._poke()
        if self._spin_thread == threading.get_ident():
            self._finish_shutdown = True  # inside a callback: the spinning frame finishes on its way out
            return True
        wait = -1 if timeout_sec is None or timeout_sec < 0 else timeout_sec
        if not self._spin_lock.acquire(timeout=wait):
            return False
        try:
            self._release()
            return super().shutdown(timeout_sec=0)
        finally:
            self._spin_lock.release()

    def __del__(self) -> None:
        plan = getattr(self, "_plan", None)
        if plan is not None:
            plan.close()
        if hasattr(self, "_sigint_gc"):
            super().__del__()

    def _spin_once_impl(self, timeout_ns: int, condition: Callable[[], bool] | None) -> None:
        if not self._spin_lock.acquire(blocking=False):
            raise RuntimeError("LeanExecutor: spin_once called from two threads at once")
        self._spin_thread = threading.get_ident()
        try:
            if self._is_shutdown or not self._context_ok:
                return
            if self._tasks:
                self._run_tasks()
            if condition is not None and condition():
                return
            plan = self._plan
            if plan is None or self._dirty:
                self._release()
                self._dirty = False  # before gathering: a change during the build re-dirties
                plan = self._plan = _Plan(self)
            if self._timer_spin_ns and timeout_ns != 0 and plan.timer_handles:
                timeout_ns = self._spin_timeout(plan, timeout_ns)
            plan.arm()
            plan.ws.wait(timeout_ns)
            if self._is_shutdown:
                return
            if not self._context_ok:
                raise ExternalShutdownException()
            self._dispatch(plan)
        finally:
            if self._is_shutdown or not self._context_ok:
                self._release()
            self._spin_thread = None
            self._spin_lock.release()
            if self._finish_shutdown:
                self._finish_shutdown = False
                Executor.shutdown(self, timeout_sec=0)

    def _spin_timeout(self, plan: _Plan, timeout_ns: int) -> int:
        """The wait's timeout with the busy-wait margin: block until ``timer_spin_us`` before the next
        timer is due, poll (0) inside that margin; ``timeout_ns`` (< 0: forever) still bounds it."""
        until: int | None = None
        for tmr in plan.timers.values():
            with suppress(InvalidHandle):
                t = tmr.handle.time_until_next_call()
                if t is not None and (until is None or t < until):
                    until = t
        if until is None:
            return timeout_ns
        block = max(0, until - self._timer_spin_ns)
        return block if timeout_ns < 0 else min(timeout_ns, block)

    # -- dispatch ------------------------------------------------------------------------------------

    def _dispatch(self, plan: _Plan) -> None:
        """Run everything ``plan.ws`` reports ready; stop early if a callback changes the graph."""
        ws = plan.ws
        ready = ws.get_ready_entities("guard_condition")
        if ready and not plan.control.isdisjoint(ready):
            # Woken by the executor's guard or SIGINT: the context may have been shut down without the
            # Python shutdown callbacks (rclpy's signal handler shuts contexts down in C++).
            self._context_ok = self._context.ok()
            if not self._context_ok:
                raise ExternalShutdownException()
        ready_guards = [plan.guards[p] for p in ready if p in plan.guards]
        pending = [gc for gc in ready_guards if gc is not None]
        try:
            if plan.timers:
                for ptr in ws.get_ready_entities("timer"):
                    tmr = plan.timers.get(ptr)
                    if tmr is None:
                        continue
                    handle = tmr.handle
                    if not handle.is_timer_ready():  # rcl reports cancelled timers ready
                        continue
                    handle.call_timer()
                    cb = tmr.callback
                    if cb is not None:
                        self._call(cb, ())
                    if self._dirty or self._is_shutdown:
                        return
            max_take = self._max_take
            for ptr in ws.get_ready_entities("subscription"):
                entry = plan.subs.get(ptr)
                if entry is None:
                    continue
                take = entry.handle.take_message
                msg_type, raw, with_info = entry.msg_type, entry.raw, entry.with_info
                sub = entry.sub
                taker = entry.taker
                for _ in range(max_take):
                    got = taker.take() if taker is not None else take(msg_type, raw)
                    if got is None:
                        break
                    if entry.is_async:
                        self._call(sub.callback, got if with_info else (got[0],))
                    elif with_info:
                        sub.callback(got[0], got[1])
                    else:
                        sub.callback(got[0])
                    if self._dirty or self._is_shutdown:
                        return
            while pending:
                gc = pending.pop(0)
                gc._executor_triggered = False
                if gc.callback is not None:
                    self._call(gc.callback, ())
                if self._dirty or self._is_shutdown:
                    return
            if plan.cold_flag.is_set():
                try:
                    self._dispatch_cold(plan)
                finally:
                    plan.cold_flag.clear()
                    plan.resume.set()
        finally:
            for gc in pending:  # a guard trigger is consumed by the wait: give back the unhandled ones
                with suppress(InvalidHandle):
                    gc.trigger()
            if plan.cold_flag.is_set():  # the pass ended before the cold work: the next wait must not block
                plan.cold_ready_gc.trigger_guard_condition()

    def _dispatch_cold(self, plan: _Plan) -> None:
        """What the helper found ready (services, clients, events, waitables), through Task handlers."""
        if plan.cold_error is not None:
            error, plan.cold_error = plan.cold_error, None
            raise error
        work, plan.cold_work = plan.cold_work, []
        takes = {"client": self._take_client, "service": self._take_service, "event": self._take_waitable,
                 "waitable": self._take_waitable}
        for entity, node, kind in work:
            if kind == "event":
                entity._ready_to_take_data = True
            if not entity.callback_group.can_execute(entity):
                continue
            self._run_task(self._make_handler(entity, node, takes[kind]))
            if self._dirty or self._is_shutdown:
                return

    def _call(self, callback: Callable[..., Any], args: tuple[Any, ...]) -> None:
        """Call a plain callback inline; run a coroutine function as a Task (resumed by later passes)."""
        if inspect.iscoroutinefunction(callback):
            task = Task(callback, args, executor=self)
            with self._tasks_lock:
                self._tasks.append((task, None, None))
            self._run_task(task)
        else:
            callback(*args)

    def _run_task(self, task: Task) -> None:
        task()
        if task.done():
            with self._tasks_lock:
                self._tasks = [t for t in self._tasks if t[0] is not task]
            exc = task.exception()
            if exc is not None:
                raise exc

    def _run_tasks(self) -> None:
        """Run or resume every pending task (``create_task``, suspended coroutine callbacks)."""
        with self._tasks_lock:
            tasks = [t[0] for t in self._tasks]
        error: BaseException | None = None
        for task in tasks:
            if not task.executing() and not task.done():
                task()
                exc = task.exception() if task.done() else None
                if exc is not None and error is None:
                    error = exc
        with self._tasks_lock:
            self._tasks = [t for t in self._tasks if not t[0].done() and not t[0].cancelled()]
        if error is not None:
            raise error

_RCL_RET_SUBSCRIPTION_TAKE_FAILED = 401
"""rcl's return code when no message was waiting."""


class RawTaker:
    """Takes the serialized messages of one subscription with their full message info, GID included.

    rclpy's ``take_message`` returns the info without ``publisher_gid``; this calls
    ``rcl_take_serialized_message`` through ctypes on the rcl subscription at ``pointer``
    (``Subscription.handle.pointer``; the caller holds the handle while it takes). :meth:`take` returns
    ``(bytes, info)`` with the keys of rclpy's info plus ``publisher_gid`` (16 bytes), or ``None`` when
    nothing is waiting. :meth:`available` says whether rcl could be loaded.
    """

    _lib: Any = None

    def __init__(self, pointer: int) -> None:
        rcl, rcutils, (arr_t, info_t, default_allocator) = self._load()
        self._string_at = ctypes.string_at
        self._byref = ctypes.byref
        self._fini = rcutils.rcutils_uint8_array_fini
        self._arr = arr_t()
        self._info = info_t()
        allocator = default_allocator()
        if rcutils.rcutils_uint8_array_init(ctypes.byref(self._arr), 4096, ctypes.byref(allocator)):
            raise MemoryError("RawTaker: cannot allocate the serialization buffer")
        # arguments converted once: the call per message passes ready-made pointers
        take = rcl.rcl_take_serialized_message
        args = (ctypes.c_void_p(pointer), ctypes.byref(self._arr), ctypes.byref(self._info), None)
        self._call = lambda: take(*args)
        self._gid_at = ctypes.addressof(self._info) + info_t.publisher_gid.offset + info_t.gid_data_offset
        # the fields read per message in one unpack each (buffer pointer and length; the four numbers)
        self._arr_view, self._info_view = memoryview(self._arr).cast("B"), memoryview(self._info).cast("B")
        self._unpack_arr = struct.Struct("PN").unpack_from
        self._unpack_info = struct.Struct("qqQQ").unpack_from

    @classmethod
    def available(cls) -> bool:
        """Whether rcl's library could be loaded (the ROS wheels' ``lib/`` or the library path)."""
        try:
            cls._load()
        except OSError:
            return False
        return True

    @classmethod
    def _load(cls) -> tuple[Any, Any, Any]:
        if cls._lib is None:
            libdir = os.path.join(sys.prefix, "lib")

            def open_lib(name: str) -> Any:
                path = os.path.join(libdir, name)
                return ctypes.CDLL(path if os.path.exists(path) else name)

            rcutils, rcl = open_lib("librcutils.so"), open_lib("librcl.so")

            class Allocator(ctypes.Structure):
                _fields_ = [("allocate", ctypes.c_void_p), ("deallocate", ctypes.c_void_p),
                            ("reallocate", ctypes.c_void_p), ("zero_allocate", ctypes.c_void_p),
                            ("state", ctypes.c_void_p)]

            class Uint8Array(ctypes.Structure):  # rcutils_uint8_array_t (rcl_serialized_message_t)
                _fields_ = [("buffer", ctypes.c_void_p), ("buffer_length", ctypes.c_size_t),
                            ("buffer_capacity", ctypes.c_size_t), ("allocator", Allocator)]

            class Gid(ctypes.Structure):  # rmw_gid_t
                _fields_ = [("implementation_identifier", ctypes.c_char_p), ("data", ctypes.c_uint8 * 16)]

            class MessageInfo(ctypes.Structure):  # rmw_message_info_t
                _fields_ = [("source_timestamp", ctypes.c_int64), ("received_timestamp", ctypes.c_int64),
                            ("publication_sequence_number", ctypes.c_uint64),
                            ("reception_sequence_number", ctypes.c_uint64), ("publisher_gid", Gid),
                            ("from_intra_process", ctypes.c_bool)]
                gid_data_offset = Gid.data.offset

            rcutils.rcutils_get_default_allocator.restype = Allocator
            rcutils.rcutils_uint8_array_init.argtypes = [ctypes.POINTER(Uint8Array), ctypes.c_size_t,
                                                         ctypes.POINTER(Allocator)]
            rcutils.rcutils_uint8_array_fini.argtypes = [ctypes.POINTER(Uint8Array)]
            rcl.rcl_take_serialized_message.restype = ctypes.c_int
            cls._lib = (rcl, rcutils, (Uint8Array, MessageInfo, rcutils.rcutils_get_default_allocator))
        return cls._lib  # type: ignore[no-any-return]

    def take(self) -> tuple[bytes, dict[str, Any]] | None:
        """The next message and its info, or ``None`` when nothing is waiting."""
        ret = self._call()
        if ret:
            if ret == _RCL_RET_SUBSCRIPTION_TAKE_FAILED:
                return None
            raise RuntimeError(f"rcl_take_serialized_message failed with code {ret}")
        buffer, length = self._unpack_arr(self._arr_view)
        source, received, publication, reception = self._unpack_info(self._info_view)
        return self._string_at(buffer, length), {
            "source_timestamp": source, "received_timestamp": received,
            "publication_sequence_number": publication or None, "reception_sequence_number": reception or None,
            "publisher_gid": self._string_at(self._gid_at, 16)}

    def __del__(self) -> None:
        arr = getattr(self, "_arr", None)
        if arr is not None:
            self._fini(self._byref(arr))


_HAS_TAKER = RawTaker.available()
