"""Errors of the strategy package :mod:`empact_strategy`.

One base error, :class:`StrategyError`; every message names the thing and the value.
"""

from __future__ import annotations

from typing import Any

__all__ = ["CycleError", "ParameterError", "StampError", "StrategyError"]


class StrategyError(Exception):
    """Base error of :mod:`empact_strategy`."""


class ParameterError(StrategyError, ValueError):
    """A strategy or driver parameter is missing, unknown or out of range (names it and the value)."""

    def __init__(self, name: str, value: Any, problem: str) -> None:
        self.name = name
        self.value = value
        self.problem = problem
        super().__init__(f"strategy parameter {name} = {value!r}: {problem}")


class CycleError(StrategyError, ValueError):
    """A drive cycle or pedal script cannot be read or is malformed (names the file or step)."""

    def __init__(self, what: str, problem: str) -> None:
        self.what = what
        super().__init__(f"drive cycle {what}: {problem}")


class StampError(StrategyError, ValueError):
    """A core was handed the inputs of another sample (names both stamps): a lockstep bug upstream."""

    def __init__(self, what: str, stamp_ns: int, sample_ns: int, rule: str) -> None:
        self.stamp_ns = stamp_ns
        self.sample_ns = sample_ns
        super().__init__(f"{what} stamped {stamp_ns} ns given for the sample at {sample_ns} ns: {rule}")
