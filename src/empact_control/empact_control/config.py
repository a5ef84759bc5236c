"""Tunables of the CVT component controller: one schema and the validated frozen dataclass built from it
(§4.3, §5.4.1, §6.1–6.3).

The schema is ``params.yaml`` in this package, laid out as ros2_controllers' ``generate_parameter_library``
YAML: per parameter its type, default, unit, bounds, one-line description and provenance (``thesis`` with
the section, ``derived`` with from what, ``assumed`` with a plausible range). :data:`SCHEMA` is that file
loaded; :class:`ControllerConfig` takes its fields' defaults and its validation from it, and the controller
nodes their ROS parameter descriptors (:mod:`empact_control.nodes.parameters`). The same flat keys are used
in YAML files (:meth:`ControllerConfig.from_yaml`), in a scenario's ``controller:`` mapping and as ROS
parameters. How the tuned values were chosen, with the figures measured on each date, is in
``docs/tuning-log.md``.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import yaml

from empact_control.errors import ConfigError
from empact_plant.params import yaml_problem

__all__ = ["NODE_PARAMETERS", "PROVENANCES", "SCHEDULE_ROWS", "SCHEMA", "SCHEMA_FILE", "SLIP_TABLE_6_3",
           "STRATEGIES", "ControllerConfig", "Parameter", "load_schema"]

SCHEMA_FILE = "params.yaml"
"""The schema's file in the :mod:`empact_control` package (installed as package data)."""

PROVENANCES = ("thesis", "derived", "assumed")
"""Where a default comes from: the thesis (a section or equation), derived (from a model or a rule, named),
or assumed (with a plausible range)."""

_TYPES: dict[str, tuple[type, str]] = {"double": (float, "float"), "int": (int, "int"), "bool": (bool, "bool"),
                                       "string": (str, "str"), "double_array": (tuple, "tuple[float, ...]")}
"""Schema type → (Python kind, the dataclass field's annotation)."""

_RULES = {"gt<>": 1, "gt_eq<>": 1, "one_of<>": 1, "fixed_size<>": 1, "size_gt<>": 1, "increasing<>": 0,
          "element_gt<>": 1, "size_of<>": 1, "lt_nyquist<>": 0, "gt_eq_dt<>": 0}
"""The validation rules the schema may use, and how many arguments each takes."""

_ENTRY_KEYS = {"type", "default_value", "unit", "description", "validation", "hint", "error", "provenance",
               "extension", "read_only"}


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class Parameter:
    """One controller parameter of the schema: its type, default, unit, validation rules, description and
    provenance, and the one-line problem a value has against them."""

    name: str
    type_name: str
    """The schema's type: ``double``, ``int``, ``bool``, ``string`` or ``double_array``."""
    default: Any
    unit: str
    description: str
    provenance: str
    source: str
    """The thesis section / equation (``thesis``), what it is derived from (``derived``), '' (``assumed``)."""
    assumed_range: tuple[Any, ...] = ()
    """The plausible range (low, high) of an assumed value, or its choices; () if not assumed."""
    rules: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    hint: str = ""
    error: str = ""
    extension: bool = False
    read_only: bool = True

    @property
    def kind(self) -> type:
        """The Python kind of a value: ``float``, ``int``, ``bool``, ``str`` or ``tuple`` (of floats)."""
        return _TYPES[self.type_name][0]

    @property
    def choices(self) -> tuple[Any, ...]:
        """The values a ``one_of<>`` rule allows (() if it has none)."""
        return next((tuple(args[0]) for rule, args in self.rules if rule == "one_of<>"), ())

    @property
    def lower_bound(self) -> float | None:
        """The inclusive lower bound of a ``gt_eq<>`` rule (``None`` if it has none)."""
        return next((float(args[0]) for rule, args in self.rules if rule == "gt_eq<>"), None)

    def provenance_text(self) -> str:
        """The provenance in words, e.g. ``thesis §6.1.1`` or ``assumed (plausible 0.5–1)``."""
        if self.provenance == "assumed":
            if self.type_name in ("double", "int", "double_array"):
                low, high = self.assumed_range
                return f"assumed (plausible {low:g}–{high:g})"
            return f"assumed (one of {list(self.assumed_range)})"
        return f"{self.provenance} {self.source}" if self.provenance == "thesis" else f"derived: {self.source}"

    def type_problem(self, value: Any) -> str:
        """What is wrong with the type of ``value`` ('' if nothing); an integer is a double, a list a tuple."""
        ok = {"double": _finite(value),
              "int": isinstance(value, int) and not isinstance(value, bool),
              "bool": isinstance(value, bool),
              "string": isinstance(value, str),
              "double_array": isinstance(value, (list, tuple)) and all(_finite(v) for v in value)}[self.type_name]
        if ok:
            return ""
        return {"double": "must be a finite number", "int": "must be an integer", "bool": "must be true or false",
                "string": "must be a string", "double_array": "must be a list of finite numbers"}[self.type_name]

    def problem(self, value: Any, cfg: ControllerConfig | None = None) -> str:
        """What is wrong with ``value`` ('' if nothing), one line. The rules that read another parameter
        (``size_of<>``, ``lt_nyquist<>``, ``gt_eq_dt<>``) read it from ``cfg`` and are skipped without one."""
        problem = self.type_problem(value)
        if problem:
            return problem
        for rule, args in self.rules:
            failed = _failed(rule, args, value, cfg)
            if failed:
                if self.error:
                    return self.error.format(size=self._size(value, cfg))
                return f"{failed} ({self.hint})" if self.hint else failed
        return ""

    def _size(self, value: Any, cfg: ControllerConfig | None) -> int:
        for rule, args in self.rules:
            if rule == "fixed_size<>":
                return int(args[0])
            if rule == "size_of<>" and cfg is not None:
                return len(getattr(cfg, args[0]))
        return len(value)


