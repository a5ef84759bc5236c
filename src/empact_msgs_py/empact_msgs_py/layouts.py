"""Named vectors: which signal sits at which index, with its unit and meaning, defined once.

A :class:`Layout` is the one table of a vector (python-control's named signals, what a ROS ``.msg`` is to
its generated class). Everything positional derives from it: a message's fields, its ``JointState``
joints, a kernel's index constants. The fields and constants are written into their modules as plain
code by :func:`write_block` (``python -m empact_plant.layouts`` regenerates every block), because mypy
must see a field and numba's cache must see a constant change in the file that uses it; each module
checks its block against the layout at import (:func:`check_fields`, :func:`check_constants`).

This module holds the two layouts of the contract, :data:`MEASUREMENT` (thesis §A.1–A.2) and
:data:`GROUND_TRUTH`; the plant's own vectors are in :mod:`empact_plant.layouts`.
"""

from __future__ import annotations

import dataclasses
import re
import sys
import textwrap
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from empact_msgs_py.errors import ContractError

__all__ = [
    "GROUND_TRUTH",
    "MEASUREMENT",
    "Joint",
    "JointLayout",
    "Layout",
    "LayoutError",
    "Signal",
    "check_constants",
    "check_fields",
    "constants_source",
    "fields_source",
    "write_block",
    "write_types",
]

_WIDTH = 120
"""Line length of the generated code (the project's ruff setting)."""
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


class LayoutError(ContractError, ValueError):
    """A layout is ill-formed, or code derived from it is stale (names the layout and what differs)."""


class Signal(NamedTuple):
    """One named entry of a vector: its identifier, SI unit and a one-line meaning with the thesis symbol."""

    name: str
    unit: str
    meaning: str


class Layout:
    """An ordered vector of named signals; index ``i`` holds ``signals[i]``.

    Names are identifiers and unique; the index constant of a signal is ``prefix + name.upper()``
    (:meth:`constants`), so these too must be unique.
    """

    __slots__ = ("_index", "name", "signals")

    def __init__(self, name: str, signals: Iterable[Signal]) -> None:
        self.name = name
        self.signals: tuple[Signal, ...] = tuple(signals)
        self._index: dict[str, int] = {}
        upper: set[str] = set()
        for i, s in enumerate(self.signals):
            if not _NAME.match(s.name):
                raise LayoutError(f"layout {name}: signal {i} name {s.name!r} is not an identifier")
            if s.name in self._index or s.name.upper() in upper:
                raise LayoutError(f"layout {name}: signal name {s.name!r} appears twice")
            if not s.unit or not s.meaning:
                raise LayoutError(f"layout {name}: signal {s.name!r} needs a unit and a meaning")
            self._index[s.name] = i
            upper.add(s.name.upper())

    def __len__(self) -> int:
        return len(self.signals)

    def __iter__(self) -> Iterator[Signal]:
        return iter(self.signals)

    def __repr__(self) -> str:
        return f"Layout({self.name!r}, {len(self)} signals)"

    @property
    def names(self) -> tuple[str, ...]:
        """Signal names in index order."""
        return tuple(s.name for s in self.signals)

    def index(self, name: str) -> int:
        """Index of the signal ``name``."""
        try:
            return self._index[name]
        except KeyError:
            raise LayoutError(f"layout {self.name} has no signal {name!r}") from None

    def block(self, names: Sequence[str]) -> int:
        """Start index of ``names``, which must sit next to each other in this order (a kernel's slice)."""
        start = self.index(names[0])
        for k, n in enumerate(names):
            if self.index(n) != start + k:
                raise LayoutError(f"layout {self.name}: {list(names)} are not contiguous in this order")
        return start

    def constants(self, prefix: str, blocks: Mapping[str, Sequence[str]] | None = None) -> dict[str, int]:
        """The index constants: ``prefix + NAME`` per signal, ``prefix + block`` per block start, ``prefix + N``."""
        out = {prefix + s.name.upper(): i for i, s in enumerate(self.signals)}
        for block, names in (blocks or {}).items():
            key = prefix + block
            if key in out:
                raise LayoutError(f"layout {self.name}: block {key} is also a signal's constant")
            out[key] = self.block(names)
        if prefix + "N" in out:
            raise LayoutError(f"layout {self.name}: a signal's constant is {prefix}N, the size's name")
        out[prefix + "N"] = len(self)
        return out


