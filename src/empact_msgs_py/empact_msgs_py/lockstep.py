"""The lockstep protocol of the graph (SPEC §3), as ROS-free bookkeeping the nodes call into.

At sample k the plant publishes the measurement stamped t_k. Every node *due* at k answers with its
outputs stamped t_k; a node of rate f is due at the samples whose stamp is a multiple of its period
1/f. The plant steps to t_{k+1} only when every due answer has arrived (:class:`AnswerBarrier`).

A controller that also consumes a slower stream (K1, K2, K3 read the strategy's references) must not
depend on which of two topics the middleware delivers first: :class:`SampleSynchronizer` holds a
measurement until the references of the same sample have arrived when the strategy is due at that
sample, and otherwise pairs it with the latest references. The batch runner makes the same pairing, so
a graph run and a batch run compute the same numbers, and two graph runs give identical bags.

A node that closes a loop over another node's answer to the *previous* sample (the driver answers
sample k from the strategy's references of sample k−1, the strategy then answers k from the driver's
signals of k) holds each measurement in a :class:`FeedbackSynchronizer` until that answer has arrived.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Generic, TypeVar

from empact_msgs_py.errors import ContractError

__all__ = ["DIAGNOSTICS_STALL_S", "AnswerBarrier", "DiagnosticsSchedule", "FeedbackSynchronizer", "LockstepError",
           "SampleSynchronizer", "is_due", "period_ns"]

M = TypeVar("M")
R = TypeVar("R")


class LockstepError(ContractError, RuntimeError):
    """An answer broke the lockstep protocol (wrong stamp, duplicate, unknown topic) or never came."""


def period_ns(rate_hz: float, control_period_ns: int) -> int:
    """Period of a stream [ns], a whole multiple of the control period."""
    if rate_hz <= 0:
        raise LockstepError(f"rate must be > 0 Hz, got {rate_hz}")
    period = round(1e9 / rate_hz)
    if period % control_period_ns:
        raise LockstepError(f"a {rate_hz} Hz stream (period {period} ns) is not a whole multiple of the "
                            f"control period {control_period_ns} ns")
    return period


def is_due(stamp_ns: int, stream_period_ns: int) -> bool:
    """Whether a stream of that period answers the sample stamped ``stamp_ns``."""
    return stamp_ns % stream_period_ns == 0


@dataclass(slots=True)
class _Stream:
    period_ns: int
    last_stamp_ns: int = -1


class AnswerBarrier:
    """Which answers the plant still waits for at the current sample.

    ``expected`` maps each answering topic to its rate [Hz].
    """

    def __init__(self, expected: Mapping[str, float], control_period_ns: int = 1_000_000) -> None:
        self.control_period_ns = control_period_ns
        self._streams = {topic: _Stream(period_ns(rate, control_period_ns)) for topic, rate in expected.items()}
        self._stamp_ns = 0
        self._pending: set[str] = set()
        self.start(0)

    @property
    def topics(self) -> frozenset[str]:
        """Every topic the barrier waits for at some sample."""
        return frozenset(self._streams)

    @property
    def stamp_ns(self) -> int:
        """The sample being answered."""
        return self._stamp_ns

    def start(self, stamp_ns: int) -> None:
        """The plant has published the sample stamped ``stamp_ns``: expect its due answers."""
        if stamp_ns % self.control_period_ns:
            raise LockstepError(f"sample stamp {stamp_ns} ns is not on the {self.control_period_ns} ns grid")
        self._stamp_ns = stamp_ns
        self._pending = {t for t, s in self._streams.items() if is_due(stamp_ns, s.period_ns)}

    def offer(self, topic: str, stamp_ns: int) -> bool:
        """Record an answer; return whether it was one the current sample waits for.

        An answer for a sample other than the current one, from an unknown topic, or twice for the same
        sample, raises :class:`LockstepError`: in lockstep it means a node is out of step.
        """
        stream = self._streams.get(topic)
        if stream is None:
            raise LockstepError(f"answer on {topic!r}, which the plant does not wait for "
                                f"(known: {sorted(self._streams)})")
        if stamp_ns == stream.last_stamp_ns:
            raise LockstepError(f"{topic} answered sample {stamp_ns} ns twice")
        if stamp_ns != self._stamp_ns:
            raise LockstepError(f"{topic} answered sample {stamp_ns} ns while the plant is at {self._stamp_ns} ns")
        stream.last_stamp_ns = stamp_ns
        if topic in self._pending:
            self._pending.discard(topic)
            return True
        raise LockstepError(f"{topic} answered sample {stamp_ns} ns, at which it is not due "
                            f"(period {stream.period_ns} ns)")

    def waits_for(self, topic: str) -> bool:
        """Whether the current sample still waits for ``topic``'s answer."""
        return topic in self._pending

    def ready(self) -> bool:
        """Every due answer of the current sample is in."""
        return not self._pending

    def missing(self) -> list[str]:
        """Topics the current sample still waits for."""
        return sorted(self._pending)