def _failed(rule: str, args: tuple[Any, ...], value: Any, cfg: ControllerConfig | None) -> str:
    """The message of ``rule`` if ``value`` breaks it, else ''."""
    arg: Any = args[0] if args else None
    if rule == "gt<>":
        return "" if value > arg else f"must be > {arg:g}"
    if rule == "gt_eq<>":
        return "" if value >= arg else f"must be >= {arg:g}"
    if rule == "one_of<>":
        return "" if value in arg else f"must be one of {list(arg)}"
    if rule == "fixed_size<>":
        return "" if len(value) == arg else f"must have {arg} entries"
    if rule == "size_gt<>":
        return "" if len(value) > arg else f"must have more than {arg} entries"
    if rule == "increasing<>":
        return "" if all(a < b for a, b in itertools.pairwise(value)) else "must be a strictly increasing list"
    if rule == "element_gt<>":
        return "" if all(v > arg for v in value) else f"must all be > {arg:g}"
    if cfg is None:
        return ""
    if rule == "size_of<>":
        n = len(getattr(cfg, arg))
        return "" if len(value) == n else f"must have {n} entries, one per {arg} entry"
    if rule == "lt_nyquist<>":
        nyquist = 0.5 / cfg.dt
        return "" if value < nyquist else f"must be below the Nyquist frequency {nyquist} Hz"
    if rule == "gt_eq_dt<>":
        return "" if value >= cfg.dt else f"must be at least one sample ({cfg.dt} s)"
    raise AssertionError(rule)  # load_schema admits only the rules above


def _entry(name: str, entry: Any) -> Parameter:
    """One schema entry as a :class:`Parameter`, its form checked (a problem names the entry and the field)."""
    def bad(field: str, value: Any, problem: str) -> ConfigError:
        return ConfigError(f"{SCHEMA_FILE}: {name}.{field}", value, problem)

    if not isinstance(entry, dict):
        raise bad("", entry, "must be a mapping")
    if unknown := sorted(set(entry) - _ENTRY_KEYS):
        raise bad(unknown[0], entry[unknown[0]], f"unknown schema field; known: {sorted(_ENTRY_KEYS)}")
    kind = entry.get("type")
    if kind not in _TYPES:
        raise bad("type", kind, f"must be one of {list(_TYPES)}")
    for field in ("unit", "description"):
        if not isinstance(entry.get(field), str) or not entry[field].strip():
            raise bad(field, entry.get(field), "must be a non-empty string")
    default = entry.get("default_value")
    if kind == "double_array" and isinstance(default, list):
        default = tuple(default)
    if (kind == "double" and not isinstance(default, float)) or (
            kind == "double_array" and not (isinstance(default, tuple) and all(isinstance(v, float) for v in default))):
        raise bad("default_value", default, "must be written as a double (with a '.')")
    rules: list[tuple[str, tuple[Any, ...]]] = []
    for rule, args in (entry.get("validation") or {}).items():
        if rule not in _RULES or not isinstance(args, list) or len(args) != _RULES[rule]:
            raise bad(f"validation.{rule}", args, f"must be one of {list(_RULES)} with its argument list")
        rules.append((rule, tuple(args)))
    provenance = entry.get("provenance")
    if not isinstance(provenance, dict) or len(provenance) != 1 or next(iter(provenance)) not in PROVENANCES:
        raise bad("provenance", provenance, f"must be exactly one of {list(PROVENANCES)}")
    (how, what), = provenance.items()
    if how == "assumed":
        numeric = kind in ("double", "int", "double_array")
        if not isinstance(what, list) or not what or (numeric and not (
                len(what) == 2 and all(_finite(v) for v in what) and what[0] <= what[1])):
            raise bad("provenance.assumed", what, "must be a plausible range [low, high] (or the choices)")
    elif not isinstance(what, str) or not what.strip():
        raise bad(f"provenance.{how}", what, "must name the thesis section or what it is derived from")
    for field in ("extension", "read_only"):
        if not isinstance(entry.get(field, False), bool):
            raise bad(field, entry[field], "must be true or false")
    param = Parameter(name=name, type_name=kind, default=default, unit=entry["unit"],
                      description=" ".join(entry["description"].split()), provenance=how,
                      source=" ".join(what.split()) if isinstance(what, str) else "",
                      assumed_range=tuple(what) if how == "assumed" else (), rules=tuple(rules),
                      hint=str(entry.get("hint", "")), error=" ".join(str(entry.get("error", "")).split()),
                      extension=entry.get("extension", False), read_only=entry.get("read_only", True))
    if problem := param.problem(default):
        raise bad("default_value", default, problem)
    return param


