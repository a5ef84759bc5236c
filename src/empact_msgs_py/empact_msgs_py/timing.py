"""A node's callback timing for ``/diagnostics``, without ROS: how long its callbacks run and, for the
free-run plant's 1 kHz tick, how regular their period is, over the window between two periodic statuses,
judged against warn and error thresholds.

The convention is ros2_control's controller manager (Jazzy), which reports each controller's execution
time and periodicity on ``/diagnostics`` and raises the status to WARN or ERROR by the parameters
``diagnostics.threshold.controllers.execution_time.mean_error.{warn,error}`` and
``diagnostics.threshold.controllers.periodicity.mean_error.{warn,error}``. Here every node declares
``diagnostics.execution_time.warn_us`` and ``…error_us``, and the plant ``diagnostics.period.warn_us``
and ``…error_us`` too (:data:`PARAMETERS`). As there, only the loop that owns the clock is judged on
its period — the free-run plant; the other nodes answer its samples, so their periodicity is the
plant's — and a node allowed a longer period (a 100 Hz source) may take longer
(:meth:`TimingThresholds.for_period`).

Use: a node takes ``start = time.perf_counter_ns()`` when a timed callback begins and calls
:meth:`CallbackTiming.record` (for the periodic tick :meth:`CallbackTiming.record_tick`) when it ends;
each periodic status calls :meth:`CallbackTiming.take`, which returns the :class:`TimingWindow` since
the previous one, judged, and starts the next. Start-up is not measured: records of callbacks that began
before :meth:`CallbackTiming.open` are dropped (a node opens its timing after its first answer, which
loads the compiled kernels). Times are wall clock, so they differ from run to run, in lockstep too.

The verdict of a window (:meth:`TimingWindow.level`):

* a *deadline miss* is a callback that ran longer than ``execution_time.error_us``, or a tick that came
  more than ``period.error_us`` later than the nominal period after the previous one; misses are
  counted, and judged by their share, so that one preempted callback does not flip the level;
* ERROR: the mean execution time is above ``execution_time.error_us`` (the node cannot keep its rate),
  or more than :data:`LATE_SHARE` of the periodic callback's ticks missed their deadline;
* WARN: the mean execution time is above ``execution_time.warn_us``, or more than :data:`LATE_SHARE` of
  the periods are off the nominal by more than ``period.warn_us`` (the window misses SPEC §10's p99
  target).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

from empact_msgs_py.errors import ContractError
from empact_msgs_py.types import DiagnosticLevel, DiagnosticStatus

__all__ = ["LATE_SHARE", "PARAMETERS", "TIMING_SUFFIX", "VALUE_KEYS", "CallbackTiming", "TimingError",
           "TimingThresholds", "TimingWindow", "declare_thresholds"]

TIMING_SUFFIX = "/timing"
"""Suffix of the status name that carries a node's timing (:meth:`TimingWindow.status`)."""

LATE_SHARE = 0.01
"""Share of a window's periods (or ticks) that may be late (or miss their deadline) before the level rises:
SPEC §10 states the free-run target as the 99th percentile of the period error."""

PARAMETERS: Mapping[str, tuple[str, str]] = {
    "execution_warn_us": (
        "diagnostics.execution_time.warn_us",
        "mean execution time of the node's timed callbacks over a /diagnostics window (one second) above which "
        "the status is WARN [µs]; default: half the node's answer period (500 µs at the 1 kHz sample rate of "
        "SPEC §10), after ros2_control's diagnostics.threshold.controllers.execution_time.mean_error.warn"),
    "execution_error_us": (
        "diagnostics.execution_time.error_us",
        "mean execution time above which the status is ERROR, and the longest a single callback may run before "
        "it counts as a missed deadline [µs]; default: the node's answer period (1000 µs at 1 kHz, SPEC §10)"),
    "period_warn_us": (
        "diagnostics.period.warn_us",
        "free-run plant: a 1 ms tick whose period is off by more than this is late, and more than 1 % late "
        "ticks in a window is WARN [µs]; default 200 µs, SPEC §10's p99 period-error target (lockstep: unused)"),
    "period_error_us": (
        "diagnostics.period.error_us",
        "free-run plant: a tick more than this later than the 1 ms period is a missed deadline, and more than "
        "1 % missed in a window is ERROR [µs]; default 500 µs, half a period: a later tick is a skipped "
        "sample, as samples_skipped counts it (lockstep: unused)"),
}
"""The ROS parameter of each :class:`TimingThresholds` field: its name and description."""

