"""Errors of the identification and control-design toolkit :mod:`empact_control.ident`.

:class:`IdentError` derives from the package base error :class:`empact_control.errors.ControlError`,
so ``except ControlError`` (the CLI) catches it; :class:`DesignError` is also the package's DesignError.
"""

from __future__ import annotations

from typing import Any

from empact_control import errors as _pkg

__all__ = ["DataError", "DesignError", "IdentError", "OrderError"]


class IdentError(_pkg.ControlError):
    """Base error of :mod:`empact_control.ident`."""


class DataError(IdentError, ValueError):
    """Experiment data have the wrong shape, are non-finite or too short: names the thing and the value."""

    def __init__(self, name: str, value: Any, problem: str) -> None:
        self.name = name
        self.value = value
        super().__init__(f"{name} = {value!r}: {problem}")


class OrderError(IdentError, ValueError):
    """A requested model order cannot be realized from the given Hankel matrix."""


class DesignError(IdentError, _pkg.DesignError):
    """A control design (H∞ synthesis, reduction, export) failed."""
