"""The ROS parameters of the controller nodes: every :class:`~empact_control.config.ControllerConfig` field
plus the node's own (:data:`NODE_PARAMETERS`), declared with their ROS types, descriptions and ranges.

A controller parameter's descriptor comes from its entry in the schema
(:data:`~empact_control.config.SCHEMA`, ``params.yaml``): the description with its unit and provenance, an
inclusive lower bound (``gt_eq<>``) as the floating-point range of a double, and read-only.

The controller's parameters are layered: the defaults of :class:`ControllerConfig` ← the YAML file named
by the ``controller_params`` parameter (kept for compatibility; a flat mapping or a ROS params file) ← the
node's ROS parameter overrides (``--ros-args --params-file``, ``-p``, or ``parameter_overrides`` in
process). Each field is declared with the value of the first two layers as its default, so the node's
parameters always show the values in use; the result is built and validated by
:meth:`ControllerConfig.from_mapping` (the same validator as the batch runner's). The controller is built
once, so its parameters are read-only.

Every problem — an unknown parameter name, a value of the wrong type or out of range, a value the
config's validation rejects — raises :class:`~empact_control.errors.ConfigError` naming the node and the
key (``slip_controller.strategy``), which the nodes' ``main`` prints as one line.
"""

from __future__ import annotations

import array
import difflib
import math
import typing
from collections.abc import Callable
from typing import Any

from rclpy.exceptions import ParameterException

from empact_control.config import NODE_PARAMETERS, SCHEMA, ControllerConfig
from empact_control.errors import ConfigError
from empact_msgs_py import ros

__all__ = ["NODE_PARAMETERS", "check_overrides", "coerce", "controller_config", "declare", "field_descriptions",
           "field_kinds", "field_ranges", "named", "overrides"]

ROS_PREFIXES = ("qos_overrides.",)
"""Parameter names rclpy reads without declaring them (ROS' own declared ones, e.g. ``use_sim_time``, are
known because they are declared when the node is created)."""

_WHAT = {float: "a finite number", int: "an integer", bool: "true or false", str: "a string",
         tuple: "a list of finite numbers"}
_ROS_TYPE = {float: "double", int: "integer", bool: "bool", str: "string", tuple: "double array"}


def field_kinds() -> dict[str, type]:
    """Every :class:`ControllerConfig` field and its kind: ``float``, ``int``, ``bool``, ``str`` or
    ``tuple`` (a tuple of floats, a ROS double array), from the schema."""
    return {name: p.kind for name, p in SCHEMA.items()}


def field_descriptions() -> dict[str, str]:
    """The ROS description of each :class:`ControllerConfig` field: the schema's one-line description, its
    unit and its provenance."""
    return {name: f"{p.description} Unit: {p.unit}. Provenance: {p.provenance_text()}." for name, p in SCHEMA.items()}


def field_ranges() -> dict[str, tuple[float, float]]:
    """The floating-point range of each double field that has an inclusive lower bound in the schema
    (``gt_eq<>``), open above; a strict bound (``gt<>``) has no ROS range, which is inclusive."""
    return {name: (bound, math.inf) for name, p in SCHEMA.items()
            if p.kind is float and (bound := p.lower_bound) is not None}


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def coerce(value: Any, kind: type) -> Any:
    """``value`` as the ROS value of ``kind`` (an integer where a double is declared becomes a double, as
    YAML writes ``k3_gain: 300``); ``None`` if it is not one."""
    if kind is float:
        return float(value) if _number(value) else None
    if kind is int:
        return value if isinstance(value, int) and not isinstance(value, bool) else None
    if kind is bool:
        return value if isinstance(value, bool) else None
    if kind is str:
        return value if isinstance(value, str) else None
    if isinstance(value, (list, tuple, array.array)) and value and all(_number(v) for v in value):
        return [float(v) for v in value]
    return None


