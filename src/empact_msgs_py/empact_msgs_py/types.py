"""Typed messages of the Empact CVT graph, in SI units, with no ROS import.

Carrier convention (why ``sensor_msgs/JointState`` almost everywhere)
---------------------------------------------------------------------
Every physical signal of the graph is a *joint*: a named degree of freedom with a position, a
velocity and an effort. ``sensor_msgs/JointState`` carries exactly that, stamped, with the names
travelling next to the numbers, so a bag is readable and plottable by any rosbag2/MCAP tool
(PlotJuggler shows ``/empact/measurement/primary_servo/position``) without this project's code.

* **Joint groups** (measurement, ground truth, servo and motor commands, disturbances): one joint per
  physical element, ``position`` / ``velocity`` / ``effort`` in SI (rad or m, rad/s or m/s, N·m or N).
  The joint names and their order are fixed per message; a message whose names, lengths or values
  differ is rejected by :meth:`JointGroup.from_arrays` with a :class:`MessageError`.
* **Signal groups** (references, driver signals, TC command): named scalars that are not joints.
  They travel in a ``JointState`` with the values in ``position`` and ``velocity`` / ``effort``
  empty. One stamped message per sample keeps a reference set atomic (no half-updated set of
  ``std_msgs/Float64`` topics) and lockstep-answerable (the stamp says which sample it answers).
* **Diagnostics** use ``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics``, as every ROS tool
  expects.

Stamps are integer nanoseconds of *simulation* time (``stamp_ns``); the plant's stamp is the clock.
A command answers the measurement whose stamp it carries.

The classes here are plain frozen dataclasses that know nothing of ROS; :mod:`empact_msgs_py.ros`
converts them to and from the ROS carriers with free functions (``ros.to_msg(obj)``,
``ros.from_msg(cls, msg)``, the way pyrobosim keeps its conversions in the ROS wrapper), so the
ROS-free cores can use them as their I/O types.
"""

from __future__ import annotations

import inspect
import math
import operator
import types
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from enum import IntEnum
from typing import Any, ClassVar, Self, TypeVar

from empact_msgs_py.errors import MessageError
from empact_msgs_py.layouts import GROUND_TRUTH, MEASUREMENT, check_fields

_T = TypeVar("_T")

__all__ = [
    "STAMP_NS_MAX",
    "DiagnosticLevel",
    "DiagnosticStatus",
    "Diagnostics",
    "Disturbance",
    "DriverSignals",
    "GroundTruth",
    "JointGroup",
    "Measurement",
    "MotorCommand",
    "References",
    "ServoCommand",
    "ShiftMode",
    "SignalGroup",
    "TcCommand",
    "unchecked",
]

STAMP_NS_MAX = 2**31 * 1_000_000_000
"""Stamps are below 2³¹ s: ``builtin_interfaces/Time.sec`` is an int32 on the wire (about 68 years)."""


def _check_finite(message: str, name: str, value: float) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise MessageError(message, name, value, "is not a number") from None
    if not math.isfinite(number):
        raise MessageError(message, name, value, "is not finite")
    return number


_FLOAT_FIELDS: dict[type, tuple[str, ...]] = {}
"""Per message class: its float fields (the ones ``__post_init__`` checks for finiteness)."""
_FLOAT_GETTERS: dict[type, Callable[[Any], tuple[Any, ...]]] = {}


def _NO_FLOATS(obj: Any) -> tuple[Any, ...]:
    """Getter of a class without float fields (never called: ``__post_init__`` returns early)."""
    return ()


def _float_getter(cls: type) -> Callable[[Any], tuple[Any, ...]]:
    """Build and cache the getter of ``cls``'s float fields (as a tuple, one C call per message)."""
    names = tuple(f.name for f in fields(cls) if f.name != "stamp_ns" and f.type in ("float", float))
    _FLOAT_FIELDS[cls] = names
    if not names:
        getter: Callable[[Any], tuple[Any, ...]] = _NO_FLOATS
    elif len(names) == 1:
        one = operator.attrgetter(names[0])

        def getter(obj: Any) -> tuple[Any, ...]:
            return (one(obj),)
    else:
        getter = operator.attrgetter(*names)
    _FLOAT_GETTERS[cls] = getter
    return getter


