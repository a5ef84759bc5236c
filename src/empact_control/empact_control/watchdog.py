"""Measurement watchdog: a stale or missing measurement puts a controller in its safe state (SPEC §5, §11).

The controllers answer every measurement; the watchdog looks at the measurement's stamp against the
controller's clock (``now_ns``: the time of the sample being answered, or of a timer tick when no
measurement arrives). It trips when

* a measurement is older than ``max_periods`` sample periods (stale), or
* the gap since the previous fresh measurement exceeds ``max_periods`` periods (missing samples), or
* no measurement has arrived for ``max_periods`` periods at a tick (:meth:`Watchdog.check`),

and it clears after ``recover`` fresh measurements in a row.

:class:`SlipMonitor` watches the estimated slip the same way: a slip far beyond the traction peak for longer
than the short slip events of §4.2 is a slip error (``/diagnostics`` ERROR) until the slip is back below the
peak.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from empact_msgs_py.types import DiagnosticLevel

__all__ = ["SlipMonitor", "Watchdog", "diagnostic_text", "part_status"]


class Watchdog:
    """Stale/missing measurement detector with a reason string for /diagnostics."""

    def __init__(self, *, period_ns: int, max_periods: int, recover: int) -> None:
        self.period_ns = int(period_ns)
        self.max_periods = int(max_periods)
        self.recover = int(recover)
        self.reset()

    @property
    def limit_ns(self) -> int:
        """Largest accepted age / gap [ns]."""
        return self.max_periods * self.period_ns

    def reset(self) -> None:
        """Forget all stamps; the watchdog is healthy until a stale sample or a timeout."""
        self.last_stamp_ns: int | None = None
        self.tripped = False
        self.reason = "ok"
        self.trips = 0
        self._good = 0

    def _trip(self, reason: str) -> None:
        if not self.tripped:
            self.trips += 1
        self.tripped = True
        self.reason = reason
        self._good = 0

    def observe(self, stamp_ns: int, now_ns: int | None = None) -> bool:
        """Register a measurement stamped ``stamp_ns`` answered at ``now_ns``; ``True`` if healthy."""
        last = self.last_stamp_ns
        if now_ns is None and not self.tripped and last is not None and \
                last < stamp_ns <= last + self.max_periods * self.period_ns:
            # the lockstep case (answered at its own stamp, the next sample within the limit): healthy
            self.last_stamp_ns = stamp_ns
            return True
        now = stamp_ns if now_ns is None else now_ns
        fresh = last is None or stamp_ns > last
        age = now - stamp_ns
        if age > self.limit_ns:
            self._trip(f"stale measurement: {age * 1e-6:.1f} ms old (limit {self.limit_ns * 1e-6:.1f} ms)")
        elif fresh and last is not None and stamp_ns - last > self.limit_ns:
            self._trip(f"missing measurements: gap of {(stamp_ns - last) * 1e-6:.1f} ms "
                       f"(limit {self.limit_ns * 1e-6:.1f} ms)")
        elif not fresh and last is not None and now - last > self.limit_ns:
            self._trip(f"no fresh measurement for {(now - last) * 1e-6:.1f} ms")
        elif self.tripped and fresh:
            self._good += 1
            if self._good >= self.recover:
                self.tripped = False
                self.reason = "ok"
        if fresh:
            self.last_stamp_ns = stamp_ns
        return not self.tripped

    def check(self, now_ns: int) -> bool:
        """Timer tick without a measurement: trips if the last one is too old; ``True`` if healthy."""
        if self.last_stamp_ns is not None and now_ns - self.last_stamp_ns > self.limit_ns:
            self._trip(f"no measurement for {(now_ns - self.last_stamp_ns) * 1e-6:.1f} ms "
                       f"(limit {self.limit_ns * 1e-6:.1f} ms)")
        return not self.tripped


class SlipMonitor:
    """Slip error detector (``slip_error_factor``, ``slip_error_time_s`` of
    :class:`~empact_control.config.ControllerConfig`; the traction peak of Figure 3.6a, §4.2's short slip events).

    |ν̂| above ``factor`` × ν_peak raises the alarm (:attr:`alarm`: the clamping floor holds), which stands until
    |ν̂| is back at or below ν_peak, on the stable side of the traction curve; an alarm standing for ``samples``
    samples is a slip error (:attr:`error`: ERROR and the recovery), cleared once |ν̂| has stayed at or below
    ν_peak for ``samples`` samples.

    Reads: |ν̂| [-], ν_peak(r_g) [-] and whether ν̂ is defined (the variator turning, App. B.2). Writes:
    :attr:`alarm`, :attr:`error` and the reason for /diagnostics. Samples where ν̂ is undefined count as back
    below the peak.
    """

    def __init__(self, *, factor: float, samples: int) -> None:
        self.factor = float(factor)
        self.samples = int(samples)
        self.reset()

    def reset(self) -> None:
        """No alarm, no error, no history."""
        self.alarm = False
        self.error = False
        self.trips = 0
        self._alarm_n = 0
        self._below = 0
        self._worst = (0.0, 0.0)  # (|ν̂|, ν_peak) at the largest |ν̂| / ν_peak of the alarm standing

    def update(self, nu_abs: float, nu_peak: float, active: bool) -> bool:
        """One sample; returns :attr:`alarm` (which :attr:`error` implies)."""
        if not self.alarm:  # the per-sample path: nothing stands, only the threshold to look at
            if not active or nu_abs <= self.factor * nu_peak:
                return False
            self.alarm = True
            self._alarm_n = 0
            self._below = 0
            self._worst = (nu_abs, nu_peak)
        stable = not active or nu_abs <= nu_peak
        self._below = self._below + 1 if stable else 0
        if not stable and nu_abs * self._worst[1] > self._worst[0] * nu_peak:
            self._worst = (nu_abs, nu_peak)
        self._alarm_n += 1
        if not self.error and self._alarm_n >= self.samples and not stable:
            self.error = True
            self.trips += 1
        if stable and not self.error:
            self.alarm = False
        if self.error and self._below >= self.samples:
            self.error = self.alarm = False
        return self.alarm

    @property
    def reason(self) -> str:
        """The slip error for /diagnostics ('' while there is none)."""
        if not self.error:
            return ""
        nu, peak = self._worst
        return (f"slip error: |ν̂| up to {nu * 100:.3g} %, beyond {self.factor:g} × the traction peak's "
                f"{peak * 100:.3g} % for {self.samples} samples; recovering at the safety clamping")


def part_status(snapshot: Mapping[str, Any], watchdog: Watchdog) -> tuple[DiagnosticLevel, str]:
    """/diagnostics level and message of one controller (K1, K2 or K3) from its ``snapshot()``: ERROR with the
    reason of a slip error (``slip_error``, :class:`SlipMonitor`); ``safe: <why>`` (WARN: the watchdog holds the
    safe state, or no command for a non-finite reference), else OK with its mode (``on``, or K3's switching
    reason), ``saturated`` / ``<mode>; saturated`` at a servo limit. The one wording of the controller nodes and
    of :meth:`empact_control.component.ComponentController.diagnostics`."""
    if snapshot.get("slip_error"):
        return DiagnosticLevel.ERROR, str(snapshot["slip_error"])
    if watchdog.tripped:
        return DiagnosticLevel.WARN, f"safe: {watchdog.reason}"
    if snapshot.get("safe"):
        return DiagnosticLevel.WARN, "safe: no command (non-finite reference)"
    mode = str(snapshot.get("mode", "on"))
    if snapshot.get("saturated"):
        mode = "saturated" if mode == "on" else f"{mode}; saturated"
    return DiagnosticLevel.OK, mode


def diagnostic_text(value: Any) -> str:
    """A /diagnostics value as text: a float with 6 significant digits, anything else as ``str``."""
    return f"{value:.6g}" if isinstance(value, float) else str(value)
