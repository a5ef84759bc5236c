"""Vehicle road load and driveline kinematics shared by the driver, the strategy and the plant (§7.3–7.4).

:class:`RoadLoad` is the model of the chassis dyno of §A.3 — a 1360 kg vehicle with rolling resistance
and air drag — and the road-load feedforward of the driver (§7.3). It is written once here so that
the plant's load motor (on the rig) or the dyno (in the vehicle) and the driver's feedforward use the
same numbers: ``RoadLoad.from_params(params)`` reads the plant's ``vehicle`` section when the set has
one.

:class:`Driveline` carries the kinematics between the secondary shaft, the wheels and the load motor
(final drive i_FDR = ω_ds / ω_s, fixed gearbox r_GB = ω_l / ω_ds, wheel radius) and the rig's
load-side inertia that the load motor must complement to emulate the vehicle mass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from empact_strategy.errors import ParameterError

__all__ = ["Driveline", "G", "RoadLoad"]

G = 9.81
"""Gravitational acceleration [m/s²]."""

ArrayLike = float | npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class RoadLoad:
    """Road load F = m g f_r + ½ ρ C_d A v² of the simulated vehicle, and its inertia (§7.3, §A.3)."""

    mass: float = 1360.0
    """Vehicle test mass m [kg] — thesis §7.4 / §A.3 (the chassis dyno's simulated vehicle)."""
    r_wheel: float = 0.31
    """Wheel rolling radius [m] — assumed: 205/55 R16 tyre of the Audi A3 (as the plant's audi-a3 set)."""
    f_roll: float = 0.012
    """Rolling resistance coefficient [-] — assumed: passenger-car radial tyre on a dyno roller."""
    cdA: float = 0.70
    """Drag area C_d·A [m²] — assumed: Audi A3 8P, C_d ≈ 0.32, A ≈ 2.2 m² (as the plant's audi-a3 set)."""
    rho_air: float = 1.2
    """Air density [kg/m³] — assumed: 20 °C, sea level."""

    def __post_init__(self) -> None:
        for name in ("mass", "r_wheel", "cdA", "rho_air"):
            if not getattr(self, name) > 0.0:
                raise ParameterError(f"road_load.{name}", getattr(self, name), "must be > 0")
        if not 0.0 <= self.f_roll < 0.1:
            raise ParameterError("road_load.f_roll", self.f_roll, "must lie in [0, 0.1)")

    @classmethod
    def from_params(cls, params: Any) -> RoadLoad:
        """The plant's ``vehicle`` section if the parameter set has one, else these defaults."""
        vehicle = getattr(params, "vehicle", None)
        if vehicle is None:
            return cls()
        return cls(mass=float(vehicle.mass), r_wheel=float(vehicle.r_wheel), f_roll=float(vehicle.f_roll),
                   cdA=float(vehicle.cdA), rho_air=float(vehicle.rho_air))

    def force(self, v: ArrayLike) -> ArrayLike:
        """Road-load force F_road(v) [N] opposing forward motion; rolling resistance fades in below 0.5 m/s
        (tanh) so that it is zero at standstill and continuous."""
        if isinstance(v, float):
            return self.mass * G * self.f_roll * math.tanh(v / 0.5) + 0.5 * self.rho_air * self.cdA * v * abs(v)
        v_arr = np.asarray(v, dtype=float)
        out = self.mass * G * self.f_roll * np.tanh(v_arr / 0.5) + 0.5 * self.rho_air * self.cdA * v_arr * np.abs(v_arr)
        return float(out) if np.ndim(out) == 0 else out

    def wheel_torque(self, v: ArrayLike) -> ArrayLike:
        """Road-load torque at the wheels F_road(v)·r_wheel [N·m]."""
        return self.force(v) * self.r_wheel

    @property
    def wheel_inertia(self) -> float:
        """Vehicle mass as an inertia at the wheels m r_wheel² [kg·m²]."""
        return self.mass * self.r_wheel**2


@dataclass(frozen=True, slots=True)
class Driveline:
    """Secondary shaft → wheels → load motor kinematics and the rig's load-side inertia."""

    i_FDR: float = 1.0 / 5.5
    """Final drive speed ratio ω_ds/ω_s [-] — assumed 1/5.5 (CK2 final drive, as the plant's sets)
    unless the plant parameter set has ``driveline.i_FDR``."""
    r_GB: float = 5.36
    """Fixed gearbox speed ratio ω_l/ω_ds [-] — thesis §A.2 (3rd gear, 5.36) unless the plant set has
    ``driveline.r_GB``."""
    r_wheel: float = 0.31
    """Wheel radius [m] (see :attr:`RoadLoad.r_wheel`)."""
    J_load_side: float = 0.26 * 5.36**2
    """Rig inertia on the load side of the driveshaft, at the wheel coordinate, J_l r_GB² [kg·m²]: the
    part of the vehicle inertia the load motor need not emulate. From the plant set when it has a
    driveline section; else assumed: 0.26 kg·m² (load motor rotor and GB output, as rig-p2) × 5.36²."""
    emulate_vehicle: bool = True
    """Whether the load motor must emulate the road load and vehicle inertia (the rig, §7.3); false when
    the plant itself has the vehicle on its load side (the chassis dyno of §7.4)."""

    def __post_init__(self) -> None:
        for name in ("i_FDR", "r_GB", "r_wheel"):
            if not getattr(self, name) > 0.0:
                raise ParameterError(f"driveline.{name}", getattr(self, name), "must be > 0")
        if self.J_load_side < 0.0:
            raise ParameterError("driveline.J_load_side", self.J_load_side, "must be >= 0")

    @classmethod
    def from_params(cls, params: Any, road: RoadLoad) -> Driveline:
        """Take i_FDR, r_GB and the load-side inertia from the plant set where it defines them."""
        dl = getattr(params, "driveline", None)
        vehicle = getattr(params, "vehicle", None)
        if dl is None:
            return cls(r_wheel=road.r_wheel, emulate_vehicle=vehicle is None)
        i_fdr = float(dl.i_FDR)
        r_gb = float(dl.r_GB)
        J = float(dl.J_l) * r_gb**2
        return cls(i_FDR=i_fdr, r_GB=r_gb, r_wheel=road.r_wheel, J_load_side=J, emulate_vehicle=vehicle is None)

    def vehicle_speed(self, omega_s: ArrayLike) -> ArrayLike:
        """Vehicle speed v = ω_s i_FDR r_wheel [m/s] from the secondary shaft speed."""
        return omega_s * self.i_FDR * self.r_wheel

    def secondary_speed(self, v: ArrayLike) -> ArrayLike:
        """Secondary shaft speed ω_s = v / (i_FDR r_wheel) [rad/s]."""
        return v / (self.i_FDR * self.r_wheel)

    def wheel_to_engine_torque(self, T_wheel: ArrayLike, r_g: ArrayLike) -> ArrayLike:
        """Engine torque that gives wheel torque T_wheel at ratio r_g, ideal transmission [N·m].

        ω_wheel = ω_e r_g i_FDR, so T_e = T_wheel r_g i_FDR.
        """
        return T_wheel * r_g * self.i_FDR

    def engine_to_wheel_torque(self, T_e: ArrayLike, r_g: ArrayLike) -> ArrayLike:
        """Wheel torque T_e / (r_g i_FDR) of an engine torque at ratio r_g [N·m]."""
        return T_e / (r_g * self.i_FDR)

    def load_motor_torque(self, T_wheel: ArrayLike) -> ArrayLike:
        """Load-motor torque for a torque T_wheel at the driveshaft [N·m]: T_S2 = T_wheel / r_GB."""
        return T_wheel / self.r_GB

