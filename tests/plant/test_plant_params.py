"""Parameter sets: every leaf has provenance, stated figures of SPEC §4 hold statically."""

from __future__ import annotations

import pytest

from empact_plant.errors import ParameterError
from empact_plant.params import PARAMETER_SETS, load_params, provenance


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_every_leaf_has_provenance(name: str) -> None:
    src = provenance(name)
    assert len(src) > 80
    for key, text in src.items():
        assert text.split(":")[0] in ("thesis", "derived", "assumed"), key
        assert len(text) > 12, key


def test_rig_p2_stated_reductions() -> None:
    a = load_params("rig-p2").actuation
    # §6.4.1: 1 rad of θ_mp is 0.05 mm of sheave travel; §3.5: 0.2 N·m → 10 kN friction-free.
    assert a.s * a.z / a.r_w == pytest.approx(5e-5, rel=1e-9)
    for T_ms, F_s in ((0.1, 5e3), (0.2, 10e3), (0.6, 30e3)):
        assert T_ms * a.r_s == pytest.approx(F_s, rel=0.15)


def test_hold_torque_b3_with_worm_efficiency() -> None:
    p = load_params("rig-p2")
    a = p.actuation
    # B.3 friction-free: (κ − 1) T_ms r_s / r_p = 1.5 N·m at κ = 2, T_ms = 0.6; the worm at η_w makes it 2.
    friction_free = (2.0 - 1.0) * 0.6 * a.r_s / a.r_p
    assert friction_free == pytest.approx(1.5, rel=1e-6)
    assert friction_free / p.friction.eta_worm == pytest.approx(2.0, rel=0.1)


def test_p2_primary_torque_constant_from_voltage_constant() -> None:
    k = load_params("rig-p2").servo_p.k
    assert k == pytest.approx(17.73 * 60.0 / (2.0 * 3.141592653589793 * 1000.0), rel=1e-3)


def test_vehicle_section_only_in_audi() -> None:
    assert load_params("rig-p2").vehicle is None
    v = load_params("audi-a3").vehicle
    assert v is not None
    assert v.mass == 1360.0


def test_bad_leaf_rejected(tmp_path) -> None:
    from importlib import resources

    text = resources.files("empact_plant.params").joinpath("rig-p2.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace('k_w: {value: ', 'k_w: {value: -', 1))
    with pytest.raises(ParameterError, match=r"compliance\.k_w"):
        load_params(bad)
