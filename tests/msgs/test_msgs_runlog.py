"""The RunLog's column form as the Recorder builds it: stamps int64, values float64, bools and enums by value."""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from empact_msgs_py.runlog import Recorder
from empact_msgs_py.topics import REFERENCES
from empact_msgs_py.types import References, ShiftMode


def _refs(k: int) -> References:
    values = {f.name: 0.1 * k for f in fields(References) if f.name not in ("stamp_ns", "tc_locked", "shift_mode")}
    return References(stamp_ns=k * 10_000_000, tc_locked=k % 2 == 0, shift_mode=ShiftMode.KICKDOWN, **values)


def test_the_three_ways_of_adding_give_the_same_columns() -> None:
    msgs = [_refs(k) for k in range(5)]
    by_add, by_adder, by_values = Recorder(), Recorder(), Recorder()
    add = by_adder.adder(REFERENCES, References)
    add_values = by_values.adder_values(REFERENCES, References)
    value_names = [f.name for f in fields(References) if f.name != "stamp_ns"]
    for m in msgs:
        by_add.add(REFERENCES, m)
        add(m)
        add_values(m.stamp_ns, [float(getattr(m, n)) for n in value_names])
    cols = by_add.log()[REFERENCES]
    assert list(cols) == [f.name for f in fields(References)]
    assert cols["stamp_ns"].dtype == np.int64
    assert cols["stamp_ns"].tolist() == [m.stamp_ns for m in msgs]
    assert cols["tc_locked"].tolist() == [1.0, 0.0, 1.0, 0.0, 1.0]
    assert cols["shift_mode"].tolist() == [float(ShiftMode.KICKDOWN)] * 5
    assert cols["nu_ref"].tolist() == [m.nu_ref for m in msgs]
    for other in (by_adder.log()[REFERENCES], by_values.log()[REFERENCES]):
        assert list(other) == list(cols)
        for name in cols:
            np.testing.assert_array_equal(other[name], cols[name])


def test_a_log_is_a_copy_and_a_topic_without_messages_is_left_out() -> None:
    rec = Recorder()
    rec.adder("/empty", References)
    rec.add(REFERENCES, _refs(1))
    first = rec.log()
    rec.add(REFERENCES, _refs(2))
    assert list(first) == [REFERENCES]
    assert first[REFERENCES]["stamp_ns"].tolist() == [10_000_000]
    assert rec.log()[REFERENCES]["stamp_ns"].tolist() == [10_000_000, 20_000_000]
