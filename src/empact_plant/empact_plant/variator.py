"""The variator in one call: clamping forces, belt torques, slip and the Shafai model (thesis §3.2).

How the plant uses this
-----------------------
Pack the parameters once, then call the numba kernel from the (njit) plant step::

    vp = pack_variator_params(params.geometry, params.belt, params.traction)   # float64[VP_N]
    out = np.empty(VO_N)                                                         # float64[VO_N]
    variator_kernel(vp, x_p, x_s, xd_p, omega_p, omega_s, out)                  # writes out[VO_*]

Arguments (SI): x_p, x_s sheave positions [m] (x_p > 0 closes the primary, x_s > 0 opens the
secondary, Figure 2.5), xd_p = ẋ_p [m/s], omega_p, omega_s shaft speeds [rad/s]. Outputs (indices):

* ``VO_F_P``      force of the belt on the primary moving sheave [N], pushing it open (−x_p):
                  F_p = F_p* + b_s ẋ_p (static clamping force + Shafai, eq. 3.22 and 3.26)
* ``VO_F_P_STATIC`` F_p* [N] (eq. 3.22);  ``VO_F_S`` F_s [N], pushing the secondary sheave open (+x_s)
* ``VO_T_P_I``    T_p,i [N·m]: torque the primary transmits into the belt; enters the primary shaft
                  as J_p ω̇_p = T_p − T_p,i − T_loss,p  (eq. 3.25)
* ``VO_T_S_I``    T_s,i [N·m]: belt torque driving the secondary; J_s ω̇_s = T_s,i − T_loss,s − T_out (3.24)
* ``VO_T_LOSS_P``, ``VO_T_LOSS_S`` shaft drag torques [N·m], signed to oppose ω (traction.loss_torque)
* ``VO_NU`` slip ν [-] (eq. 3.6, regularized below traction.v_reg), ``VO_MU`` μ(ν, r_g), ``VO_DMU`` μ'(ν)
* ``VO_REGIME`` 0 UD, 1 UR, 2 OD, 3 OR;  ``VO_FLAGS`` clamping.FLAG_* bits
* ``VO_S0``, ``VO_S1``, ``VO_Q0``, ``VO_PHI1``, ``VO_PHI2`` belt internals; ``VO_R_G``, ``VO_R_P``, ``VO_R_S``
* ``VO_P_SHAFAI`` dissipated Shafai power b_s ẋ_p² [W] (eq. 3.28, first term)

The belt torque and the clamping forces depend on each other (eq. 3.19 and 3.24); the kernel solves
that algebraic loop at every call (Illinois regula falsi on T_p,i, ≤ 8 clamping evaluations).
:func:`variator_state` is the same computation in plain Python on the exact clamping solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numba import njit
from scipy import optimize

from empact_plant.clamping import (
    CL_F_P,
    CL_F_S,
    CL_FLAGS,
    CL_N,
    CL_PHI1,
    CL_PHI2,
    CL_Q0,
    CL_S0,
    CL_S1,
    CP_N,
    BeltParams,
    Regime,
    clamping_exact,
    clamping_kernel,
    pack_clamping_params,
    positions_for,
)
from empact_plant.geometry import GeometryParams, radii, span_angle
from empact_plant.traction import TractionParams, loss_torque, traction, traction_slope

__all__ = [
    "VO_DMU",
    "VO_FLAGS",
    "VO_F_P",
    "VO_F_P_STATIC",
    "VO_F_S",
    "VO_MU",
    "VO_N",
    "VO_NU",
    "VO_PHI1",
    "VO_PHI2",
    "VO_P_SHAFAI",
    "VO_Q0",
    "VO_REGIME",
    "VO_R_G",
    "VO_R_P",
    "VO_R_S",
    "VO_S0",
    "VO_S1",
    "VO_T_LOSS_P",
    "VO_T_LOSS_S",
    "VO_T_P_I",
    "VO_T_S_I",
    "VP_N",
    "VariatorState",
    "inverse_response_offset",
    "pack_variator_params",
    "shafai_damping",
    "shafai_power",
    "thrust_ratio",
    "variator_kernel",
    "variator_state",
    "variator_state_fast",
]

# Parameter vector: [clamping (CP_N) | nodes(3) mu_max(3) nu_peak(3) shape(3) c_F T_0 c_w v_reg | b_s+ b_s-]
VP_NODES = CP_N
VP_MU_MAX = CP_N + 3
VP_NU_PK = CP_N + 6
VP_SHAPE = CP_N + 9
VP_C_F = CP_N + 12
VP_T_0 = CP_N + 13
VP_C_W = CP_N + 14
VP_V_REG = CP_N + 15
VP_B_CLOSE = CP_N + 16
VP_B_OPEN = CP_N + 17
VP_N = CP_N + 18
"""Length of the parameter vector made by :func:`pack_variator_params`."""

(VO_F_P, VO_F_P_STATIC, VO_F_S, VO_T_P_I, VO_T_S_I, VO_T_LOSS_P, VO_T_LOSS_S, VO_NU, VO_MU, VO_DMU,
 VO_REGIME, VO_FLAGS, VO_S0, VO_S1, VO_Q0, VO_PHI1, VO_PHI2, VO_R_G, VO_R_P, VO_R_S,
 VO_P_SHAFAI) = range(21)
VO_N = 21
"""Length of the output vector written by :func:`variator_kernel`."""

_SIGN_SMOOTH = 0.1
"""Speed [rad/s] over which the drag-torque sign is smoothed (tanh), as in traction.loss_torque."""


def pack_variator_params(g: GeometryParams, belt: BeltParams, tp: TractionParams) -> npt.NDArray[np.float64]:
    """Parameter vector of :func:`variator_kernel` (layout VP_*)."""
    return np.concatenate([
        pack_clamping_params(g, belt),
        np.asarray(tp.r_g_nodes), np.asarray(tp.mu_max), np.asarray(tp.nu_peak), np.asarray(tp.shape),
        np.array([tp.c_F, tp.T_0, tp.c_w, tp.v_reg, belt.b_s_close, belt.b_s_open]),
    ]).astype(np.float64)


def shafai_damping(belt: BeltParams, xd_p: float) -> float:
    """Shafai damping b_s [N·s/m]: b_s_close for ẋ_p > 0, b_s_open for ẋ_p < 0 (eq. 3.26)."""
    return belt.b_s_close if xd_p > 0.0 else belt.b_s_open


def shafai_power(belt: BeltParams, xd_p: float, kappa: float, f_xp: float, F_s: float) -> float:
    """Shifting power P_Shafai = b_s ẋ_p² + (κ − f(x_p)) F_s ẋ_p [W] (eq. 3.28)."""
    return shafai_damping(belt, xd_p) * xd_p * xd_p + (kappa - f_xp) * F_s * xd_p


def inverse_response_offset(g: GeometryParams, x_p: float, x_s: float) -> float:
    """Δ_x = x_p − x_s = 2a sin φ tan β [m] at the current radii (eq. B.7, App. B.3)."""
    R_p, R_s = radii(g, x_p, x_s)
    return float(2.0 * g.a * np.sin(span_angle(g, R_p, R_s)) * g.tan_beta)


# ----------------------------------------------------------------------------------------------
# numba kernel
# ----------------------------------------------------------------------------------------------

@njit(cache=True)
def _curve(vp: npt.NDArray[np.float64], r_g: float) -> tuple[float, float, float]:
    nodes = vp[VP_NODES:VP_NODES + 3]
    mu_max = np.interp(r_g, nodes, vp[VP_MU_MAX:VP_MU_MAX + 3])
    nu_pk = np.interp(r_g, nodes, vp[VP_NU_PK:VP_NU_PK + 3])
    C = np.interp(r_g, nodes, vp[VP_SHAPE:VP_SHAPE + 3])
    return mu_max, math.tan(math.pi / (2.0 * C)) / nu_pk, C


@njit(cache=True)
def _transmitted(cl: npt.NDArray[np.float64], ud: bool) -> float:
    """Clamping force that carries the torque: F_s in UD, min(F_p, F_s) otherwise (§3.2.3)."""
    if ud:
        return cl[CL_F_S]
    return min(cl[CL_F_P], cl[CL_F_S])


@njit(cache=True)
def variator_kernel(vp: npt.NDArray[np.float64], x_p: float, x_s: float, xd_p: float, omega_p: float,
                    omega_s: float, out: npt.NDArray[np.float64]) -> None:
    """Everything the plant needs from the variator in one call; see the module docstring."""
    tb2 = 2.0 * math.tan(vp[0])
    R0 = (vp[2] - 2.0 * vp[1]) / (2.0 * math.pi)
    R_p = max(x_p / tb2 + R0, 1e-4)
    R_s = max(-x_s / tb2 + R0, 1e-4)
    r_g = R_p / R_s
    v_p = R_p * omega_p
    v_s = R_s * omega_s
    nu = (v_p - v_s) / max(abs(v_p), vp[VP_V_REG])
    mu_max, B, C = _curve(vp, r_g)
    ang = C * math.atan(B * nu)
    mu = mu_max * math.sin(ang)
    dmu = mu_max * C * B * math.cos(ang) / (1.0 + (B * nu) * (B * nu))
    m = 2.0 * mu * R_p / math.cos(vp[0])  # T_p,i = m F (eq. 3.24–3.25)
    cl = np.empty(CL_N)
    # Algebraic loop T = m F(T): Illinois regula falsi on h(T) = T − m F(T), bracket [0, m F(0)].
    clamping_kernel(vp, x_p, x_s, 0.0, omega_p, cl)
    ud = r_g <= 1.0 and mu * omega_p >= 0.0
    T_a = 0.0
    h_a = -m * _transmitted(cl, ud)
    T_b = -h_a
    T = T_b
    if T_b != 0.0:
        clamping_kernel(vp, x_p, x_s, T_b, omega_p, cl)
        h_b = T_b - m * _transmitted(cl, ud)
        side = 0
        for _ in range(8):
            if abs(h_b) <= 1e-9 * abs(T_b) + 1e-9:
                break
            if h_a == h_b:
                break
            T = T_b - h_b * (T_b - T_a) / (h_b - h_a)
            clamping_kernel(vp, x_p, x_s, T, omega_p, cl)
            h = T - m * _transmitted(cl, ud)
            if h * h_b < 0.0:
                T_a, h_a = T_b, h_b
                side = 0
            else:
                if side == 1:
                    h_a *= 0.5
                side = 1
            T_b, h_b = T, h
        T = T_b
    F_p = cl[CL_F_P]
    F_s = cl[CL_F_S]
    b_s = vp[VP_B_CLOSE] if xd_p > 0.0 else vp[VP_B_OPEN]
    out[VO_F_P_STATIC] = F_p
    out[VO_F_P] = F_p + b_s * xd_p
    out[VO_F_S] = F_s
    out[VO_T_P_I] = T
    out[VO_T_S_I] = T / r_g
    out[VO_T_LOSS_P] = math.tanh(omega_p / _SIGN_SMOOTH) * (vp[VP_T_0] + vp[VP_C_F] * F_p) + vp[VP_C_W] * omega_p
    out[VO_T_LOSS_S] = math.tanh(omega_s / _SIGN_SMOOTH) * (vp[VP_T_0] + vp[VP_C_F] * F_s) + vp[VP_C_W] * omega_s
    out[VO_NU] = nu
    out[VO_MU] = mu
    out[VO_DMU] = dmu
    out[VO_REGIME] = (0.0 if T * omega_p >= 0.0 else 1.0) if r_g <= 1.0 else (2.0 if T * omega_p >= 0.0 else 3.0)
    out[VO_FLAGS] = cl[CL_FLAGS]
    out[VO_S0] = cl[CL_S0]
    out[VO_S1] = cl[CL_S1]
    out[VO_Q0] = cl[CL_Q0]
    out[VO_PHI1] = cl[CL_PHI1]
    out[VO_PHI2] = cl[CL_PHI2]
    out[VO_R_G] = r_g
    out[VO_R_P] = R_p
    out[VO_R_S] = R_s
    out[VO_P_SHAFAI] = b_s * xd_p * xd_p


# ----------------------------------------------------------------------------------------------
# Plain-Python reference
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class VariatorState:
    """What the variator exerts at one instant (plain-Python result of :func:`variator_state`)."""

    F_p: float
    """Belt force on the primary sheave F_p = F_p* + b_s ẋ_p [N] (eq. 3.26)."""
    F_p_static: float
    """Static primary clamping force F_p* [N] (eq. 3.22)."""
    F_s: float
    """Secondary clamping force F_s [N] (eq. 3.23)."""
    T_p_i: float
    """Belt torque on the primary T_p,i [N·m] (eq. 3.25)."""
    T_s_i: float
    """Belt torque on the secondary T_s,i [N·m] (eq. 3.24)."""
    T_loss_p: float
    """Primary shaft drag torque [N·m]."""
    T_loss_s: float
    """Secondary shaft drag torque [N·m]."""
    nu: float
    """Slip ν [-] (eq. 3.6)."""
    mu: float
    """Traction coefficient μ(ν, r_g) [-]."""
    dmu: float
    """Traction slope μ'(ν, r_g) [-] (eq. B.8)."""
    r_g: float
    """Geometric ratio r_g [-] (eq. 3.2)."""
    regime: Regime
    flags: int
    P_shafai: float
    """Shafai dissipation b_s ẋ_p² [W]."""