VALUE_KEYS = ("exec_count", "exec_mean_us", "exec_max_us", "deadline_misses", "deadline_misses_total",
              "period_mean_us", "period_max_us", "period_error_max_us", "period_late")
"""Every ``/diagnostics`` value a :class:`TimingWindow` may carry (the period's only for a periodic callback)."""

_CLOSED = sys.maxsize
"""The opening time of timing that has not opened: every start is before it."""


class TimingError(ContractError, ValueError):
    """A timing threshold is invalid: the message names the parameter and the value."""


@dataclass(frozen=True, slots=True)
class TimingThresholds:
    """The warn and error thresholds of a node's timing [µs]; the ROS parameters of :data:`PARAMETERS`."""

    execution_warn_us: float = 500.0
    """Mean execution time above which the status is WARN: half the 1 ms sample period (SPEC §10)."""
    execution_error_us: float = 1000.0
    """Mean execution time above which the status is ERROR, and the longest a callback may run before it
    misses its deadline: the 1 ms sample period (SPEC §10)."""
    period_warn_us: float = 200.0
    """Period error beyond which a tick is late (more than :data:`LATE_SHARE` late: WARN): SPEC §10's p99
    period-error target."""
    period_error_us: float = 500.0
    """How much longer than nominal a period may be before its tick misses its deadline (more than
    :data:`LATE_SHARE`: ERROR): half a period, beyond which the plant counts a skipped sample."""

    def __post_init__(self) -> None:
        for attr, (name, _) in PARAMETERS.items():
            value = getattr(self, attr)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value > 0):
                raise TimingError(f"{name} = {value!r}: must be a finite number of µs > 0")
        for warn, error in (("execution_warn_us", "execution_error_us"), ("period_warn_us", "period_error_us")):
            if getattr(self, warn) > getattr(self, error):
                raise TimingError(f"{PARAMETERS[warn][0]} = {getattr(self, warn):g} µs: above "
                                  f"{PARAMETERS[error][0]} = {getattr(self, error):g} µs")

    @classmethod
    def for_period(cls, period_ns: int) -> TimingThresholds:
        """The defaults of a node that answers every ``period_ns``: execution time WARN above half of it,
        ERROR above all of it (ros2_control lets an asynchronous controller take up to its own period)."""
        if period_ns <= 0:
            raise TimingError(f"answer period {period_ns} ns: must be > 0")
        return cls(execution_warn_us=period_ns / 2000.0, execution_error_us=period_ns / 1000.0)


def declare_thresholds(declare: Callable[[str, float, str], Any], defaults: TimingThresholds, *,
                       period: bool = False, node: str = "") -> TimingThresholds:
    """Declare the thresholds' ROS parameters through ``declare(name, default, description)`` (the node's
    own declaration, which returns the value given) and return the thresholds they set; ``period``: the
    period's too (the plant). An invalid value raises :class:`TimingError` naming ``node`` and the parameter."""
    given = {attr: float(declare(name, getattr(defaults, attr), description))
             for attr, (name, description) in PARAMETERS.items() if period or not attr.startswith("period")}
    try:
        return replace(defaults, **given)
    except TimingError as exc:
        raise TimingError(f"{node}.{exc}" if node else str(exc)) from None


