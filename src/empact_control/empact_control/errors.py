"""Errors of the control package :mod:`empact_control`.

One base error, :class:`ControlError`; every message names the thing and the value.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ConfigError", "ControlError", "DesignError", "OptionError"]


class ControlError(Exception):
    """Base error of :mod:`empact_control`."""


class ConfigError(ControlError, ValueError):
    """A controller parameter is missing, unknown or out of range (names the key and the value)."""

    def __init__(self, name: str, value: Any, problem: str) -> None:
        self.name = name
        self.value = value
        self.problem = problem
        super().__init__(f"controller parameter {name} = {value!r}: {problem}")


class OptionError(ConfigError):
    """A command-line option of ``empact control`` has a bad value: names the option as typed and the
    value, e.g. ``"--config 'nosuch': unknown parameter set; known: [...]"``."""

    def __init__(self, option: str, value: Any, problem: str) -> None:
        self.name = option
        self.value = value
        self.problem = problem
        ControlError.__init__(self, f"{option} {value!r}: {problem}")


class DesignError(ControlError, RuntimeError):
    """A controller design or loop analysis cannot be done (e.g. no plant model, unstable loop)."""
