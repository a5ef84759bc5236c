"""Empact actuation kinematics and compliances, thesis §3.3 (eq. 3.29–3.38, 4.1–4.2, Figure 3.8).

Both the linear model (App. B.4) and the nonlinear plant use the generalized coordinates of
eq. B.9,

    q = [θ_p, θ_mp, θ_arp, x_p, θ_s, θ_ms, θ_ars, x_s, θ_d, θ_l],

all zero in the reference configuration (r_g = 1, stress-free springs). Every body's velocity is a
constant linear combination of q̇ (the epicyclic relations are linear), so the kinetic energy is
½ q̇ᵀ M q̇ with a *constant* mass matrix M, and every spring's elongation is a constant row times q.

Sign conventions (chosen so that the static reconstruction of eq. 4.2 holds exactly):
* primary thrust bearing  δ_bp = s z θ_arp − x_p,           F_act,p = k_bp δ_bp (closes the primary);
* secondary thrust bearing δ_bs = x_s − s z (θ_arp + θ_ars), F_act,s = k_bs δ_bs (closes the secondary);
  eq. 3.37–3.38 give the nut travel x_np, x_ns with the opposite sign of θ_arp to eq. 4.2; we follow
  eq. 4.2 (x_np = −δ_bp, x_ns = δ_bs), which is what the controllers' reconstruction assumes;
* worm spring δ_w = θ_mp − r_w θ_arp (servo side), chain spring δ_c = −θ_ms / (r_r r_c) − θ_ars (ring
  side), TC spring δ_tc = θ_d − θ_p, driveshaft δ_d = i_FDR θ_s − θ_l / r_GB.
* the secondary servo angle θ_ms (and T_ms) count positive in the clamping direction, so that
  T_ms > 0 gives F_s = T_ms r_s > 0 as in §3.5 and B.2; with the literal sign of eq. 4.2 a positive
  T_ms would open the secondary. The chain + planetary reduction therefore reverse the rotation.
With rigid springs (all δ = 0) this gives x_p = s z θ_mp / r_w and x_s = s z (θ_mp/r_w − θ_ms/(r_r r_c)):
eq. 4.2 with that sign of θ_ms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from empact_plant.params import ActuationParams, PlantParams

__all__ = [
    "COORDINATES",
    "I_ARP",
    "I_ARS",
    "I_D",
    "I_L",
    "I_MP",
    "I_MS",
    "I_P",
    "I_S",
    "I_XP",
    "I_XS",
    "N_Q",
    "Body",
    "Spring",
    "bodies",
    "epicyclic_speeds",
    "mass_matrix",
    "positions_from_servos",
    "servos_from_positions",
    "springs",
]

COORDINATES = ("theta_p", "theta_mp", "theta_arp", "x_p", "theta_s", "theta_ms", "theta_ars", "x_s",
               "theta_d", "theta_l")
"""Generalized coordinates of eq. B.9 (rad or m)."""
N_Q = len(COORDINATES)
I_P, I_MP, I_ARP, I_XP, I_S, I_MS, I_ARS, I_XS, I_D, I_L = range(N_Q)

Row = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Body:
    """A rigid body whose velocity is ``row @ q̇``; ``inertia`` in kg·m² (or kg for a translation)."""

    name: str
    inertia: float
    row: Row


@dataclass(frozen=True, slots=True)
class Spring:
    """A linear spring with elongation ``row @ q`` and stiffness ``k`` (N·m/rad or N/m)."""

    name: str
    k: float
    row: Row


def _row(**entries: float) -> Row:
    out = np.zeros(N_Q)
    for name, value in entries.items():
        out[COORDINATES.index(name)] = value
    return out


def epicyclic_speeds(z: float, omega_p: float, omega_arp: float, omega_s: float,
                     omega_ars: float) -> dict[str, float]:
    """Speeds of the epicyclic members [rad/s], eq. 3.29–3.36.

    Keys: ``c_p`` carrier (3.29), ``sr_p`` moveable sun/nut (3.30), ``pl_p``/``pr_p`` left/right
    planets (3.31–3.32), ``c_s`` (3.33), ``sl_s`` moveable sun/nut (3.34), ``pl_s``/``pr_s`` (3.35–3.36).
    """
    return {
        "c_p": omega_p / (z + 1.0),
        "sr_p": omega_p - z * omega_arp,
        "pl_p": -omega_p / (z - 1.0),
        "pr_p": (-omega_p + 2.0 * z * omega_arp) / (z - 1.0),
        "c_s": (omega_s + z * omega_ars) / (z + 1.0),
        "sl_s": z * omega_arp + omega_s + z * omega_ars,
        "pl_s": (-2.0 * z * omega_arp - omega_s - z * omega_ars) / (z - 1.0),
        "pr_s": (-omega_s + z * omega_ars) / (z - 1.0),
    }


def bodies(p: PlantParams) -> list[Body]:
    """Every rigid body of Figure 3.1 / 3.8 with its velocity row (eq. 3.29–3.36)."""
    z = p.actuation.z
    i, d = p.inertia, p.driveline
    zm, zp = z - 1.0, z + 1.0
    return [
        Body("primary shaft, pulley, TC turbine, DNR", d.J_p, _row(theta_p=1.0)),
        Body("primary carrier (3.29)", i.J_c_p, _row(theta_p=1.0 / zp)),
        Body("primary moveable sun + nut (3.30)", i.J_sun_p, _row(theta_p=1.0, theta_arp=-z)),
        Body("primary left planets (3.31)", i.J_pl_p, _row(theta_p=-1.0 / zm)),
        Body("primary right planets (3.32)", i.J_pl_p, _row(theta_p=-1.0 / zm, theta_arp=2.0 * z / zm)),
        Body("primary adjustment ring + worm wheel", i.J_ar_p, _row(theta_arp=1.0)),
        Body("primary servo + worm", p.servo_p.J + i.J_worm, _row(theta_mp=1.0)),
        Body("primary moveable sheave", i.m_p, _row(x_p=1.0)),
        Body("secondary shaft, pulley, FDR", d.J_s, _row(theta_s=1.0)),
        Body("secondary carrier (3.33)", i.J_c_s, _row(theta_s=1.0 / zp, theta_ars=z / zp)),
        Body("secondary moveable sun + nut (3.34)", i.J_sun_s, _row(theta_arp=z, theta_s=1.0, theta_ars=z)),
        Body("secondary left planets (3.35)", i.J_pl_s,
             _row(theta_arp=-2.0 * z / zm, theta_s=-1.0 / zm, theta_ars=-z / zm)),
        Body("secondary right planets (3.36)", i.J_pl_s, _row(theta_s=-1.0 / zm, theta_ars=z / zm)),
        Body("secondary adjustment ring + chain wheel", i.J_ar_s, _row(theta_ars=1.0)),
        Body("secondary servo + reduction input", p.servo_s.J + i.J_red, _row(theta_ms=1.0)),
        Body("secondary moveable sheave", i.m_s, _row(x_s=1.0)),
        Body("drive motor S1 + TC impeller", d.J_d, _row(theta_d=1.0)),
        Body("load side (S2 + GB, or vehicle)", d.J_l, _row(theta_l=1.0)),
    ]


def springs(p: PlantParams) -> list[Spring]:
    """The six linear springs of Figure 3.1 / 3.8 (the belt spring is added by the caller)."""
    a: ActuationParams = p.actuation
    sz = a.s * a.z
    c, d = p.compliance, p.driveline
    return [
        Spring("worm", c.k_w, _row(theta_mp=1.0, theta_arp=-a.r_w)),
        Spring("chain", c.k_c, _row(theta_ms=-1.0 / (a.r_r * a.r_c), theta_ars=-1.0)),
        Spring("TC", d.k_tc, _row(theta_d=1.0, theta_p=-1.0)),
        Spring("driveshaft", d.k_d, _row(theta_s=d.i_FDR, theta_l=-1.0 / d.r_GB)),
        Spring("primary thrust bearing", c.k_bp, _row(theta_arp=sz, x_p=-1.0)),
        Spring("secondary thrust bearing", c.k_bs, _row(x_s=1.0, theta_arp=-sz, theta_ars=-sz)),
    ]


def mass_matrix(p: PlantParams) -> npt.NDArray[np.float64]:
    """Constant mass matrix M = Σ J_b e_bᵀ e_b of eq. B.11 (kinetic energy ½ q̇ᵀ M q̇)."""
    M = np.zeros((N_Q, N_Q))
    for b in bodies(p):
        M += b.inertia * np.outer(b.row, b.row)
    return M


def positions_from_servos(a: ActuationParams, theta_mp: float, theta_ms: float) -> tuple[float, float]:
    """Sheave positions (x_p, x_s) [m] from servo angles with rigid springs, eq. 4.2 (θ_ms sign: module doc)."""
    sz = a.s * a.z
    return theta_mp / a.r_w * sz, (theta_mp / a.r_w - theta_ms / (a.r_r * a.r_c)) * sz


def servos_from_positions(a: ActuationParams, x_p: float, x_s: float) -> tuple[float, float]:
    """Servo angles (θ_mp, θ_ms) [rad] for sheave positions with rigid springs (inverse of eq. 4.2)."""
    sz = a.s * a.z
    theta_mp = x_p / sz * a.r_w
    theta_ms = (x_p - x_s) / sz * a.r_r * a.r_c
    return theta_mp, theta_ms