@dataclass(frozen=True, slots=True)
class TimingWindow:
    """A node's timing between two periodic statuses, and its verdict."""

    callbacks: int
    """Timed callbacks that ran in the window."""
    exec_mean_us: float
    """Their mean execution time [µs] (0 without callbacks)."""
    exec_max_us: float
    """Their longest execution time [µs]."""
    misses: int
    """Deadline misses in the window."""
    misses_total: int
    """Deadline misses since the timing opened."""
    thresholds: TimingThresholds
    """The thresholds the window is judged by."""
    period_ns: int | None = None
    """Nominal period of the periodic callback [ns]; ``None``: no periodic callback (no period values)."""
    ticks: int = 0
    """Periods measured (ticks that had a previous tick in the open timing)."""
    period_mean_us: float = 0.0
    """Mean period [µs]."""
    period_max_us: float = 0.0
    """Longest period [µs]."""
    period_error_max_us: float = 0.0
    """Largest |period − nominal| [µs]."""
    late: int = 0
    """Periods off the nominal by more than ``period_warn_us``."""

    @property
    def verdict(self) -> tuple[DiagnosticLevel, str]:
        """The window's level and why (``''`` when OK); see the module docstring."""
        th = self.thresholds
        level, why = DiagnosticLevel.OK, []
        if self.callbacks and self.exec_mean_us > th.execution_warn_us:
            error = self.exec_mean_us > th.execution_error_us
            name, limit = PARAMETERS["execution_error_us" if error else "execution_warn_us"][0], (
                th.execution_error_us if error else th.execution_warn_us)
            level = DiagnosticLevel.ERROR if error else DiagnosticLevel.WARN
            why.append(f"execution time {self.exec_mean_us:.0f} µs on average, above {name} = {limit:g} µs")
        if self.period_ns is not None:
            nominal_us = self.period_ns / 1000.0
            if self.misses > LATE_SHARE * self.callbacks:
                level = DiagnosticLevel.ERROR
                why.append(f"{self.misses} of {self.callbacks} ticks missed their deadline (a period over "
                           f"{nominal_us + th.period_error_us:g} µs or a tick over {th.execution_error_us:g} µs)")
            elif self.late > LATE_SHARE * self.ticks:
                level = max(level, DiagnosticLevel.WARN)
                why.append(f"{self.late} of {self.ticks} periods off {nominal_us:g} µs by more than "
                           f"{PARAMETERS['period_warn_us'][0]} = {th.period_warn_us:g} µs")
        return level, "; ".join(why)

    @property
    def level(self) -> DiagnosticLevel:
        """The window's level: OK, WARN or ERROR."""
        return self.verdict[0]

    def values(self) -> dict[str, str]:
        """The ``/diagnostics`` values (:data:`VALUE_KEYS`; the period's for a periodic callback only)."""
        out = {"exec_count": str(self.callbacks), "exec_mean_us": f"{self.exec_mean_us:.1f}",
               "exec_max_us": f"{self.exec_max_us:.1f}", "deadline_misses": str(self.misses),
               "deadline_misses_total": str(self.misses_total)}
        if self.period_ns is not None:
            out.update(period_mean_us=f"{self.period_mean_us:.1f}", period_max_us=f"{self.period_max_us:.1f}",
                       period_error_max_us=f"{self.period_error_max_us:.1f}", period_late=str(self.late))
        return out

    def status(self, node: DiagnosticStatus) -> DiagnosticStatus:
        """The window as a status of its own beside the node's (``<name>/timing``, the node's hardware id):
        its verdict as level and message, :meth:`values` as values. Kept apart so that the node's own status
        stays the same from run to run in lockstep (issue 20) while the wall-clock timing varies."""
        level, why = self.verdict
        return replace(node, name=node.name + TIMING_SUFFIX, level=level, message=why or "ok",
                       values=self.values())


