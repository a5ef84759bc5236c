"""Errors of the message contract."""

from __future__ import annotations

from typing import Any

__all__ = ["ContractError", "ExecutorError", "MessageError", "UnknownTopicError"]


class ContractError(Exception):
    """Base error of :mod:`empact_msgs_py`."""


class MessageError(ContractError, ValueError):
    """A message is malformed: it names the message, the field and the offending value."""

    def __init__(self, message: str, field: str, value: Any, problem: str) -> None:
        self.message_type = message
        self.field = field
        self.value = value
        self.problem = problem
        shown = repr(value)
        if len(shown) > 200:
            shown = shown[:197] + "..."
        super().__init__(f"{message}.{field} = {shown}: {problem}")


class UnknownTopicError(ContractError, KeyError):
    """A topic name or message type is not part of the contract."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else "unknown topic"


class ExecutorError(ContractError, ValueError):
    """An executor asked for with a kind or setting it does not have (names the kind or the setting)."""
