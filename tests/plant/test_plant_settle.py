"""Settling the plant at the slip reference (App. B.1–B.3): T_ms found by secant on the settled slip."""

from __future__ import annotations

from typing import Any

import pytest

from empact_plant.errors import SimulationError
from empact_plant.linear import OperatingPoint
from empact_plant.model import Plant
from empact_plant.params import load_params
from empact_plant.settle import holding_T_ms, settle_at_slip_ref

P = load_params("rig-p2")


def test_without_load_any_clamping_holds() -> None:
    assert holding_T_ms(P, {"r_g": 1.0, "omega_p": 200.0, "T_load": 0.0}, lambda r_g, T_p: 0.01) == 0.05
    assert holding_T_ms(P, {"r_g": 1.0, "omega_p": 200.0, "T_load": -50.0}, lambda r_g, T_p: 0.0) == 0.05


@pytest.mark.parametrize("r_g", [0.5, 1.0, 2.0])
def test_the_settled_slip_is_the_reference(r_g: float) -> None:
    plant = Plant(P)
    init: dict[str, Any] = {"r_g": r_g, "omega_p": 200.0, "T_load": -50.0, "tc_locked": True}
    hold, T_ms = settle_at_slip_ref(plant, init, lambda r, T_p: 0.005)
    _, truth = plant.measure()
    assert truth.nu == pytest.approx(0.005, abs=2e-5)
    assert T_ms > 0.05
    # a plant elsewhere (a plant node in another process) settled at the T_ms found is in the same state
    again = Plant(P)
    assert again.settle(OperatingPoint(**{**init, "T_ms": T_ms})) == hold
    assert again.measure()[1] == truth


def test_a_reference_no_clamping_reaches_names_the_point() -> None:
    plant = Plant(P)
    with pytest.raises(SimulationError, match="no clamping torque carries the load"):
        settle_at_slip_ref(plant, {"r_g": 1.0, "omega_p": 200.0, "T_load": -1e6, "tc_locked": True},
                           lambda r, T_p: 0.01)