def load_schema(text: str | None = None) -> dict[str, Parameter]:
    """The controller parameters of the schema, in its order: ``text``, or the package's ``params.yaml``."""
    if text is None:
        text = resources.files("empact_control").joinpath(SCHEMA_FILE).read_text(encoding="utf-8")
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(SCHEMA_FILE, "", yaml_problem(exc)) from None
    if not isinstance(data, dict) or not isinstance(data.get("controller"), dict) or len(data) != 1:
        raise ConfigError(SCHEMA_FILE, type(data).__name__, "must be a mapping {controller: {name: entry}}")
    return {str(name): _entry(str(name), entry) for name, entry in data["controller"].items()}


SCHEMA: Mapping[str, Parameter] = MappingProxyType(load_schema())
"""Every controller parameter by name, in the order of :class:`ControllerConfig`'s fields."""

_D = {name: p.default for name, p in SCHEMA.items()}

STRATEGIES: tuple[str, ...] = tuple(str(s) for s in SCHEMA["strategy"].choices)
"""The four K3 switching strategies of §6.3: no switching; K3 off for T_p < 20 N·m; off for T_p < 30 N·m;
integrator switching (held when ẋ_p,ref < −2 mm/s or |T_ICE| < 20 N·m)."""

NODE_PARAMETERS = ("config", "controller_params", "references_rate_hz", "stale_after_s", "preset_T")
"""ROS parameters of the controller nodes that are not controller parameters (:mod:`empact_control.nodes`):
a node's ``--params-file`` may carry them, and ROS' own ``use_sim_time``, beside the controller's, and
:meth:`ControllerConfig.from_yaml` skips them there."""

SLIP_TABLE_6_3: dict[str, tuple[float, ...]] = {"r_g": (0.5, 1.0, 2.0), "nu": (0.018, 0.008, 0.008)}
"""The slip reference of the §6.3 / §6.4.1 simulations: 1.8 % at r_g 0.5, 0.8 % at 1 and 2, linear in between
(the rig scripts' default table, and the references the loop analysis runs at)."""

SCHEDULE_ROWS = ("schedule_low", "schedule_med", "schedule_med_curve", "schedule_od")
"""The g_K3 rows, in the order of ``schedule_ratios``."""