def unchecked(cls: type[_T], stamp_ns: int, values: Sequence[Any]) -> _T:
    """Build a message of ``cls`` from its non-stamp field values in declaration order, without
    validation: for trusted producers only (the plant, whose state is finite or it raises)."""
    setter = _SETTERS.get(cls)
    if setter is None:
        setter = _make_setter(cls)
    return setter(stamp_ns, values)


_SETTERS: dict[type, Callable[[int, Sequence[Any]], Any]] = {}


def _field_setter(cls: type, name: str) -> Callable[[Any, Any], None]:
    """Setter of one field that bypasses a frozen class's ``__setattr__``: the slot's own descriptor."""
    slot = inspect.getattr_static(cls, name, None)
    if type(slot) is types.MemberDescriptorType:
        return slot.__set__  # type: ignore[no-any-return]

    def set_field(obj: Any, value: Any) -> None:
        object.__setattr__(obj, name, value)

    return set_field


def _make_setter(cls: type) -> Callable[[int, Sequence[Any]], Any]:
    names = [f.name for f in fields(cls)]
    # each field's slot descriptor sets it directly (what object.__setattr__ finds by name each time)
    setters = {n: _field_setter(cls, n) for n in names}
    body = ["def build(stamp_ns, values):", "    obj = new(cls)", "    set_stamp_ns(obj, stamp_ns)"]
    rest = [n for n in names if n != "stamp_ns"]
    if rest:
        body.append(f"    ({', '.join(f'v{i}' for i in range(len(rest)))},) = values")
        body += [f"    set_{n}(obj, v{i})" for i, n in enumerate(rest)]
    body.append("    return obj")
    scope: dict[str, Any] = {"new": object.__new__, "cls": cls, **{f"set_{n}": f for n, f in setters.items()}}
    exec("\n".join(body), scope)
    setter: Callable[[int, Sequence[Any]], Any] = scope["build"]
    _SETTERS[cls] = setter
    return setter


@dataclass(frozen=True, slots=True)
class _Base:
    """Common part of every message: the simulation-time stamp."""

    stamp_ns: int

    def __post_init__(self) -> None:
        stamp = self.stamp_ns
        if (type(stamp) is not int and (isinstance(stamp, bool) or not isinstance(stamp, int))) or not (
                0 <= stamp < STAMP_NS_MAX):
            raise MessageError(type(self).__name__, "stamp_ns", stamp,
                               f"must be an integer in [0, {STAMP_NS_MAX}) (int32 seconds on the wire)")
        getter = _FLOAT_GETTERS.get(type(self))
        if getter is None:
            getter = _float_getter(type(self))
        if getter is _NO_FLOATS:
            return
        # Fast path: the sum of finite floats is finite unless it overflows; anything else (a
        # non-number, NaN, ±inf, an overflowing sum) takes the per-field check, which names the field.
        try:
            total = sum(getter(self), 0.0)
            if type(total) is float and total - total == 0.0:
                return
        except TypeError:
            pass
        for name in _FLOAT_FIELDS[type(self)]:
            _check_finite(type(self).__name__, name, getattr(self, name))

    @property
    def stamp_s(self) -> float:
        """Stamp in seconds of simulation time."""
        return self.stamp_ns * 1e-9