class SampleSynchronizer(Generic[M, R]):
    """Pairs each measurement with the references valid at its sample, deterministically.

    ``ref_period_ns`` is the references' period; ``initial`` the references used before the first
    one arrives when none is due (``None`` = the consumer handles "no reference yet").
    """

    def __init__(self, ref_period_ns: int, initial: R | None = None) -> None:
        self.ref_period_ns = ref_period_ns
        self._latest: R | None = initial
        self._latest_stamp = -1
        self._refs: deque[tuple[int, R]] = deque()
        self._meas: deque[tuple[int, M]] = deque()

    def offer_references(self, stamp_ns: int, refs: R) -> list[tuple[M, R | None]]:
        """Add references stamped ``stamp_ns``; return the measurements that became ready."""
        if stamp_ns <= self._latest_stamp or (self._refs and stamp_ns <= self._refs[-1][0]):
            raise LockstepError(f"references stamped {stamp_ns} ns arrived out of order")
        self._refs.append((stamp_ns, refs))
        return self._drain()

    def offer_measurement(self, stamp_ns: int, meas: M) -> list[tuple[M, R | None]]:
        """Add a measurement; return the measurements that are ready, in stamp order."""
        if self._meas and stamp_ns <= self._meas[-1][0]:
            raise LockstepError(f"measurement stamped {stamp_ns} ns arrived out of order")
        self._meas.append((stamp_ns, meas))
        return self._drain()

    def pending(self) -> int:
        """Measurements waiting for their references."""
        return len(self._meas)

    def _drain(self) -> list[tuple[M, R | None]]:
        ready: list[tuple[M, R | None]] = []
        while self._meas:
            stamp, meas = self._meas[0]
            # Adopt every reference sample up to this measurement's stamp.
            while self._refs and self._refs[0][0] <= stamp:
                self._latest_stamp, self._latest = self._refs.popleft()
            if is_due(stamp, self.ref_period_ns) and self._latest_stamp != stamp:
                break  # the references of this very sample are still on their way
            self._meas.popleft()
            ready.append((meas, self._latest))
        return ready