class Joint(NamedTuple):
    """One joint of a ``JointState`` message: its name and the signals in ``position``, ``velocity``, ``effort``."""

    name: str
    position: Signal
    velocity: Signal
    effort: Signal


class JointLayout(Layout):
    """The layout of a :class:`~empact_msgs_py.types.JointGroup` message: joints in carrier order.

    The vector (and the dataclass's fields) runs joint by joint: position, velocity, effort of the
    first joint, then of the next.
    """

    __slots__ = ("joints",)

    def __init__(self, name: str, joints: Iterable[Joint]) -> None:
        self.joints: tuple[Joint, ...] = tuple(joints)
        super().__init__(name, (s for j in self.joints for s in (j.position, j.velocity, j.effort)))
        if len({j.name for j in self.joints}) != len(self.joints):
            raise LayoutError(f"layout {name}: a joint name appears twice")

    def carrier(self) -> tuple[tuple[str, str | None, str | None, str | None], ...]:
        """``JointGroup.JOINTS``: (joint, position field, velocity field, effort field) per joint."""
        return tuple((j.name, j.position.name, j.velocity.name, j.effort.name) for j in self.joints)


# --------------------------------------------------------------------------------------------------
# Generated code and its checks

_BEGIN = "# --- generated from {tag} by `python -m empact_plant.layouts`: edit the layout, not this block ---"
_END = "# --- end of the block generated from {tag} ---"


def constants_source(layout: Layout, prefix: str, blocks: Mapping[str, Sequence[str]] | None = None) -> str:
    """Module-level ``NAME = index`` lines of :meth:`Layout.constants`, each with the signal's unit and meaning."""
    notes = {prefix + s.name.upper(): f"  # [{s.unit}] {s.meaning}" for s in layout}
    lines = []
    for key, value in layout.constants(prefix, blocks).items():
        note = notes.get(key) or (f"  # start of {', '.join(blocks[key[len(prefix):]])}" if blocks and
                                  key[len(prefix):] in blocks else f"  # size of {layout.name}")
        line = f"{key} = {value}{note}"
        while len(line) > _WIDTH:  # drop words from the end of the comment
            line = line[:line.rstrip(" …").rfind(" ")] + " …"
        lines.append(line)
    return "\n".join(lines)


def fields_source(layout: Layout, indent: str = "    ") -> str:
    """Dataclass field declarations, one ``name: float`` per signal with its docstring (unit and meaning)."""
    lines = []
    for s in layout:
        lines.append(f"{indent}{s.name}: float")
        doc = textwrap.wrap(f'"""{s.meaning} [{s.unit}]."""', width=_WIDTH - len(indent))
        lines += [indent + part for part in doc]
    return "\n".join(lines)


def write_block(path: Path, tag: str, body: str, *, check: bool = False) -> bool:
    """Replace the block generated from ``tag`` in the file ``path`` by ``body``; True if it changed.

    With ``check``, only report whether it would change (a test's "the generated code is current").
    """
    text = path.read_text(encoding="utf-8")
    begin, end = _BEGIN.format(tag=tag), _END.format(tag=tag)
    head, sep, rest = text.partition(begin)
    _old, sep2, tail = rest.partition(end)
    if not sep or not sep2:
        raise LayoutError(f"{path}: no block generated from {tag} (markers {begin!r} … {end!r})")
    indent = head[head.rfind("\n") + 1:]
    new_text = f"{head}{begin}\n{body}\n{indent}{end}{tail}"
    if new_text == text:
        return False
    if not check:
        path.write_text(new_text, encoding="utf-8")
    return True


