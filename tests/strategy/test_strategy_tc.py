"""TC lock-up strategy (§7): open below 1300 rpm, close above 1450 rpm turbine speed, 0.5 s dwell."""

from __future__ import annotations

import pytest

from empact_strategy.engine import RPM
from empact_strategy.errors import ParameterError
from empact_strategy.tc import TcParams, TcStrategy

DT = 0.01


def run(tc: TcStrategy, n_e: float, n_p: float, steps: int = 60) -> bool:
    for _ in range(steps):
        state = tc.update(DT, n_e * RPM, n_p * RPM)
    return state


def test_hysteresis_band() -> None:
    tc = TcStrategy(locked=False)
    assert run(tc, 1400.0, 1400.0) is False  # inside the band: stays open
    assert run(tc, 1500.0, 1460.0) is True  # turbine above 1450 rpm: closes
    assert run(tc, 1350.0, 1350.0) is True  # inside the band: stays closed
    assert run(tc, 1290.0, 1290.0) is False  # below 1300 rpm: opens
    assert run(tc, 1400.0, 1400.0) is False


def test_closing_needs_the_turbine_speed() -> None:
    tc = TcStrategy(locked=False)
    assert run(tc, 2500.0, 900.0) is False  # engine revs on an open, slipping converter


def test_dwell_time() -> None:
    tc = TcStrategy(locked=True)
    assert run(tc, 1200.0, 1200.0, steps=1) is False
    assert run(tc, 1600.0, 1600.0, steps=10) is False  # 0.1 s after opening: still open
    assert run(tc, 1600.0, 1600.0, steps=45) is True


def test_validation() -> None:
    with pytest.raises(ParameterError, match="close_above_rpm"):
        TcParams(open_below_rpm=1500.0, close_above_rpm=1400.0)
