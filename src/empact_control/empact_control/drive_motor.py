"""The rig's drive motor S1 (thesis §6.3, §A.2): the driveline inertia it drives and its speed PI.

Shared by the rig-script source (:mod:`empact_ws.scenario.rig_script`), the loop analysis (:mod:`empact_control.loops`)
and the rig identification (:mod:`empact_control.ident.rig`).
"""

from __future__ import annotations

import math

from empact_plant.params import PlantParams

__all__ = ["driveline_inertia", "speed_pi_gains"]


def driveline_inertia(params: PlantParams, r_g: float) -> float:
    """Driveline inertia seen at the primary shaft J_eq [kg·m²], rigid: J_d + J_p + r_g² (J_s + J_l i²).

    ω_s ≈ r_g ω_p and ω_l = r_GB i_FDR ω_s (the plant's driveline, Figure 3.1).
    """
    d = params.driveline
    i = d.i_FDR * d.r_GB
    return float(d.J_d + d.J_p + r_g * r_g * (d.J_s + d.J_l * i * i))


def speed_pi_gains(params: PlantParams, r_g: float, bandwidth_hz: float = 1.0,
                   J_eq: float | None = None) -> tuple[float, float]:
    """(k_p [N·m·s/rad], k_i [N·m/rad]) of the drive-motor speed PI: crossover ≈ ``bandwidth_hz`` on
    1/(J_eq s), integrator zero a factor 4 below (assumed; §6.3 only states ≈ 1 Hz bandwidth)."""
    w = 2.0 * math.pi * bandwidth_hz
    k_p = w * (driveline_inertia(params, r_g) if J_eq is None else J_eq)
    return k_p, k_p * w / 4.0
