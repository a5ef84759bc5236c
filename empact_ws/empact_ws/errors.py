"""Errors of the workspace package ``empact_ws``.

One base error, :class:`EmpactError`, with specific subclasses. ``cli.main`` prints any
:class:`EmpactError` as one line and exits with code 2, so every message names the thing
that is wrong (a file, a key, a value) and what is wrong with it.
"""

from __future__ import annotations

__all__ = ["BagError", "ConfigError", "EmpactError", "ScenarioError"]


class EmpactError(Exception):
    """Base error of the ``empact_ws`` package (bags, scenarios, configuration, runners)."""


class BagError(EmpactError):
    """A rosbag2/MCAP bag is missing, truncated, corrupt, lacks a topic or holds a bad message.

    The message names the bag file (or directory) and what is wrong, e.g.
    ``"bag /tmp/run/run_0.mcap: truncated MCAP (no footer) at byte 81920"``.
    """


class ScenarioError(EmpactError):
    """A scenario file is missing, unreadable or has a bad/missing key (the message names both)."""


class ConfigError(EmpactError):
    """A configuration value (parameter set, option, override) is invalid (names the key and value)."""