@dataclass(frozen=True, slots=True)
class JointGroup(_Base):
    """A message carried as ``sensor_msgs/JointState`` with a fixed list of joints.

    ``JOINTS`` lists ``(joint name, position field, velocity field, effort field)``; a field name of
    ``None`` means the joint carries no such value (the whole column is then empty in the carrier).
    """

    JOINTS: ClassVar[tuple[tuple[str, str | None, str | None, str | None], ...]] = ()

    @classmethod
    def joint_names(cls) -> list[str]:
        """Joint names in carrier order."""
        return [j[0] for j in cls.JOINTS]

    def to_arrays(self) -> tuple[list[str], list[float], list[float], list[float]]:
        """``(names, position, velocity, effort)`` as the carrier holds them."""
        plan = _ARRAY_PLANS.get(type(self))
        if plan is None:
            plan = _array_plan(type(self))
        names, getters = plan
        cols = [list(g(self)) if g is not None else [] for g in getters]
        return list(names), cols[0], cols[1], cols[2]

    @classmethod
    def from_arrays(
        cls,
        stamp_ns: int,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        effort: Sequence[float],
    ) -> Self:
        """Build from carrier arrays, checking names, lengths and finiteness."""
        plan = _JOINT_PLANS.get(cls)
        if plan is None:
            plan = _joint_plan(cls)
        expected, widths, order = plan
        # Fast path: names, lengths and finiteness in a few C calls; anything off takes the checks
        # below, which name the field and the value.
        if (len(position), len(velocity), len(effort)) == widths and list(names) == expected:
            flat = [*position, *velocity, *effort]
            try:
                total = sum(flat, 0.0)
                if type(total) is float and total - total == 0.0:
                    row = [float(flat[i]) for i in order]
                    if type(stamp_ns) is int and stamp_ns >= 0:
                        return unchecked(cls, stamp_ns, row)
            except TypeError:
                pass
        message = cls.__name__
        got = list(names)
        if got != expected:
            raise MessageError(message, "name", got, f"expected joints {expected}")
        values: dict[str, float] = {}
        for col, column_name, data in ((1, "position", position), (2, "velocity", velocity),
                                       (3, "effort", effort)):
            has = cls.JOINTS[0][col] is not None
            want = len(expected) if has else 0
            if len(data) != want:
                raise MessageError(message, column_name, list(data), f"expected {want} values, got {len(data)}")
            if not has:
                continue
            for joint, value in zip(cls.JOINTS, data, strict=True):
                attr = str(joint[col])
                values[attr] = _check_finite(message, f"{joint[0]}.{column_name} ({attr})", value)
        return cls(stamp_ns=stamp_ns, **values)


_JOINT_PLANS: dict[type, tuple[list[str], tuple[int, int, int], list[int]]] = {}
_ARRAY_PLANS: dict[type, tuple[tuple[str, ...], list[Callable[[Any], tuple[Any, ...]] | None]]] = {}


def _tuple_getter(attrs: list[str]) -> Callable[[Any], tuple[Any, ...]]:
    """``obj -> (obj.a, obj.b, ...)`` for the attribute names ``attrs`` (a tuple even for one name)."""
    if len(attrs) == 1:
        one = operator.attrgetter(attrs[0])

        def single(obj: Any) -> tuple[Any, ...]:
            return (one(obj),)

        return single
    getter: Callable[[Any], tuple[Any, ...]] = operator.attrgetter(*attrs)
    return getter


def _array_plan(cls: type[JointGroup]) -> tuple[tuple[str, ...], list[Callable[[Any], tuple[Any, ...]] | None]]:
    """(joint names, one getter per carrier column giving its values as a tuple, or None if empty)."""
    getters: list[Callable[[Any], tuple[Any, ...]] | None] = []
    for col in (1, 2, 3):
        if cls.JOINTS[0][col] is None:
            getters.append(None)
            continue
        attrs = [str(j[col]) for j in cls.JOINTS]
        getters.append(_tuple_getter(attrs))
    plan = (tuple(j[0] for j in cls.JOINTS), getters)
    _ARRAY_PLANS[cls] = plan
    return plan


