"""Settling the plant at an operating point whose clamping puts it at a slip reference (App. B.1–B.3, §6.3).

A run starts from steady state (:meth:`empact_plant.model.Plant.settle`). Where the initial point leaves the
secondary servo torque T_ms open (``T_ms: auto`` in a scenario), :func:`settle_at_slip_ref` finds the T_ms
whose settled slip is the slip reference ν_ref(r_g, T_p) the run will track, so that the slip controller
starts where it is asked to be. The reference is a function handed in: the plant knows no strategy.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from empact_plant import geometry
from empact_plant.errors import SimulationError
from empact_plant.linear import OperatingPoint
from empact_plant.model import Plant, PlantCommand
from empact_plant.params import PlantParams
from empact_plant.traction import required_clamping

__all__ = ["SlipReference", "holding_T_ms", "settle_at_slip_ref"]

SlipReference = Callable[[float, float], float]
"""ν_ref(r_g, T_p) [-]: the slip reference at ratio r_g and input torque T_p [N·m]."""

_T_MS_MIN = 0.05
"""Least secondary servo torque of the start [N·m]: any clamping holds a point without load."""


def holding_T_ms(params: PlantParams, init: Mapping[str, Any], nu_ref: SlipReference) -> float:
    """T_ms [N·m] whose clamping force carries the initial load at the slip reference (eq. 3.24–3.25
    inverted, F_s = T_ms r_s), at least 0.05 N·m: the start of :func:`settle_at_slip_ref`.

    The reference is taken at T_p = r_g T_s, T_s the load through the gearbox and FDR (a load-dependent
    reference needs it). With no load, or a reference of 0 (§7.2's at no load), any clamping holds: 0.05 N·m."""
    r_g = float(init["r_g"])
    d = params.driveline
    T_s = -float(init.get("T_load", 0.0)) * d.r_GB * d.i_FDR
    nu = nu_ref(r_g, r_g * T_s)
    if T_s == 0.0 or nu <= 0.0:
        return _T_MS_MIN
    x_p, x_s = geometry.positions_from_ratio(params.geometry, r_g)
    R_p, _ = geometry.radii(params.geometry, x_p, x_s)
    F = required_clamping(params.traction, r_g * T_s, nu, r_g, float(R_p), params.geometry.beta)
    return max(float(F / params.actuation.r_s), _T_MS_MIN)


def settle_at_slip_ref(plant: Plant, init: Mapping[str, Any], nu_ref: SlipReference) -> tuple[PlantCommand, float]:
    """Settle ``plant`` at ``init`` with the T_ms that puts it at the slip reference (secant on the settled
    slip, starting from the friction-free estimate of :func:`holding_T_ms`); returns (hold command, T_ms).

    A load-dependent reference is taken at the settled drive torque T_S1, the rig script's T_p estimate
    (the clamping's losses move it a little), so that the run starts at its first reference — where the
    plant can settle there: a reference at the edge of the traction peak may not be (§6.3's 0.8 % at r_g 2
    under a large load: no settled state carries the load below some T_ms, and the secant, pushed back up
    each time, stops short of the reference). :class:`SimulationError` if no clamping carries the load."""
    r_g = float(init["r_g"])

    def error_at(T_ms: float) -> tuple[float, float]:
        """(T_ms actually settled, slip − reference); clamps harder until the load can be carried."""
        for _ in range(60):
            try:
                plant.settle(OperatingPoint(**{**init, "T_ms": T_ms}))
            except ValueError:
                T_ms *= 1.1
                continue
            meas, truth = plant.measure()
            return T_ms, float(truth.nu) - nu_ref(r_g, meas.T_S1)
        raise SimulationError(f"initial point {dict(init)}: no clamping torque carries the load")

    T0, e0 = error_at(holding_T_ms(plant.params, init, nu_ref) * 1.2)
    T1, e1 = error_at(T0 * 1.1)
    for _ in range(15):
        if abs(e1) < 2e-5 or e1 == e0:
            break
        T2 = T1 - e1 * (T1 - T0) / (e1 - e0)
        T2 = min(max(T2, 0.7 * T1), 1.5 * T1)
        T0, e0 = T1, e1
        T1, e1 = error_at(T2)
    return plant.settle(OperatingPoint(**{**init, "T_ms": T1})), float(T1)