_GENERATORS = ("empact_plant.layouts",)


def _regenerating() -> bool:
    """True in the process of ``python -m empact_plant.layouts``, which imports the stale modules it is about
    to rewrite: the import checks stand aside there."""
    argv = sys.orig_argv
    return any(argv[i] == "-m" and argv[i + 1] in _GENERATORS for i in range(len(argv) - 1))


def check_constants(namespace: Mapping[str, Any], layout: Layout, prefix: str,
                    blocks: Mapping[str, Sequence[str]] | None = None) -> None:
    """Raise :class:`LayoutError` unless ``namespace`` holds exactly ``layout``'s index constants (import check)."""
    want = layout.constants(prefix, blocks)
    if _regenerating():
        return
    wrong = {k: (namespace.get(k), v) for k, v in want.items() if namespace.get(k) != v}
    extra = sorted(k for k, v in namespace.items() if k.startswith(prefix) and type(v) is int and k not in want)
    if wrong or extra:
        raise LayoutError(f"{namespace.get('__name__', '?')}: index constants {prefix}* differ from layout "
                          f"{layout.name} (have, want) {wrong}, unknown {extra}: run `python -m empact_plant.layouts`")


def check_fields(cls: type, layout: Layout) -> None:
    """Raise :class:`LayoutError` unless ``cls``'s fields after ``stamp_ns`` are ``layout``'s names in order."""
    have = tuple(f.name for f in dataclasses.fields(cls) if f.name != "stamp_ns")
    if have != layout.names and not _regenerating():
        raise LayoutError(f"{cls.__name__} fields {have} differ from layout {layout.name} {layout.names}: "
                          "run `python -m empact_plant.layouts`")


def write_types(*, check: bool = False) -> list[str]:
    """Regenerate the message fields of :mod:`empact_msgs_py.types`; the tags of the blocks that changed."""
    path = Path(__file__).with_name("types.py")
    changed = []
    for tag, layout in (("layouts.MEASUREMENT", MEASUREMENT), ("layouts.GROUND_TRUTH", GROUND_TRUTH)):
        if write_block(path, tag, fields_source(layout), check=check):
            changed.append(f"{path.name}: {tag}")
    return changed


# --------------------------------------------------------------------------------------------------
# The contract's layouts


def _joint(name: str, *signals: tuple[str, str, str]) -> Joint:
    position, velocity, effort = (Signal(*s) for s in signals)
    return Joint(name, position, velocity, effort)


MEASUREMENT = JointLayout("MEASUREMENT", (
    _joint("primary_servo",
           ("theta_mp", "rad", "Primary servo angle θ_mp (2048-line encoder ×4, eq. 4.1)"),
           ("omega_mp", "rad/s", "Primary servo speed ω_mp (encoder angle differenced over 1 ms)"),
           ("T_mp", "N·m", "Primary servo torque T_mp as applied (current monitor × k_mp, eq. 2.3)")),
    _joint("secondary_servo",
           ("theta_ms", "rad", "Secondary servo angle θ_ms (2048-line encoder ×4, eq. 4.1)"),
           ("omega_ms", "rad/s", "Secondary servo speed ω_ms (encoder angle differenced over 1 ms)"),
           ("T_ms", "N·m", "Secondary servo torque T_ms as applied (current monitor × k_ms, eq. 2.4)")),
    _joint("primary_shaft",
           ("theta_p", "rad", "Primary shaft angle θ_p (Hall pick-up tooth count, 24 teeth)"),
           ("omega_p", "rad/s", "Primary shaft speed ω_p (Hall pick-up, 24 teeth, frequency counter)"),
           ("T_p", "N·m", "Input torque T_p (torque sensor between drive motor and TC, eq. 2.6)")),
    _joint("secondary_shaft",
           ("theta_s", "rad", "Secondary shaft angle θ_s (Hall pick-up tooth count, 35 teeth)"),
           ("omega_s", "rad/s", "Secondary shaft speed ω_s (Hall pick-up, 35 teeth, frequency counter)"),
           ("T_d", "N·m", "Driveshaft torque T_d (strain gauges, telemetry, eq. 2.7)")),
    _joint("drive_motor",
           ("theta_d", "rad", "Drive motor S1 (or engine) angle (1024-count encoder)"),
           ("omega_d", "rad/s", "Drive motor S1 (or engine) speed ω_d (encoder angle over 10 ms)"),
           ("T_S1", "N·m", "Drive motor S1 (or engine) torque T_S1 as delivered")),
    _joint("load_motor",
           ("theta_l", "rad", "Load motor S2 (or dyno roller) angle (1024-count encoder)"),
           ("omega_l", "rad/s", "Load motor S2 (or dyno roller) speed ω_l (encoder angle over 10 ms)"),
           ("T_S2", "N·m", "Load motor torque T_S2 on the driveline (torque sensor; the dyno brake in the "
                           "vehicle), positive forward: a braking load is negative (§6.4)")),
))
"""What the rig's sensors give the controllers every 1 ms (§A.1–A.2): :class:`~empact_msgs_py.types.Measurement`."""

