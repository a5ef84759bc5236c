"""Measurement watchdog: a stale or missing measurement puts a controller in its safe state (SPEC §5, §11).

The controllers answer every measurement; the watchdog looks at the measurement's stamp against the
controller's clock (``now_ns``: the time of the sample being answered, or of a timer tick when no
measurement arrives). It trips when

* a measurement is older than ``max_periods`` sample periods (stale), or
* the gap since the previous fresh measurement exceeds ``max_periods`` periods (missing samples), or
* no measurement has arrived for ``max_periods`` periods at a tick (:meth:`Watchdog.check`),

and it clears after ``recover`` fresh measurements in a row.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from empact_msgs_py.types import DiagnosticLevel

__all__ = ["Watchdog", "diagnostic_text", "part_status"]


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


def part_status(snapshot: Mapping[str, Any], watchdog: Watchdog) -> tuple[DiagnosticLevel, str]:
    """/diagnostics level and message of one controller (K1, K2 or K3) from its ``snapshot()``: ``safe: <why>``
    (WARN: the watchdog holds the safe state, or no command for a non-finite reference), else OK with its mode
    (``on``, or K3's switching reason), ``saturated`` / ``<mode>; saturated`` at a servo limit. The one wording
    of the controller nodes and of :meth:`empact_control.component.ComponentController.diagnostics`."""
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