class FeedbackSynchronizer(Generic[M, R]):
    """Pairs each measurement with another node's answer to the measurement released before it.

    The first measurement is released at once with ``initial``; every later one waits until feedback
    stamped at or after the previously released measurement has arrived and is paired with the latest
    feedback stamped before it. Offer only the measurements the node answers (e.g. its due samples):
    the feedback loop runs at the node's own rate.
    """

    def __init__(self, initial: R | None = None) -> None:
        self._latest: R | None = initial
        self._latest_stamp = -1
        self._previous: int | None = None
        self._feedback: deque[tuple[int, R]] = deque()
        self._meas: deque[tuple[int, M]] = deque()

    @property
    def latest_stamp_ns(self) -> int:
        """Stamp of the feedback the last released measurement was paired with (-1: none)."""
        return self._latest_stamp

    def offer_feedback(self, stamp_ns: int, feedback: R) -> list[tuple[M, R | None]]:
        """Add feedback stamped ``stamp_ns``; return the measurements that became ready."""
        last = self._feedback[-1][0] if self._feedback else self._latest_stamp
        if stamp_ns <= last:
            raise LockstepError(f"feedback stamped {stamp_ns} ns arrived out of order (after {last} ns)")
        self._feedback.append((stamp_ns, feedback))
        return self._drain()

    def offer_measurement(self, stamp_ns: int, meas: M) -> list[tuple[M, R | None]]:
        """Add a measurement; return the measurements that are ready, in stamp order."""
        last = self._meas[-1][0] if self._meas else self._previous
        if last is not None and stamp_ns <= last:
            raise LockstepError(f"measurement stamped {stamp_ns} ns arrived out of order (after {last} ns)")
        self._meas.append((stamp_ns, meas))
        return self._drain()

    def pending(self) -> int:
        """Measurements waiting for feedback."""
        return len(self._meas)

    def _drain(self) -> list[tuple[M, R | None]]:
        ready: list[tuple[M, R | None]] = []
        while self._meas:
            stamp, meas = self._meas[0]
            while self._feedback and self._feedback[0][0] < stamp:
                self._latest_stamp, self._latest = self._feedback.popleft()
            if self._previous is not None and self._latest_stamp < self._previous:
                break  # the answer to the previous measurement is still on its way
            self._meas.popleft()
            self._previous = stamp
            ready.append((meas, self._latest))
        return ready


DIAGNOSTICS_STALL_S = 10.0
"""Wall time without a new sample after which a node's periodic /diagnostics fall back to the wall clock
[s], for nodes without a stale-input timeout of their own: far beyond any lockstep sample of a working
run, and beyond the start-up of a graph of node processes."""


class DiagnosticsSchedule:
    """When a node's periodic ``/diagnostics`` are due: on sim time, with a wall-clock fallback.

    :meth:`on_sample` is called with the stamp of every sample the node handles: a status is due at the
    first sample and whenever the stamp crosses a whole ``period_ns`` of sim time, so two lockstep runs
    give the same statuses at the same stamps (in free-run sim time is wall time anyway). Only while sim
    time stands still — before the first sample, at a stopped input or a stalled run — does
    :meth:`on_wall` make one due every ``period_ns`` of wall time once ``stall_s`` of wall time has passed
    since the last sample (or since ``start_wall_s``), so an operator still sees the node's (safe) state.
    """

    def __init__(self, *, stall_s: float, start_wall_s: float, period_ns: int = 1_000_000_000) -> None:
        if period_ns <= 0:
            raise LockstepError(f"diagnostics period {period_ns} ns must be > 0")
        self.period_ns = period_ns
        self.stall_s = float(stall_s)
        self._second: int | None = None
        self._stamp_ns: int | None = None
        self._sample_wall = float(start_wall_s)
        self._last_wall: float | None = None

    @property
    def stamp_ns(self) -> int:
        """The sim time of the last sample handled (0 before the first): the stamp of a status now."""
        return self._stamp_ns if self._stamp_ns is not None else 0

    def on_sample(self, stamp_ns: int, wall_s: float) -> bool:
        """The node handled the sample stamped ``stamp_ns`` at wall time ``wall_s`` [s]; whether a status is due."""
        self._sample_wall = wall_s
        if self._stamp_ns is not None and stamp_ns <= self._stamp_ns:
            return False
        self._stamp_ns = stamp_ns
        second = stamp_ns // self.period_ns
        if second == self._second:
            return False
        self._second = second
        return True

    def on_wall(self, wall_s: float) -> bool:
        """A wall-clock tick at ``wall_s`` [s]; whether a fallback status is due (sim time stands still)."""
        if wall_s - self._sample_wall < self.stall_s:
            self._last_wall = None
            return False
        if self._last_wall is not None and wall_s - self._last_wall < self.period_ns * 1e-9:
            return False
        self._last_wall = wall_s
        return True