def overrides(node: Any) -> dict[str, Any]:
    """The node's parameter overrides by name: params files, ``-p`` and ``parameter_overrides``.

    rclpy (Jazzy) keeps them in ``Node._parameter_overrides`` and has no public accessor; without it the
    node could neither tell an unknown name (which rclpy drops silently) nor coerce an integer given for a
    double (which rclpy rejects with a traceback).
    """
    return {name: p.value for name, p in getattr(node, "_parameter_overrides", {}).items()}


def check_overrides(node: Any, known: typing.Iterable[str]) -> None:
    """Refuse an override whose name the node does not declare (a typo would otherwise be dropped)."""
    known = set(known)
    unknown = sorted(name for name in overrides(node)
                     if name not in known and not node.has_parameter(name) and not name.startswith(ROS_PREFIXES))
    if not unknown:
        return
    name = unknown[0]
    close = difflib.get_close_matches(name, sorted(known), n=1)
    hint = f"did you mean {close[0]}?" if close else \
        f"the controller nodes take {', '.join(NODE_PARAMETERS)} and the fields of ControllerConfig"
    also = f"; also unknown: {', '.join(unknown[1:])}" if unknown[1:] else ""
    raise ConfigError(f"{node.get_name()}.{name}", overrides(node)[name], f"unknown parameter ({hint}){also}")


def declare(node: Any, name: str, default: Any, kind: type, description: str, *, read_only: bool = True,
            floating_range: tuple[float, float] | None = None, check: Callable[[Any], str] | None = None) -> Any:
    """Declare the ROS parameter ``name`` of ``kind`` (default ``default``, its override if given) and
    return its value; a wrong type, a ``check`` problem (before the range, so its message is the one given)
    or an out-of-range value raises :class:`ConfigError`."""
    key = f"{node.get_name()}.{name}"
    given = overrides(node)
    value = default
    if name in given:
        value = coerce(given[name], kind)
        if value is None:
            raise ConfigError(key, given[name], f"must be {_WHAT[kind]} (a ROS {_ROS_TYPE[kind]} parameter)")
    if check is not None and (problem := check(value)):
        raise ConfigError(key, value, problem)
    if floating_range is not None and not floating_range[0] <= value <= floating_range[1]:
        raise ConfigError(key, value, f"must be in [{floating_range[0]:g}, {floating_range[1]:g}]")
    try:  # the override is checked and coerced above: declare with it as the value
        return ros.declare(node, name, value, description, read_only=read_only, floating_range=floating_range,
                           ignore_override=True)
    except ParameterException as exc:  # not expected after the checks above; keep it one line all the same
        raise ConfigError(key, value, str(exc)) from None


def named(node_name: str, err: ConfigError, where: str = "", *, key: str | None = None) -> ConfigError:
    """``err`` with its key (or ``key``) prefixed by the node's name, and ``where`` the value came from."""
    return ConfigError(f"{node_name}.{key or err.name}", err.value, f"{err.problem}{f' ({where})' if where else ''}")


def _ros_value(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def controller_config(node: Any, cfg_file: str) -> ControllerConfig:
    """Declare every :class:`ControllerConfig` field as a read-only ROS parameter of ``node`` and return
    the config: defaults ← ``cfg_file`` (if not empty) ← the node's overrides, validated."""
    name = node.get_name()
    try:
        base = ControllerConfig.from_yaml(cfg_file) if cfg_file else ControllerConfig()
    except ConfigError as exc:
        if exc.name == "config":  # the file itself (missing, not YAML): named by the parameter that names it
            raise named(name, exc, key="controller_params") from None
        raise named(name, exc, f"in the controller_params file {cfg_file}") from None
    docs, ranges = field_descriptions(), field_ranges()
    values = {key: declare(node, key, _ros_value(getattr(base, key)), p.kind,
                           f"{docs[key]} Read-only: the controller is built at start.", read_only=p.read_only,
                           floating_range=ranges.get(key), check=p.problem)
              for key, p in SCHEMA.items()}
    try:
        return ControllerConfig.from_mapping(values)
    except ConfigError as exc:
        raise named(name, exc) from None
