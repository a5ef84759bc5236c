"""Errors of the identification and control-design toolkit :mod:`empact_control.ident`.

``empact_control/errors.py`` (the package base error) belongs to the control helper; until it exists
this subpackage defines its own base :class:`IdentError`. When the package error exists, IdentError
should subclass it (one line change here).
"""

from __future__ import annotations

from typing import Any

__all__ = ["DataError", "DesignError", "IdentError", "OrderError"]


class IdentError(Exception):
    """Base error of :mod:`empact_control.ident`."""


class DataError(IdentError, ValueError):
    """Experiment data have the wrong shape, are non-finite or too short: names the thing and the value."""

    def __init__(self, name: str, value: Any, problem: str) -> None:
        self.name = name
        self.value = value
        super().__init__(f"{name} = {value!r}: {problem}")


class OrderError(IdentError, ValueError):
    """A requested model order cannot be realized from the given Hankel matrix."""


class DesignError(IdentError, RuntimeError):
    """A control design (H∞ synthesis, reduction, export) failed."""
