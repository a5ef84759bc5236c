"""Errors of the plant package."""

from __future__ import annotations

from typing import Any

__all__ = ["ParameterError", "PlantError", "SimulationError"]


class PlantError(Exception):
    """Base error of :mod:`empact_plant`."""


class ParameterError(PlantError, ValueError):
    """A plant parameter is missing, unknown or out of range: names the parameter and the value."""

    def __init__(self, name: str, value: Any, problem: str) -> None:
        self.name = name
        self.value = value
        self.problem = problem
        super().__init__(f"parameter {name} = {value!r}: {problem}")


class SimulationError(PlantError, RuntimeError):
    """The simulation cannot go on (e.g. a state became non-finite)."""