def _joint_plan(cls: type[JointGroup]) -> tuple[list[str], tuple[int, int, int], list[int]]:
    """(joint names, carrier column lengths, index of each dataclass field in position+velocity+effort)."""
    expected = [j[0] for j in cls.JOINTS]
    n = len(expected)
    if not n:
        plan_none: tuple[list[str], tuple[int, int, int], list[int]] = ([], (-1, -1, -1), [])
        _JOINT_PLANS[cls] = plan_none  # never matches: the checks below report what is wrong
        return plan_none
    widths = tuple(n if cls.JOINTS[0][col] is not None else 0 for col in (1, 2, 3))
    where: dict[str, int] = {}
    offset = 0
    for col in (1, 2, 3):
        if widths[col - 1]:
            for i, joint in enumerate(cls.JOINTS):
                where[str(joint[col])] = offset + i
            offset += n
    names = [f.name for f in fields(cls) if f.name != "stamp_ns"]
    if any(name not in where for name in names):  # a field no joint carries: leave it to the checks below
        plan: tuple[list[str], tuple[int, int, int], list[int]] = ([], (-1, -1, -1), [])
    else:
        plan = (expected, (widths[0], widths[1], widths[2]), [where[name] for name in names])
    _JOINT_PLANS[cls] = plan
    return plan


@dataclass(frozen=True, slots=True)
class SignalGroup(_Base):
    """Named scalars carried in ``JointState.position`` (``velocity`` and ``effort`` empty).

    The carrier's names are the dataclass field names (besides ``stamp_ns``), in declaration order.
    """

    @classmethod
    def signal_names(cls) -> list[str]:
        """Signal names in carrier order."""
        return [f.name for f in fields(cls) if f.name != "stamp_ns"]

    def to_arrays(self) -> tuple[list[str], list[float], list[float], list[float]]:
        """``(names, values, [], [])`` as the carrier holds them."""
        names = self.signal_names()
        return names, [float(getattr(self, n)) for n in names], [], []

    @classmethod
    def from_arrays(
        cls,
        stamp_ns: int,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        effort: Sequence[float],
    ) -> Self:
        """Build from carrier arrays, checking names, lengths and finiteness."""
        message = cls.__name__
        expected = cls.signal_names()
        got = list(names)
        if got != expected:
            raise MessageError(message, "name", got, f"expected signals {expected}")
        if len(position) != len(expected):
            raise MessageError(message, "position", list(position),
                               f"expected {len(expected)} values, got {len(position)}")
        if len(velocity) or len(effort):
            raise MessageError(message, "velocity/effort", [list(velocity), list(effort)],
                               "must be empty for a signal group")
        values: dict[str, Any] = {}
        kinds = {f.name: f.type for f in fields(cls)}
        for name, value in zip(expected, position, strict=True):
            number = _check_finite(message, name, value)
            kind = kinds[name]
            if kind in ("bool", bool):
                if number not in (0.0, 1.0):
                    raise MessageError(message, name, value, "must be 0 or 1")
                values[name] = bool(number)
            elif kind in ("ShiftMode", ShiftMode):
                if number not in [float(m) for m in ShiftMode]:
                    raise MessageError(message, name, value, f"must be one of {[int(m) for m in ShiftMode]}")
                values[name] = ShiftMode(int(number))
            else:
                values[name] = number
        return cls(stamp_ns=stamp_ns, **values)


# --------------------------------------------------------------------------------------------------
# Joint groups


