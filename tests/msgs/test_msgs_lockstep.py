"""Lockstep bookkeeping: who is due, what the plant waits for, deterministic pairing."""

from __future__ import annotations

import itertools
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from empact_msgs_py.lockstep import (
    AnswerBarrier,
    FeedbackSynchronizer,
    LockstepError,
    SampleSynchronizer,
    period_ns,
)

MS = 1_000_000


def test_barrier_waits_for_due_answers_only() -> None:
    b = AnswerBarrier({"k1": 1000.0, "strategy": 100.0})
    assert b.missing() == ["k1", "strategy"]  # both due at t = 0
    assert b.offer("k1", 0)
    assert not b.ready()
    assert b.offer("strategy", 0)
    assert b.ready()
    b.start(1 * MS)
    assert b.missing() == ["k1"]  # the 100 Hz stream is not due at 1 ms
    b.offer("k1", MS)
    assert b.ready()
    b.start(10 * MS)
    assert b.missing() == ["k1", "strategy"]


def test_barrier_rejects_out_of_step_answers() -> None:
    b = AnswerBarrier({"k1": 1000.0, "strategy": 100.0})
    with pytest.raises(LockstepError, match="while the plant is at 0 ns"):
        b.offer("k1", MS)
    b.offer("k1", 0)
    with pytest.raises(LockstepError, match="twice"):
        b.offer("k1", 0)
    with pytest.raises(LockstepError, match="does not wait for"):
        b.offer("k9", 0)
    b.offer("strategy", 0)
    b.start(MS)
    with pytest.raises(LockstepError, match="not due"):
        b.offer("strategy", MS)


def test_period_must_be_a_multiple_of_the_control_period() -> None:
    assert period_ns(100.0, MS) == 10 * MS
    with pytest.raises(LockstepError, match="not a whole multiple"):
        period_ns(300.0, MS)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(min_value=0, max_value=2**32))
def test_pairing_does_not_depend_on_arrival_order(seed: int) -> None:
    """Whatever order the two streams interleave in, each measurement gets the same references."""
    ref_period = 10 * MS
    # 30 measurements (1 kHz) and the 3 references due among them (100 Hz), as the plant would cause them.
    meas_events = [("m", k * MS) for k in range(30)]
    ref_events = [("r", k * MS) for k in range(0, 30, 10)]
    # A legal delivery: each stream in its own order (DDS keeps per-topic order), interleaved arbitrarily.
    rng = random.Random(seed)
    merged = []
    mi = ri = 0
    while mi < len(meas_events) or ri < len(ref_events):
        take_ref = ri < len(ref_events) and (mi >= len(meas_events) or rng.random() < 0.3)
        if take_ref:
            merged.append(ref_events[ri])
            ri += 1
        else:
            merged.append(meas_events[mi])
            mi += 1
    sync: SampleSynchronizer[int, int] = SampleSynchronizer(ref_period)
    out: list[tuple[int, int | None]] = []
    for kind, stamp in merged:
        if kind == "m":
            out += sync.offer_measurement(stamp, stamp)
        else:
            out += sync.offer_references(stamp, stamp)
    assert [m for m, _ in out] == [k * MS for k in range(30)]
    assert [r for _, r in out] == [(k // 10) * 10 * MS for k in range(30)]
    assert sync.pending() == 0


def test_measurement_waits_for_its_references() -> None:
    sync: SampleSynchronizer[str, str] = SampleSynchronizer(10 * MS)
    assert sync.offer_measurement(0, "m0") == []
    assert sync.pending() == 1
    assert sync.offer_references(0, "r0") == [("m0", "r0")]
    assert sync.offer_measurement(MS, "m1") == [("m1", "r0")]
    assert list(itertools.chain(sync.offer_measurement(10 * MS, "m10"))) == []
    with pytest.raises(LockstepError, match="out of order"):
        sync.offer_measurement(5 * MS, "late")


def test_feedback_waits_for_the_answer_to_the_previous_measurement() -> None:
    sync: FeedbackSynchronizer[str, str] = FeedbackSynchronizer(initial="prior")
    assert sync.offer_measurement(0, "m0") == [("m0", "prior")]  # the first goes with the initial value
    assert sync.offer_measurement(10 * MS, "m10") == []  # waits for the answer to m0
    assert sync.pending() == 1
    assert sync.offer_feedback(0, "f0") == [("m10", "f0")]
    assert sync.offer_feedback(10 * MS, "f10") == []  # early: kept for the next measurement
    assert sync.offer_measurement(20 * MS, "m20") == [("m20", "f10")]
    with pytest.raises(LockstepError, match="out of order"):
        sync.offer_feedback(5 * MS, "late")
    with pytest.raises(LockstepError, match="out of order"):
        sync.offer_measurement(20 * MS, "again")


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(min_value=0, max_value=2**32))
def test_feedback_pairing_does_not_depend_on_arrival_order(seed: int) -> None:
    """A loop over another node (it answers each released measurement): each measurement k gets the
    answer to k - 1 whatever order the measurements and the answers are delivered in."""
    rng = random.Random(seed)
    stamps = [k * 10 * MS for k in range(20)]
    sync: FeedbackSynchronizer[int, int] = FeedbackSynchronizer()
    out: list[tuple[int, int | None]] = []
    answers: list[int] = []  # answers in flight (the other node answers each released measurement)
    mi = 0
    while mi < len(stamps) or answers:
        if answers and (mi >= len(stamps) or rng.random() < 0.5):
            ready = sync.offer_feedback(answers[0], answers.pop(0))
        else:
            ready = sync.offer_measurement(stamps[mi], stamps[mi])
            mi += 1
        out += ready
        answers += [m for m, _ in ready]
    assert [m for m, _ in out] == stamps
    assert [f for _, f in out] == [None, *stamps[:-1]]