def variator_state(g: GeometryParams, belt: BeltParams, tp: TractionParams, x_p: float, x_s: float,
                   xd_p: float, omega_p: float, omega_s: float) -> VariatorState:
    """Readable reference of :func:`variator_kernel` on the exact clamping solver (brentq, quad)."""
    R_p, R_s = (float(r) for r in radii(g, x_p, x_s))
    r_g = R_p / R_s
    v_p, v_s = R_p * omega_p, R_s * omega_s
    nu = (v_p - v_s) / max(abs(v_p), tp.v_reg)  # eq. 3.6, regularized at standstill (App. B.2)
    mu = float(traction(tp, nu, r_g))
    m = 2.0 * mu * R_p / math.cos(g.beta)  # eq. 3.24–3.25
    ud = r_g <= 1.0 and mu * omega_p >= 0.0

    def carried(T: float) -> float:
        res = clamping_exact(g, belt, x_p, x_s, T, omega_p)
        return res.F_s if ud else min(res.F_p, res.F_s)

    T_max = m * carried(0.0)
    if T_max == 0.0:
        T = 0.0
    else:
        T = float(optimize.brentq(lambda T: T - m * carried(T), min(0.0, T_max), max(0.0, T_max),
                                  xtol=1e-10, rtol=1e-12))
    res = clamping_exact(g, belt, x_p, x_s, T, omega_p)
    b_s = shafai_damping(belt, xd_p)
    return VariatorState(
        F_p=res.F_p + b_s * xd_p, F_p_static=res.F_p, F_s=res.F_s, T_p_i=T, T_s_i=T / r_g,
        T_loss_p=float(loss_torque(tp, res.F_p, omega_p)), T_loss_s=float(loss_torque(tp, res.F_s, omega_s)),
        nu=nu, mu=mu, dmu=float(traction_slope(tp, nu, r_g)), r_g=r_g, regime=res.regime, flags=res.flags,
        P_shafai=b_s * xd_p * xd_p)