@dataclass(frozen=True, slots=True)
class Measurement(JointGroup):
    """What the rig's sensors give the controllers, every 1 ms (§A.1–A.2, Figure A.1).

    Servo angles from 2048-line encoders, shaft speeds from Hall pick-ups (24 / 35 teeth), torques
    from the torque sensors and the amplifiers' current monitors; all quantized and noisy as the plant
    simulates them. Fields and joints are the layout :data:`empact_msgs_py.layouts.MEASUREMENT`.
    """

    JOINTS: ClassVar[tuple[tuple[str, str | None, str | None, str | None], ...]] = MEASUREMENT.carrier()

    # --- generated from layouts.MEASUREMENT by `python -m empact_plant.layouts`: edit the layout, not this block ---
    theta_mp: float
    """Primary servo angle θ_mp (2048-line encoder ×4, eq. 4.1) [rad]."""
    omega_mp: float
    """Primary servo speed ω_mp (encoder angle differenced over 1 ms) [rad/s]."""
    T_mp: float
    """Primary servo torque T_mp as applied (current monitor × k_mp, eq. 2.3) [N·m]."""
    theta_ms: float
    """Secondary servo angle θ_ms (2048-line encoder ×4, eq. 4.1) [rad]."""
    omega_ms: float
    """Secondary servo speed ω_ms (encoder angle differenced over 1 ms) [rad/s]."""
    T_ms: float
    """Secondary servo torque T_ms as applied (current monitor × k_ms, eq. 2.4) [N·m]."""
    theta_p: float
    """Primary shaft angle θ_p (Hall pick-up tooth count, 24 teeth) [rad]."""
    omega_p: float
    """Primary shaft speed ω_p (Hall pick-up, 24 teeth, frequency counter) [rad/s]."""
    T_p: float
    """Input torque T_p (torque sensor between drive motor and TC, eq. 2.6) [N·m]."""
    theta_s: float
    """Secondary shaft angle θ_s (Hall pick-up tooth count, 35 teeth) [rad]."""
    omega_s: float
    """Secondary shaft speed ω_s (Hall pick-up, 35 teeth, frequency counter) [rad/s]."""
    T_d: float
    """Driveshaft torque T_d (strain gauges, telemetry, eq. 2.7) [N·m]."""
    theta_d: float
    """Drive motor S1 (or engine) angle (1024-count encoder) [rad]."""
    omega_d: float
    """Drive motor S1 (or engine) speed ω_d (encoder angle over 10 ms) [rad/s]."""
    T_S1: float
    """Drive motor S1 (or engine) torque T_S1 as delivered [N·m]."""
    theta_l: float
    """Load motor S2 (or dyno roller) angle (1024-count encoder) [rad]."""
    omega_l: float
    """Load motor S2 (or dyno roller) speed ω_l (encoder angle over 10 ms) [rad/s]."""
    T_S2: float
    """Load motor torque T_S2 on the driveline (torque sensor; the dyno brake in the vehicle), positive forward: a
    braking load is negative (§6.4) [N·m]."""
    # --- end of the block generated from layouts.MEASUREMENT ---