class CallbackTiming:
    """Execution times and periods of a node's timed callbacks over the current window (integer ns).

    ``period_ns``: the nominal period of the periodic callback timed with :meth:`record_tick` (the free-run
    plant's tick), ``None`` for a node without one. ``clock`` is the clock the callers' ``start`` values come
    from (:func:`time.perf_counter_ns`). Each record is two clock reads and a few integer operations.
    """

    __slots__ = ("_budget_ns", "_clock", "_count", "_last_start_ns", "_late", "_late_hi_ns", "_late_lo_ns",
                 "_max_ns", "_miss_ns", "_misses", "_misses_total", "_open_ns", "_period_max_ns", "_period_min_ns",
                 "_period_sum_ns", "_sum_ns", "_thresholds", "_ticks", "period_ns")

    _count: int
    _sum_ns: int
    _max_ns: int
    _misses: int
    _ticks: int
    _period_sum_ns: int
    _period_max_ns: int
    _period_min_ns: int
    _late: int
    _budget_ns: int
    _late_hi_ns: int
    _late_lo_ns: int
    _miss_ns: int

    def __init__(self, thresholds: TimingThresholds | None = None, *, period_ns: int | None = None,
                 clock: Callable[[], int] = time.perf_counter_ns) -> None:
        if period_ns is not None and period_ns <= 0:
            raise TimingError(f"nominal period {period_ns} ns: must be > 0")
        self.period_ns = period_ns
        self._clock = clock
        self._open_ns = _CLOSED
        self._last_start_ns = -1
        self._misses_total = 0
        self.thresholds = thresholds if thresholds is not None else TimingThresholds()
        self._reset()

    @property
    def thresholds(self) -> TimingThresholds:
        """The thresholds the windows are judged by."""
        return self._thresholds

    @thresholds.setter
    def thresholds(self, value: TimingThresholds) -> None:
        self._thresholds = value
        self._budget_ns = round(value.execution_error_us * 1000.0)
        if self.period_ns is None:  # no nominal: periods are measured, never late
            self._late_hi_ns, self._late_lo_ns, self._miss_ns = _CLOSED, -1, _CLOSED
        else:
            self._late_hi_ns = self.period_ns + round(value.period_warn_us * 1000.0)
            self._late_lo_ns = self.period_ns - round(value.period_warn_us * 1000.0)
            self._miss_ns = self.period_ns + round(value.period_error_us * 1000.0)

    @property
    def opened(self) -> bool:
        """Whether the timing has opened (records count)."""
        return self._open_ns != _CLOSED

    def open(self) -> None:
        """Start measuring (the first call only): callbacks that began before now are start-up."""
        if self._open_ns == _CLOSED:
            self._open_ns = self._clock()

    def record(self, start_ns: int) -> None:
        """A timed callback that began at ``start_ns`` ends now."""
        if start_ns < self._open_ns:
            return
        ns = self._clock() - start_ns
        self._count += 1
        self._sum_ns += ns
        if ns > self._max_ns:  # noqa: PLR1730 (a compare costs less than calling max() on every record)
            self._max_ns = ns
        if ns > self._budget_ns:
            self._misses += 1

    def record_tick(self, start_ns: int) -> None:
        """A tick of the periodic callback that began at ``start_ns`` ends now: its execution time, and its
        period from the previous tick's start; one deadline miss if either is over its limit."""
        end = self._clock()
        last, self._last_start_ns = self._last_start_ns, start_ns
        if start_ns < self._open_ns:
            return
        ns = end - start_ns
        self._count += 1
        self._sum_ns += ns
        if ns > self._max_ns:  # noqa: PLR1730 (a compare costs less than calling max() on every record)
            self._max_ns = ns
        missed = ns > self._budget_ns
        if last >= self._open_ns:  # a period that began in start-up is not one
            period = start_ns - last
            self._ticks += 1
            self._period_sum_ns += period
            if period > self._period_max_ns:  # noqa: PLR1730
                self._period_max_ns = period
            if period < self._period_min_ns:  # noqa: PLR1730
                self._period_min_ns = period
            if period > self._late_hi_ns or period < self._late_lo_ns:
                self._late += 1
            if period > self._miss_ns:
                missed = True
        if missed:
            self._misses += 1

    def statuses(self, node: DiagnosticStatus, *, periodic: bool = True) -> tuple[DiagnosticStatus, ...]:
        """A ``/diagnostics`` message's statuses: ``node``'s, and for a periodic status the timing window since
        the last one beside it (:meth:`take`, :meth:`TimingWindow.status`); an event's status goes alone."""
        return (node, self.take().status(node)) if periodic else (node,)

    def take(self) -> TimingWindow:
        """The window since the previous :meth:`take` and its verdict; the next window starts."""
        n, ticks = self._count, self._ticks
        self._misses_total += self._misses
        period: dict[str, Any] = {}
        if self.period_ns is not None and ticks:
            nominal = self.period_ns
            period = {"ticks": ticks, "period_mean_us": self._period_sum_ns / ticks / 1000.0,
                      "period_max_us": self._period_max_ns / 1000.0,
                      "period_error_max_us": max(self._period_max_ns - nominal, nominal - self._period_min_ns) / 1000.0,
                      "late": self._late}
        window = TimingWindow(callbacks=n, exec_mean_us=self._sum_ns / n / 1000.0 if n else 0.0,
                              exec_max_us=self._max_ns / 1000.0, misses=self._misses,
                              misses_total=self._misses_total, thresholds=self._thresholds,
                              period_ns=self.period_ns, **period)
        self._reset()
        return window

    def _reset(self) -> None:
        self._count = 0
        self._sum_ns = 0
        self._max_ns = 0
        self._misses = 0
        self._ticks = 0
        self._period_sum_ns = 0
        self._period_max_ns = 0
        self._period_min_ns = _CLOSED
        self._late = 0