def variator_state_fast(g: GeometryParams, belt: BeltParams, tp: TractionParams, x_p: float, x_s: float,
                        xd_p: float, omega_p: float, omega_s: float) -> VariatorState:
    """:func:`variator_kernel` wrapped into a :class:`VariatorState`."""
    out = np.empty(VO_N)
    variator_kernel(pack_variator_params(g, belt, tp), float(x_p), float(x_s), float(xd_p),
                    float(omega_p), float(omega_s), out)
    return VariatorState(
        F_p=float(out[VO_F_P]), F_p_static=float(out[VO_F_P_STATIC]), F_s=float(out[VO_F_S]),
        T_p_i=float(out[VO_T_P_I]), T_s_i=float(out[VO_T_S_I]), T_loss_p=float(out[VO_T_LOSS_P]),
        T_loss_s=float(out[VO_T_LOSS_S]), nu=float(out[VO_NU]), mu=float(out[VO_MU]), dmu=float(out[VO_DMU]),
        r_g=float(out[VO_R_G]),
        regime=Regime(int(out[VO_REGIME])), flags=int(out[VO_FLAGS]), P_shafai=float(out[VO_P_SHAFAI]))


def thrust_ratio(g: GeometryParams, belt: BeltParams, r_g: float, F_s: float, T_p_i: float,
                 omega_p: float) -> float:
    """Stationary thrust ratio κ = F_p* / F_s [-] at ratio r_g, clamping force F_s and torque (eq. B.1).

    Finds the belt elongation that gives F_s at r_g (brentq on the fast clamping kernel).
    """
    x_p, x_s = positions_for(g, belt, r_g, F_s, T_p_i, omega_p)
    out = np.empty(CL_N)
    clamping_kernel(pack_clamping_params(g, belt), x_p, x_s, T_p_i, omega_p, out)
    return float(out[CL_F_P] / out[CL_F_S])