@dataclass(frozen=True, slots=True)
class GroundTruth(JointGroup):
    """The simulator's true internal state, every 1 ms: what no rig sensor measures.

    The two last joints are the variator's characteristic quantities, carried as pseudo-joints so
    that ratio and slip are plottable straight from a bag: ``ratio`` is (r_g, ṙ_g, κ) and ``slip`` is
    (ν, ν̇, μ). Fields and joints are the layout :data:`empact_msgs_py.layouts.GROUND_TRUTH`.
    """

    JOINTS: ClassVar[tuple[tuple[str, str | None, str | None, str | None], ...]] = GROUND_TRUTH.carrier()

    # --- generated from layouts.GROUND_TRUTH by `python -m empact_plant.layouts`: edit the layout, not this block ---
    x_p: float
    """Primary moveable sheave position x_p (eq. 3.9) [m]."""
    x_p_dot: float
    """Primary sheave speed ẋ_p [m/s]."""
    F_p: float
    """Primary clamping force F_p (eq. 3.22) [N]."""
    x_s: float
    """Secondary moveable sheave position x_s (eq. 3.9) [m]."""
    x_s_dot: float
    """Secondary sheave speed ẋ_s [m/s]."""
    F_s: float
    """Secondary clamping force F_s (eq. 3.23) [N]."""
    theta_p: float
    """Primary pulley angle θ_p [rad]."""
    omega_p: float
    """Primary pulley speed ω_p [rad/s]."""
    T_p_i: float
    """Belt torque on the primary pulley T_p,i (eq. 3.25) [N·m]."""
    theta_s: float
    """Secondary pulley angle θ_s [rad]."""
    omega_s: float
    """Secondary pulley speed ω_s [rad/s]."""
    T_s_i: float
    """Belt torque on the secondary pulley T_s,i (eq. 3.24) [N·m]."""
    theta_arp: float
    """Primary ratio-adjustment ring angle θ_arp (eq. 3.30) [rad]."""
    omega_arp: float
    """Primary ring speed [rad/s]."""
    T_worm: float
    """Torque in the worm torsion spring (Figure 3.8) [N·m]."""
    theta_ars: float
    """Secondary ring angle θ_ars (eq. 3.33) [rad]."""
    omega_ars: float
    """Secondary ring speed [rad/s]."""
    T_chain: float
    """Torque in the chain spring, at the secondary ring (Figure 3.8) [N·m]."""
    r_g: float
    """Geometric ratio r_g = R_p / R_s (eq. 3.2) [-]."""
    r_g_dot: float
    """Rate of ratio change ṙ_g [1/s]."""
    kappa: float
    """Thrust ratio F_p / F_s (eq. B.1 in steady state) [-]."""
    nu: float
    """Relative slip ν = 1 − r_s / r_g (eq. 3.6) [-]."""
    nu_dot: float
    """Slip rate ν̇ (eq. B.6) [1/s]."""
    mu: float
    """Traction coefficient μ(ν, r_g) in use (eq. 3.24) [-]."""
    # --- end of the block generated from layouts.GROUND_TRUTH ---


check_fields(Measurement, MEASUREMENT)
check_fields(GroundTruth, GROUND_TRUTH)


@dataclass(frozen=True, slots=True)
class ServoCommand(JointGroup):
    """One controller's torque contribution to one servo; the plant sums them per servo.

    Each concrete class names its servo; ``T`` is the torque [N·m]. Published in answer to the
    measurement with the same stamp.
    """

    T: float
    """Servo torque contribution [N·m]."""


@dataclass(frozen=True, slots=True)
class PrimaryServoCommand(ServoCommand):
    """Torque on the primary servo M_p, T_mp [N·m] (from K1)."""

    JOINTS: ClassVar[tuple[tuple[str, str | None, str | None, str | None], ...]] = (
        ("primary_servo", None, None, "T"),
    )


@dataclass(frozen=True, slots=True)
class SecondaryServoCommand(ServoCommand):
    """Torque on the secondary servo M_s, T_ms [N·m] (from K2 or K3)."""

    JOINTS: ClassVar[tuple[tuple[str, str | None, str | None, str | None], ...]] = (
        ("secondary_servo", None, None, "T"),
    )


@dataclass(frozen=True, slots=True)
class MotorCommand(JointGroup):
    """Torque commands of the rig's electric motors (or the vehicle's engine and dyno brake)."""

    JOINTS: ClassVar[tuple[tuple[str, str | None, str | None, str | None], ...]] = (
        ("drive_motor", None, None, "T_S1"),
        ("load_motor", None, None, "T_S2"),
    )

    T_S1: float
    """Drive motor S1 torque command [N·m] (the engine torque on the rig, §7.3)."""
    T_S2: float
    """Load motor S2 torque command [N·m], exerted on the driveline, positive in the sense of forward
    rotation: a braking load is negative (the convention of §6.3–6.4, "T_S2 = −50 N·m")."""


@dataclass(frozen=True, slots=True)
class Disturbance(JointGroup):
    """Injected disturbances: load-torque pulses/steps and identification pulses p1, p2 (Figure 5.5)."""

    JOINTS: ClassVar[tuple[tuple[str, str | None, str | None, str | None], ...]] = (
        ("primary_servo", None, None, "p1"),
        ("secondary_servo", None, None, "p2"),
        ("load_motor", None, None, "T_load"),
    )

    p1: float = 0.0
    """Pulse added to the primary servo torque [N·m]."""
    p2: float = 0.0
    """Pulse added to the secondary servo torque [N·m]."""
    T_load: float = 0.0
    """Torque added to the load motor command [N·m] (same sign as ``MotorCommand.T_S2``: −50 N·m is
    the extra braking load pulse of §6.4.1)."""


