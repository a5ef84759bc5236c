"""The contract's layouts (issue 22): MEASUREMENT and GROUND_TRUTH are the messages' fields and joints."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from empact_msgs_py import layouts as lo
from empact_msgs_py.types import GroundTruth, JointGroup, Measurement

CASES = [(Measurement, lo.MEASUREMENT), (GroundTruth, lo.GROUND_TRUTH)]


@pytest.mark.parametrize(("cls", "layout"), CASES, ids=lambda c: getattr(c, "__name__", ""))
def test_message_fields_and_joints_are_the_layout(cls: type[JointGroup], layout: lo.JointLayout) -> None:
    assert tuple(f.name for f in dataclasses.fields(cls))[1:] == layout.names
    assert layout.carrier() == cls.JOINTS
    # The carrier runs joint by joint through (position, velocity, effort): the layout's index order.
    assert [a for j in cls.JOINTS for a in j[1:]] == list(layout.names)
    assert [layout.index(n) for n in layout.names] == list(range(len(layout)))


@pytest.mark.parametrize(("cls", "layout"), CASES, ids=lambda c: getattr(c, "__name__", ""))
def test_field_docstrings_are_generated_from_the_layout(cls: type, layout: lo.JointLayout) -> None:
    path = Path(lo.__file__).with_name("types.py")
    assert not lo.write_block(path, f"layouts.{layout.name}", lo.fields_source(layout), check=True)
    assert all(s.unit and s.meaning for s in layout)


def test_check_fields_names_a_stale_class() -> None:
    @dataclasses.dataclass(frozen=True)
    class Stale:
        stamp_ns: int
        theta_mp: float

    with pytest.raises(lo.LayoutError, match="Stale fields"):
        lo.check_fields(Stale, lo.MEASUREMENT)


def test_layout_rejects_duplicates_and_bad_names() -> None:
    a = lo.Signal("a", "m", "one")
    with pytest.raises(lo.LayoutError, match="twice"):
        lo.Layout("L", (a, a))
    with pytest.raises(lo.LayoutError, match="twice"):
        lo.Layout("L", (lo.Signal("x_p", "m", "one"), lo.Signal("X_P", "m", "two")))  # same constant X_X_P
    with pytest.raises(lo.LayoutError, match="identifier"):
        lo.Layout("L", (lo.Signal("a b", "m", "one"),))
    with pytest.raises(lo.LayoutError, match="unit and a meaning"):
        lo.Layout("L", (lo.Signal("a", "", "one"),))


def test_constants_and_blocks() -> None:
    layout = lo.Layout("L", (lo.Signal("a", "m", "one"), lo.Signal("b", "m", "two"), lo.Signal("c", "m", "three")))
    assert layout.constants("L_", {"BC": ["b", "c"]}) == {"L_A": 0, "L_B": 1, "L_C": 2, "L_BC": 1, "L_N": 3}
    with pytest.raises(lo.LayoutError, match="contiguous"):
        layout.constants("L_", {"AC": ["a", "c"]})
    namespace = {"__name__": "m", "L_A": 0, "L_B": 2, "L_C": 2, "L_N": 3, "L_OLD": 7}
    with pytest.raises(lo.LayoutError, match=r"L_B.*L_OLD"):
        lo.check_constants(namespace, layout, "L_")


def test_write_block_rewrites_only_between_its_markers(tmp_path: Path) -> None:
    layout = lo.Layout("L", (lo.Signal("a", "m", "one"), lo.Signal("b", "m", "two")))
    path = tmp_path / "mod.py"
    begin, end = lo._BEGIN.format(tag="t"), lo._END.format(tag="t")
    path.write_text(f"x = 1\n{begin}\nL_A = 5\n{end}\ny = 2\n", encoding="utf-8")
    assert lo.write_block(path, "t", lo.constants_source(layout, "L_"), check=True)
    assert "L_A = 5" in path.read_text(encoding="utf-8")  # check changes nothing
    assert lo.write_block(path, "t", lo.constants_source(layout, "L_"))
    namespace: dict[str, object] = {}
    exec(path.read_text(encoding="utf-8"), namespace)
    assert (namespace["x"], namespace["y"], namespace["L_A"], namespace["L_B"], namespace["L_N"]) == (1, 2, 0, 1, 2)
    assert not lo.write_block(path, "t", lo.constants_source(layout, "L_"))
    with pytest.raises(lo.LayoutError, match="no block"):
        lo.write_block(path, "other", "")