GROUND_TRUTH = JointLayout("GROUND_TRUTH", (
    _joint("primary_sheave",
           ("x_p", "m", "Primary moveable sheave position x_p (eq. 3.9)"),
           ("x_p_dot", "m/s", "Primary sheave speed ẋ_p"),
           ("F_p", "N", "Primary clamping force F_p (eq. 3.22)")),
    _joint("secondary_sheave",
           ("x_s", "m", "Secondary moveable sheave position x_s (eq. 3.9)"),
           ("x_s_dot", "m/s", "Secondary sheave speed ẋ_s"),
           ("F_s", "N", "Secondary clamping force F_s (eq. 3.23)")),
    _joint("primary_pulley",
           ("theta_p", "rad", "Primary pulley angle θ_p"),
           ("omega_p", "rad/s", "Primary pulley speed ω_p"),
           ("T_p_i", "N·m", "Belt torque on the primary pulley T_p,i (eq. 3.25)")),
    _joint("secondary_pulley",
           ("theta_s", "rad", "Secondary pulley angle θ_s"),
           ("omega_s", "rad/s", "Secondary pulley speed ω_s"),
           ("T_s_i", "N·m", "Belt torque on the secondary pulley T_s,i (eq. 3.24)")),
    _joint("primary_ring",
           ("theta_arp", "rad", "Primary ratio-adjustment ring angle θ_arp (eq. 3.30)"),
           ("omega_arp", "rad/s", "Primary ring speed"),
           ("T_worm", "N·m", "Torque in the worm torsion spring (Figure 3.8)")),
    _joint("secondary_ring",
           ("theta_ars", "rad", "Secondary ring angle θ_ars (eq. 3.33)"),
           ("omega_ars", "rad/s", "Secondary ring speed"),
           ("T_chain", "N·m", "Torque in the chain spring, at the secondary ring (Figure 3.8)")),
    _joint("ratio",
           ("r_g", "-", "Geometric ratio r_g = R_p / R_s (eq. 3.2)"),
           ("r_g_dot", "1/s", "Rate of ratio change ṙ_g"),
           ("kappa", "-", "Thrust ratio F_p / F_s (eq. B.1 in steady state)")),
    _joint("slip",
           ("nu", "-", "Relative slip ν = 1 − r_s / r_g (eq. 3.6)"),
           ("nu_dot", "1/s", "Slip rate ν̇ (eq. B.6)"),
           ("mu", "-", "Traction coefficient μ(ν, r_g) in use (eq. 3.24)")),
))
"""The simulator's true internal state every 1 ms: :class:`~empact_msgs_py.types.GroundTruth`. The two last
joints are pseudo-joints, so that ratio and slip plot straight from a bag."""