@dataclass(frozen=True)
class ControllerConfig:
    """Controller parameters (SI units): the fields, their defaults and their validation are those of
    :data:`SCHEMA` (``params.yaml``), whose entries are listed below."""

    dt: float = _D["dt"]
    prewarp_hz: float = _D["prewarp_hz"]

    # K1 ratio controller θ_mp → T_mp (§5.4.1, §6.1.1)
    k1_gain: float = _D["k1_gain"]
    k1_integrator_zero_hz: float = _D["k1_integrator_zero_hz"]
    k1_lead_zero_hz: float = _D["k1_lead_zero_hz"]
    k1_lead_pole_hz: float = _D["k1_lead_pole_hz"]
    k1_lowpass_hz: float = _D["k1_lowpass_hz"]
    k1_velocity_ff: float = _D["k1_velocity_ff"]
    k1_velocity_ff_up: float = _D["k1_velocity_ff_up"]
    k1_accel_ff: float = _D["k1_accel_ff"]
    k1_stop_release: float = _D["k1_stop_release"]
    k1_stop_push: float = _D["k1_stop_push"]

    # K2 secondary-servo velocity controller ω_ms → T_ms (§5.4.1)
    k2_gain: float = _D["k2_gain"]
    k2_lag_zero_hz: float = _D["k2_lag_zero_hz"]
    k2_lag_pole_hz: float = _D["k2_lag_pole_hz"]
    k2_lead_zero_hz: float = _D["k2_lead_zero_hz"]
    k2_lead_pole_hz: float = _D["k2_lead_pole_hz"]
    k2_clamping_compliance: float = _D["k2_clamping_compliance"]

    # K3 slip controller |ν̂| → T_ms (§6.1.1) and its slip guard (an extension)
    k3_gain: float = _D["k3_gain"]
    k3_zero_hz: float = _D["k3_zero_hz"]
    k3_zero_zeta: float = _D["k3_zero_zeta"]
    k3_pole_hz: float = _D["k3_pole_hz"]
    k3_lowpass_hz: float = _D["k3_lowpass_hz"]
    k3_lowpass_zeta: float = _D["k3_lowpass_zeta"]
    slip_guard_band: float = _D["slip_guard_band"]
    slip_guard_gain: float = _D["slip_guard_gain"]
    slip_guard_integral: float = _D["slip_guard_integral"]
    slip_guard_shift_rate: float = _D["slip_guard_shift_rate"]
    slip_guard_min_omega_p: float = _D["slip_guard_min_omega_p"]

    # Designs from the toolkit (§6.1.2) instead of the manual loop shapes
    k1_model: str = _D["k1_model"]
    k3_model: str = _D["k3_model"]

    # Gain scheduling g_K3(ν_ref, r_g,ref) (§6.2, Figure 6.7a)
    k3_speed_scale_omega_p: float = _D["k3_speed_scale_omega_p"]
    schedule_ratios: tuple[float, ...] = _D["schedule_ratios"]
    schedule_slip: tuple[float, ...] = _D["schedule_slip"]
    schedule_low: tuple[float, ...] = _D["schedule_low"]
    schedule_med: tuple[float, ...] = _D["schedule_med"]
    schedule_med_curve: tuple[float, ...] = _D["schedule_med_curve"]
    schedule_od: tuple[float, ...] = _D["schedule_od"]

    # Switching (§6.3, §7 intro)
    strategy: str = _D["strategy"]
    x_p_dot_hold: float = _D["x_p_dot_hold"]
    T_ice_hold: float = _D["T_ice_hold"]
    omega_s_off: float = _D["omega_s_off"]
    omega_s_hysteresis: float = _D["omega_s_hysteresis"]
    integrator_reset: bool = _D["integrator_reset"]
    fade_s: float = _D["fade_s"]

    # Limits, feedforward, safety floors, watchdog
    T_ms_min: float = _D["T_ms_min"]
    T_ms_ff_min: float = _D["T_ms_ff_min"]
    ff_safety: float = _D["ff_safety"]
    safe_factor: float = _D["safe_factor"]
    safe_margin: float = _D["safe_margin"]
    safe_rate: float = _D["safe_rate"]
    carry_factor: float = _D["carry_factor"]
    slip_error_factor: float = _D["slip_error_factor"]
    slip_error_time_s: float = _D["slip_error_time_s"]
    watchdog_periods: int = _D["watchdog_periods"]
    watchdog_recover: int = _D["watchdog_recover"]
    T_ms_safe: float = _D["T_ms_safe"]

    @property
    def fade_samples(self) -> int:
        """``fade_s`` in controller samples (at least one): the length of every fade of K1 and K3."""
        return max(1, round(self.fade_s / self.dt))

    def __post_init__(self) -> None:
        """Every value checked against :data:`SCHEMA`: the types of all first, then each one's rules in order;
        the first problem raises :class:`ConfigError` naming the key."""
        for p in SCHEMA.values():
            if problem := p.type_problem(getattr(self, p.name)):
                raise ConfigError(p.name, getattr(self, p.name), problem)
        for p in SCHEMA.values():
            if problem := p.problem(getattr(self, p.name), self):
                raise ConfigError(p.name, getattr(self, p.name), problem)

    # ----------------------------------------------------------------------------------------------

    @classmethod
    def keys(cls) -> list[str]:
        """The parameter names (YAML / ROS parameter keys)."""
        return list(SCHEMA)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, base: ControllerConfig | None = None) -> ControllerConfig:
        """A config from ``data`` (unknown keys rejected), over ``base`` (defaults if ``None``)."""
        base = base if base is not None else cls()
        if not data:
            return base
        if not isinstance(data, Mapping):
            raise ConfigError("controller", data, "must be a mapping of parameter names to values")
        known = cls.keys()
        changes: dict[str, Any] = {}
        for key, value in data.items():
            if key not in SCHEMA:
                raise ConfigError(str(key), value, f"unknown controller parameter; known: {known}")
            kind = SCHEMA[key].type_name
            if kind == "double_array":
                if not isinstance(value, (list, tuple)):
                    raise ConfigError(key, value, "must be a list of numbers")
                try:
                    value = tuple(float(v) for v in value)
                except (TypeError, ValueError):
                    raise ConfigError(key, value, "must be a list of numbers") from None
            elif kind == "double" and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            changes[key] = value
        return dataclasses.replace(base, **changes)

    @classmethod
    def from_yaml(cls, path: str | Path) -> ControllerConfig:
        """Load from a YAML file: a flat mapping, or a ROS params file ``{node: {ros__parameters: {...}}}``."""
        p = Path(path)
        if not p.is_file():
            raise ConfigError("config", str(path), "no such controller parameter file")
        try:
            data = yaml.safe_load(p.read_text(encoding="utf-8"))
        except yaml.YAMLError as exc:
            raise ConfigError("config", str(path), yaml_problem(exc)) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError("config", str(path), f"cannot be read as UTF-8 YAML text: {exc}") from None
        if data is None:
            return cls()
        if not isinstance(data, dict):
            raise ConfigError("config", str(path), "must be a YAML mapping")
        merged: dict[str, Any] = {}
        for key, value in data.items():
            if isinstance(value, dict) and "ros__parameters" in value:
                section = value["ros__parameters"] or {}
                if not isinstance(section, dict):
                    raise ConfigError(f"{key}.ros__parameters", section, "must be a mapping")
                for name, v in section.items():
                    if name in NODE_PARAMETERS or name in ("use_sim_time", "input_policy") or str(name).split(".")[0] \
                            == "diagnostics":  # the node's own (its timing thresholds), not the controller's
                        continue
                    if name in merged and merged[name] != v:
                        raise ConfigError(str(name), (merged[name], v),
                                          f"given twice with different values in {path} (one value per file)")
                    merged[name] = v
            else:
                merged[key] = value
        return cls.from_mapping(merged)

    def to_mapping(self) -> dict[str, Any]:
        """Flat mapping of every parameter (tuples as lists), suitable for YAML / ROS parameters."""
        out: dict[str, Any] = {}
        for key in self.keys():
            v = getattr(self, key)
            out[key] = list(v) if isinstance(v, tuple) else v
        return out


