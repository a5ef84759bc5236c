"""Slip reference of §7.2: LOW/MED/OD tables, linear in r_g, lowered so that T_ms >= 0.1 N·m."""

from __future__ import annotations

import numpy as np
import pytest

from empact_plant.params import load_params
from empact_strategy.slipref import ExponentialTraction, PlantTraction, SlipParams, SlipReference

PARAMS = load_params("rig-p2")
F_S_PER_T_MS = PARAMS.actuation.r_s


def refs() -> list[SlipReference]:
    return [SlipReference(PARAMS.geometry, F_S_PER_T_MS),
            SlipReference(PARAMS.geometry, F_S_PER_T_MS, traction=PlantTraction(PARAMS.traction))]


def test_floor_is_5kN_on_rig_p2() -> None:
    assert SlipReference(PARAMS.geometry, F_S_PER_T_MS).F_s_min == pytest.approx(5e3, rel=1e-9)


@pytest.mark.parametrize(("r_g", "nu"), [(0.5, 0.018), (1.0, 0.008), (2.0, 0.008), (0.75, 0.013), (1.5, 0.008)])
def test_high_load_values_and_interpolation(r_g: float, nu: float) -> None:
    for s in refs():
        assert s.reference(r_g, 150.0) == pytest.approx(nu, rel=1e-9)


@pytest.mark.parametrize("r_g", [0.4, 0.5, 0.8, 1.0, 1.6, 2.0, 2.26])
def test_slip_floor_keeps_clamping_above_5kN(r_g: float) -> None:
    for s in refs():
        for T_p in np.linspace(1.0, 150.0, 60):
            nu = s.reference(r_g, float(T_p))
            assert 0.0 < nu <= s.table(r_g, float(T_p)) + 1e-15
            F_s = s.required_clamping(r_g, float(T_p), nu)
            assert F_s >= s.F_s_min * (1.0 - 1e-6)
            if nu < s.table(r_g, float(T_p)) - 1e-12:  # lowered: exactly at the floor
                assert F_s == pytest.approx(s.F_s_min, rel=1e-6)


def test_reference_rises_with_load_and_is_lowered_at_light_load() -> None:
    for s in refs():
        loads = np.linspace(0.0, 150.0, 151)
        nu = np.array([s.reference(1.0, float(T)) for T in loads])
        assert np.all(np.diff(nu) >= -1e-15)
        assert nu[5] < s.table(1.0, 5.0)  # 5 N·m: lowered by the floor
        assert nu[0] == 0.0


def test_exponential_traction_inverse() -> None:
    tr = ExponentialTraction(SlipParams())
    for r_g in (0.5, 1.0, 2.0):
        for nu in (0.001, 0.005, 0.01):
            assert tr.nu(tr.mu(nu, r_g), r_g) == pytest.approx(nu, rel=1e-9)
    assert tr.nu(0.2, 1.0) == np.inf


def test_plant_traction_copy_matches_the_plant() -> None:
    from empact_plant.traction import slip_for_traction, traction

    pt = PlantTraction(PARAMS.traction)
    for r_g in (0.4, 0.7, 1.1, 1.8, 2.26):
        for nu in (0.0005, 0.003, 0.006):
            assert pt.mu(nu, r_g) == pytest.approx(traction(PARAMS.traction, nu, r_g), rel=1e-12)
            mu = pt.mu(nu, r_g)
            assert pt.nu(mu, r_g) == pytest.approx(slip_for_traction(PARAMS.traction, mu, r_g), rel=1e-9)