# --------------------------------------------------------------------------------------------------
# Signal groups


class ShiftMode(IntEnum):
    """Which pulley-speed limit applies (§7.1): 4, 6 or 10 mm/s."""

    NORMAL = 0
    KICKDOWN = 1
    EMERGENCY = 2


@dataclass(frozen=True, slots=True)
class References(SignalGroup):
    """Strategy → controllers: the CVT component controller's references for one sample (§4.3, §7)."""

    r_g_ref: float
    """Geometric ratio reference r_g,ref [-]."""
    x_p_dot_ref: float
    """Primary sheave speed reference ẋ_p,ref [m/s] (rate-limited, 5 Hz Butterworth, §7.1)."""
    theta_mp_ref: float
    """Primary servo angle reference θ_mp,ref [rad] (static reconstruction eq. 3.9 + 4.2)."""
    nu_ref: float
    """Slip reference ν_ref [-] (§7.2)."""
    T_p_est: float
    """Estimated variator input torque T_p [N·m] (engine map and TC state, §4.3)."""
    T_ice: float
    """Engine (drive motor) torque T_ICE [N·m] used by the switching rules (§7)."""
    tc_locked: bool
    """Torque-converter lock-up clutch closed."""
    shift_mode: ShiftMode
    """Active pulley-speed limit."""


@dataclass(frozen=True, slots=True)
class DriverSignals(SignalGroup):
    """Driver → strategy: the driver's inputs and what it sees, for one sample (§7.3).

    The strategy answers a sample from these signals of the same stamp: throttle, T_e, ω_e and a_b are
    what it needs and cannot read from the measurement.
    """

    v_ref: float
    """Cycle speed v_FTP [m/s]."""
    v: float
    """Vehicle speed v [m/s] as the driver sees it."""
    throttle: float
    """Throttle (accelerator) position φ [-], 0…1 (back-computed from the torque map on the rig); the
    variogram's and the kickdown detection's input (§7.1)."""
    T_e_demand: float
    """Engine torque demand of the speed controller [N·m], before the torque split and the idle guard."""
    T_brake: float
    """Brake torque demand at the wheels [N·m]."""
    T_e: float
    """Engine torque T_e = T_ICE [N·m] as commanded to the drive motor S1 (after the idle guard and the
    engine's torque response, §7.3); the strategy's T_p estimate and switching-rule torque (§4.3, §7)."""
    omega_e: float
    """Engine speed ω_e [rad/s] as the driver estimates it (drive-motor encoder angle differenced over
    the driver's period); the TC lock-up strategy's input (§7)."""
    a_brake: float
    """Braking deceleration a_b = T_b / (m r_wheel) [m/s²] of the brake torque that actually acts (a
    standstill hold counts 0); the emergency-braking detection's input (§7.1)."""


@dataclass(frozen=True, slots=True)
class TcCommand(SignalGroup):
    """Strategy → plant: torque-converter lock-up clutch command."""

    lock: bool
    """Lock-up clutch closed."""


# --------------------------------------------------------------------------------------------------
# Diagnostics


class DiagnosticLevel(IntEnum):
    """``diagnostic_msgs/DiagnosticStatus`` levels."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


@dataclass(frozen=True, slots=True)
class DiagnosticStatus:
    """One component's health: who, how well, why, and named values (modes, gains, counters)."""

    name: str
    level: DiagnosticLevel
    message: str
    hardware_id: str = ""
    values: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class Diagnostics(_Base):
    """``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics``."""

    status: tuple[DiagnosticStatus, ...] = ()
