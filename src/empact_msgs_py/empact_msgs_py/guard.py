"""What a node does with each input message before its core sees it, without ROS (SPEC §11).

A rig does not stop for one bad sample. :class:`InputGuard` takes every message a node receives — the
parsed message or the :class:`~empact_msgs_py.errors.MessageError` that parsing raised, its stamp and
who sent it — and decides:

* ``ACCEPT`` — good: the node uses it (and the guard remembers it as the topic's last good value);
* ``HOLD`` — rejected, but it stands for a sample the node has not handled yet: the node handles that
  sample with the last good value (:attr:`Decision.held`, ``None`` before the first), so a lockstep
  peer waiting for the answer does not stall and the node's watchdog sees no fresh input;
* ``DROP`` — rejected, and there is nothing to answer: a duplicate (a sample already taken), an
  unreadable stamp, a message from another run's namespace;
* ``STOP`` — rejected under :attr:`Policy.STOP` (a lockstep run that must not continue on held
  values): the node raises :class:`InputError`, whose message names topic, sender and reason.

Rejections are counted per topic and reason; :meth:`InputGuard.diagnostic_values` gives the counts and
the last rejection of each topic (its sender and what was wrong) for ``/diagnostics``, and
:meth:`InputGuard.take_new` the rejections of a kind not yet reported, for one event-driven WARN each.
Foreign messages (another run's namespace) are never held and never stop the run: they are not part of
this graph.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum, StrEnum
from typing import Any, NamedTuple

from empact_msgs_py.errors import MessageError
from empact_msgs_py.lockstep import LockstepError

__all__ = [
    "REASONS",
    "Bounds",
    "Decision",
    "InputError",
    "InputGuard",
    "Policy",
    "Rejection",
    "Verdict",
    "clamping_bounds",
    "servo_bounds",
]

REASONS = ("foreign", "malformed", "out of range", "duplicate", "out of step")
"""Why a message is rejected: another run's namespace, not a valid message (non-finite, wrong joints,
truncated), a value outside its physical bound, a second message for a sample already taken (its stamp
is not after the topic's latest), a stamp other than the one the node takes now (a lockstep answer to a
sample that is not the current one)."""

Bounds = Mapping[str, tuple[float, float]]
"""Per message field: the closed interval [low, high] of its physical values (SI, as the field)."""


def servo_bounds(t_max: float) -> Bounds:
    """Bounds of a servo torque command ``T``: the servo's torque limit ±T_max [N·m]."""
    if not (math.isfinite(t_max) and t_max > 0):
        raise ValueError(f"servo torque limit T_max = {t_max!r} N·m: must be finite and > 0")
    return {"T": (-t_max, t_max)}


def clamping_bounds(t_max: float) -> Bounds:
    """Bounds of the slip controller's command ``T``: a clamping torque in [0, T_max] [N·m]. K3 only ever
    clamps (its output is limited to [T_ms_min ≥ 0, T_max]), so a negative one is a fault, and taking it
    would let one faulty K3 cancel K2's torque on the same servo and unclamp the belt."""
    return {"T": (0.0, servo_bounds(t_max)["T"][1])}


class Policy(StrEnum):
    """What a rejected message that stands for a sample does: ``hold`` the last good value and go on, or
    ``stop`` the run (for lockstep runs that must not continue on held values)."""

    HOLD = "hold"
    STOP = "stop"


class Verdict(Enum):
    """What the node does with one message (see the module docstring)."""

    ACCEPT = "accept"
    HOLD = "hold"
    DROP = "drop"
    STOP = "stop"


class InputError(LockstepError):
    """A rejected input under :attr:`Policy.STOP` (lockstep): the run ends, naming topic, sender and reason."""


@dataclass(frozen=True, slots=True)
class Rejection:
    """One rejected message: on which topic, from whom, why, and for which sample (``None``: unreadable)."""

    topic: str
    sender: str
    reason: str
    detail: str
    stamp_ns: int | None

    def __str__(self) -> str:
        at = f" at t = {self.stamp_ns * 1e-9:.3f} s" if self.stamp_ns is not None else ""
        return f"{self.topic} from {self.sender}{at}: {self.reason}: {self.detail}"


class Decision(NamedTuple):
    """The guard's verdict on one message; ``message`` is the accepted one, ``held`` the topic's last good
    value (for ``HOLD``), ``rejection`` what was wrong (``None`` when accepted). A named tuple: one is
    made per message a node receives."""

    verdict: Verdict
    message: Any = None
    held: Any = None
    rejection: Rejection | None = None


_ACCEPT = Verdict.ACCEPT


