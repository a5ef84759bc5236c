"""Errors of the strategy package :mod:`empact_strategy`.

One base error, :class:`StrategyError`; every message names the thing and the value.
"""

from __future__ import annotations

from typing import Any

__all__ = ["CycleError", "ParameterError", "StrategyError"]


class StrategyError(Exception):
    """Base error of :mod:`empact_strategy`."""


class ParameterError(StrategyError, ValueError):
    """A strategy or driver parameter is missing, unknown or out of range (names it and the value)."""

    def __init__(self, name: str, value: Any, problem: str) -> None:
        self.name = name
        self.value = value
        super().__init__(f"strategy parameter {name} = {value!r}: {problem}")


class CycleError(StrategyError, ValueError):
    """A drive cycle or pedal script cannot be read or is malformed (names the file or step)."""

    def __init__(self, what: str, problem: str) -> None:
        self.what = what
        super().__init__(f"drive cycle {what}: {problem}")
