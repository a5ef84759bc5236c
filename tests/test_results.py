"""The results registry held to its claims: every row the registry says is met is a test, every row it says is
missed a strict expected failure (so meeting it later shows up as XPASS, to be promoted), measured the way
``empact reproduce`` measures it. The figures are in ``docs/results.md`` only."""

from __future__ import annotations

import math

import pytest

from empact_ws.results.registry import (
    REGISTRY,
    Row,
    Runs,
    at_least,
    at_most,
    at_most_each,
    between,
    near,
    near_each,
    row,
)
from empact_ws.results.registry import smallest_at as smallest
from empact_ws.results.reproduce import Measured, render


@pytest.fixture(scope="session")
def runs() -> Runs:
    return Runs()


def _param(r: Row) -> object:
    marks = [pytest.mark.slow]
    if not r.expect_met:
        marks.append(pytest.mark.xfail(strict=True, reason=f"{r.key}: the registry records this row as missed "
                                       "(docs/results.md gives the figure and why)"))
    return pytest.param(r, id=r.key, marks=marks)


@pytest.mark.parametrize("r", [_param(r) for r in REGISTRY])
def test_row_meets_its_thesis_figure(r: Row, runs: Runs) -> None:
    values = list(r.measure(runs))
    assert r.check.ok(values), f"{r.key}: {values} against {r.check.text}"


def test_rows_are_complete_and_unique() -> None:
    keys = [r.key for r in REGISTRY]
    assert len(keys) == len(set(keys))
    for r in REGISTRY:
        assert all((r.section, r.thesis, r.what, r.unit)), r.key
        assert r.command.startswith("empact "), r.key
        assert r.role in ("calibration", "prediction"), r.key
        assert bool(r.basis) == (r.role == "calibration"), f"{r.key}: a calibration row names its basis, only it"
        assert not r.labels or len(r.labels) > 1, r.key
    assert row("shift.e_theta").role == "calibration"
    with pytest.raises(KeyError, match="no results row"):
        row("nope")


def test_checks_judge_as_their_text_says() -> None:
    assert at_most(1.0).ok([0.5, 1.0])
    assert not at_most(1.0).ok([1.01])
    assert at_least(450.0).ok([493.0])
    assert not at_least(450.0).ok([440.0])
    assert between(8.0, 10.0).ok([9.0])
    assert not between(8.0, 10.0).ok([7.9, 9.0])
    assert near(28.0).ok([32.0])
    assert not near(28.0).ok([32.8])
    assert near_each((5.0, 10.0), 0.15).ok([5.5, 9.0])
    assert not near_each((5.0, 10.0), 0.15).ok([5.0])
    assert at_most_each((8.0, 5.0)).ok([6.0, 4.7])
    assert not at_most_each((8.0, 5.0)).ok([6.0, 5.1])
    assert smallest(1, "b").ok([3.0, 1.0, 2.0])
    assert not smallest(1, "b").ok([0.5, 1.0, 2.0])
    for check in (at_most(1.0), between(0.0, 1.0), near(1.0)):
        assert not check.ok([])
        assert not check.ok([math.nan])


def test_the_page_marks_missed_rows_and_rows_of_another_commit() -> None:
    rows = [row("shift.e_theta"), row("shift_rig.P_stationary")]
    measured = {"shift.e_theta": Measured((0.5,), True, "abc1234", "day one", 6.0),  # made-up values
                "shift_rig.P_stationary": Measured((99.0,), False, "def5678", "day zero", 8.0)}
    page = render(rows, measured, current="abc1234", figures=["figures/shift.png"])
    assert "2 rows: **1 met**, 1 missed; 1 calibration targets, 1 predictions" in page
    assert "| 0.50 |" in page
    assert "**99.0** (measured at `def5678`, day zero)" in page
    assert "[figures/shift.png](figures/shift.png)" in page