class InputGuard:
    """Validates, counts and holds a node's inputs (see the module docstring).

    ``node`` names the node in messages; ``policy`` is what a rejected message that stands for a sample
    does; ``bounds`` maps a topic to the bounds of its fields (:data:`Bounds`), checked after parsing.
    Stamps must increase per topic: the graph has one publisher per topic and it answers each sample once.
    """

    __slots__ = ("_bounds", "_last", "_last_stamp", "_reported", "counts", "last_rejection", "node", "policy")

    def __init__(self, node: str, *, policy: Policy | str = Policy.HOLD,
                 bounds: Mapping[str, Bounds] | None = None) -> None:
        try:
            self.policy = Policy(policy)
        except ValueError:
            raise ValueError(f"{node}: input policy {policy!r} must be one of "
                             f"{', '.join(p.value for p in Policy)}") from None
        self.node = node
        self._bounds: dict[str, tuple[tuple[str, float, float], ...]] = {
            topic: tuple((name, float(lo), float(hi)) for name, (lo, hi) in fields.items())
            for topic, fields in (bounds or {}).items()}
        self._last: dict[str, Any] = {}
        self._last_stamp: dict[str, int] = {}
        self._reported: set[tuple[str, str]] = set()
        self.counts: dict[tuple[str, str], int] = {}
        """Rejections per (topic, reason)."""
        self.last_rejection: dict[str, Rejection] = {}
        """The latest rejection per topic."""

    def check(self, topic: str, parsed: Any, *, stamp_ns: int | None, sender: str, foreign: bool = False,
              expected_ns: int | None = None) -> Decision:
        """The verdict on one message of ``topic``: ``parsed`` is the typed message or the
        :class:`MessageError` parsing raised; ``stamp_ns`` its stamp (read from the header when parsing
        failed; ``None``: unreadable); ``sender`` the publishing node's full name; ``foreign`` whether it
        belongs to another run (:func:`empact_msgs_py.ros.is_foreign`); ``expected_ns`` the only stamp the
        node takes now (a lockstep plant: the current sample; -1: none), ``None``: any newer one."""
        if foreign:
            return self._reject(topic, sender, "foreign", "a publisher outside this run's namespace", stamp_ns,
                                None, hold=False)
        if isinstance(parsed, MessageError):
            return self._reject(topic, sender, "malformed", str(parsed), stamp_ns, expected_ns)
        stamp_ns = parsed.stamp_ns
        bounds = self._bounds.get(topic)
        if bounds:
            for name, lo, hi in bounds:
                value = getattr(parsed, name)
                if not lo <= value <= hi:
                    return self._reject(topic, sender, "out of range",
                                        f"{type(parsed).__name__}.{name} = {value!r} outside [{lo:g}, {hi:g}]",
                                        stamp_ns, expected_ns)
        last = self._last_stamp.get(topic)
        if last is not None and stamp_ns <= last:
            return self._reject(topic, sender, "duplicate", f"stamp {stamp_ns} ns: sample already taken (latest "
                                f"{last} ns)", stamp_ns, None, hold=False)
        if expected_ns is not None and stamp_ns != expected_ns:
            now = f"the node is at {expected_ns} ns" if expected_ns >= 0 else "the node takes none now"
            return self._reject(topic, sender, "out of step", f"stamp {stamp_ns} ns, {now}", stamp_ns, None,
                                hold=False)
        self._last_stamp[topic] = stamp_ns
        self._last[topic] = parsed
        return Decision(_ACCEPT, parsed)

    def _reject(self, topic: str, sender: str, reason: str, detail: str, stamp_ns: int | None,
                expected_ns: int | None, *, hold: bool = True) -> Decision:
        rejection = Rejection(topic, sender, reason, detail, stamp_ns)
        key = (topic, reason)
        self.counts[key] = self.counts.get(key, 0) + 1
        self.last_rejection[topic] = rejection
        last = self._last_stamp.get(topic)
        new_sample = hold and stamp_ns is not None and (last is None or stamp_ns > last) and (
            expected_ns is None or stamp_ns == expected_ns)
        if not new_sample:
            return Decision(Verdict.DROP, rejection=rejection)
        if self.policy is Policy.STOP:
            return Decision(Verdict.STOP, rejection=rejection)
        # the held value stands for this sample: a later message for the same stamp is a duplicate
        self._last_stamp[topic] = stamp_ns  # type: ignore[assignment]
        return Decision(Verdict.HOLD, held=self._last.get(topic), rejection=rejection)

    def error(self, decision: Decision) -> InputError:
        """The :class:`InputError` that ends the run for a ``STOP`` decision (one line)."""
        return InputError(f"{self.node}: rejected input, policy stop: {decision.rejection}")

    def rejected(self, topic: str | None = None) -> int:
        """Rejections of ``topic`` (``None``: of every topic)."""
        return sum(n for (t, _), n in self.counts.items() if topic is None or t == topic)

    def take_new(self) -> list[Rejection]:
        """The latest rejection of each (topic, reason) not reported before, once: a node publishes one
        event-driven WARN for them and leaves the rest to its periodic /diagnostics."""
        new = [r for (t, reason), _ in self.counts.items()
               if (t, reason) not in self._reported and (r := self.last_rejection[t]).reason == reason]
        self._reported.update((r.topic, r.reason) for r in new)
        return new

    def diagnostic_values(self) -> dict[str, str]:
        """/diagnostics values: ``rejected <topic>`` → counts by reason, ``last rejected <topic>`` → the
        latest rejection (sender, sample, what was wrong); empty while nothing was rejected."""
        values: dict[str, str] = {}
        for topic in sorted({t for t, _ in self.counts}):
            counts = [f"{reason} {n}" for (t, reason), n in sorted(self.counts.items()) if t == topic]
            values[f"rejected {topic}"] = ", ".join(counts)
            values[f"last rejected {topic}"] = str(self.last_rejection[topic])
        return values

    def summary(self) -> str:
        """One line for a /diagnostics message: ``rejected <n> input(s): <topic> from <sender> (<reason>) …``."""
        if not self.counts:
            return ""
        parts = [f"{r.topic} from {r.sender} ({r.reason})" for _, r in sorted(self.last_rejection.items())]
        return f"rejected {self.rejected()} input(s): " + "; ".join(parts)