def _agree_with_schema() -> None:
    """ControllerConfig's fields are the schema's, in its order and with its types (checked at import: a field
    added to one and not the other is a bug, found before any controller is built)."""
    names = [f.name for f in fields(ControllerConfig)]
    if names != list(SCHEMA):
        raise ConfigError("ControllerConfig", sorted(set(names) ^ set(SCHEMA)) or "order",
                          f"fields differ from {SCHEMA_FILE}")
    for f in fields(ControllerConfig):
        if f.type != _TYPES[SCHEMA[f.name].type_name][1]:
            raise ConfigError(f"ControllerConfig.{f.name}", f.type, f"must be {_TYPES[SCHEMA[f.name].type_name][1]} "
                              f"({SCHEMA[f.name].type_name} in {SCHEMA_FILE})")
    rows = tuple(name for name, p in SCHEMA.items() if ("size_of<>", ("schedule_slip",)) in p.rules)
    if rows != SCHEDULE_ROWS or dict(SCHEMA["schedule_ratios"].rules).get("fixed_size<>") != (len(rows),):
        raise ConfigError("SCHEDULE_ROWS", SCHEDULE_ROWS, f"must be the g_K3 rows of {SCHEMA_FILE}, one per ratio")


def _parameter_list() -> str:
    """The schema's entries as docstring lines: name, unit, default, description, provenance."""
    return "\n".join(f"    ``{p.name}`` [{p.unit}] = {p.default!r}: {p.description} ({p.provenance_text()})"
                     for p in SCHEMA.values())


_agree_with_schema()
ControllerConfig.__doc__ = f"{ControllerConfig.__doc__}\n\n{_parameter_list()}\n"
