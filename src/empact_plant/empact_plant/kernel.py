"""The numba integration kernel of the nonlinear plant (Figure 3.1 / 3.8), one 1 ms step at a time.

Coordinates: the eight rotations of eq. B.9, R = [θ_p, θ_mp, θ_arp, θ_s, θ_ms, θ_ars, θ_d, θ_l], and the
sheave positions x_p, x_s. Scheme per sub-step h (``n_sub`` per step):

1. variator (clamping forces, belt torques, slip; :func:`empact_plant.variator.variator_kernel`);
2. sheaves, quasi-static (massless: their modes on the thrust bearings are at ~3–4 kHz, far above the
   100 Hz of interest): b_s ẋ_p = F_act,p − F_p* (Shafai, eq. 3.26) and 0 = F_s − F_act,s, each thrust
   bearing a spring k_b with the Rayleigh damper β k_b, advanced by one linearly implicit Euler step
   with the belt stiffness EA/L_0 ∇ΔL∇ΔLᵀ as Jacobian (stable for the ~0.1 ms bearing time constant);
3. rotations: M_r v̇ = F(q, v) with the constant epicyclic mass matrix, linearly implicit in the belt
   coupling c_br (eq. B.8) and the LuGre bristle damping (both far too stiff for explicit steps at low
   speed and high clamping force), then q += h v (semi-implicit Euler);
4. LuGre bristles by their exact exponential update (friction.lugre_step);
5. energy bookkeeping (inputs, dissipation, axial work into the belt).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from empact_plant.driveline import road_load_torque, s1_limit, tc_open_torques
from empact_plant.friction import efficiency_level, lugre_step, palmgren_torque, screw_level
from empact_plant.variator import (
    VO_DMU,
    VO_F_P_STATIC,
    VO_F_S,
    VO_NU,
    VO_R_P,
    VO_R_S,
    VO_T_LOSS_P,
    VO_T_LOSS_S,
    VO_T_P_I,
    VO_T_S_I,
    VP_B_CLOSE,
    VP_B_OPEN,
    VP_V_REG,
    variator_kernel,
)

__all__ = [
    "AUX_N",
    "N_LUGRE",
    "PK_N",
    "X_N",
    "plant_step",
]

Arr = npt.NDArray[np.float64]

# Rotational coordinates.
RP, RMP, RARP, RS, RMS, RARS, RD, RL = range(8)
N_R = 8
# State vector X.
X_Q = 0
X_V = 8
X_XP, X_XS, X_XDP, X_XDS = 16, 17, 18, 19
X_Z = 20  # 6 LuGre bristles: worm, primary spindle, secondary spindle, chain, servo p, servo s
N_LUGRE = 6
X_TC_LOCKED, X_TC_OFFSET, X_T = 26, 27, 28
X_E_MP, X_E_MS, X_E_S1, X_E_S2, X_E_DISS, X_E_BELT, X_E_LOAD = 29, 30, 31, 32, 33, 34, 35
X_N = 36
# Inputs U.
U_TMP, U_TMS, U_TS1, U_TS2, U_LOCK = range(5)
U_N = 5
# Scalar parameters PK.
(PK_SZ, PK_Z, PK_S, PK_RW, PK_RRC, PK_KW, PK_CW, PK_KC, PK_CC, PK_KBP, PK_CBP, PK_KBS, PK_CBS,
 PK_KTC, PK_CTC, PK_IFDR, PK_KD, PK_CD, PK_RGB, PK_BP, PK_BS, PK_S2MAX,
 PK_ETA_W, PK_TWC, PK_ETA_S, PK_F1, PK_DM, PK_F0, PK_NUOIL, PK_ETA_C, PK_TCC, PK_TSPC, PK_TSSC,
 PK_SIG2, PK_TAU1, PK_KBT, PK_TANB, PK_A, PK_XP_MIN, PK_XP_MAX, PK_XS_MIN, PK_XS_MAX,
 PK_VEH, PK_MASS, PK_RWHEEL, PK_FROLL, PK_RHO, PK_CDA, PK_ENGINE, PK_TC_CAP, PK_COSB) = range(51)
PK_SIG0 = 51  # six bristle stiffnesses
PK_N = 57
# Auxiliary outputs (last sub-step).
AUX_TW, AUX_TC, AUX_FAP, AUX_FAS, AUX_TTC, AUX_TD, AUX_T1, AUX_T2, AUX_TRL, AUX_KAPPA = range(10)
AUX_FRICTION = 10  # six friction torques
AUX_N = 16


@njit(cache=True)
def _solve(A: Arr, b: Arr, n: int) -> None:
    """Solve A x = b in place (b ← x) by Gaussian elimination with partial pivoting (A is overwritten)."""
    for k in range(n):
        piv = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                piv = i
        if piv != k:
            for j in range(n):
                A[k, j], A[piv, j] = A[piv, j], A[k, j]
            b[k], b[piv] = b[piv], b[k]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] * inv
            if f != 0.0:
                for j in range(k, n):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for k in range(n - 1, -1, -1):
        s = b[k]
        for j in range(k + 1, n):
            s -= A[k, j] * b[j]
        b[k] = s / A[k, k]


@njit(cache=True)
def plant_step(X: Arr, U: Arr, pk: Arr, vp: Arr, M: Arr, s1_w: Arr, s1_t: Arr, tc_r: Arr, tc_a: Arr,
               tc_b: Arr, dt: float, n_sub: int, vo: Arr, aux: Arr) -> bool:
    """Advance the state X by dt with the inputs U held (zero-order hold); see the module docstring.

    Returns False if the state became non-finite (the caller raises).
    """
    h = dt / n_sub
    F = np.zeros(N_R)
    A = np.zeros((N_R, N_R))
    dv = np.zeros(N_R)
    ud = np.zeros(N_LUGRE)
    g = np.zeros(N_LUGRE)
    tf = np.zeros(N_LUGRE)
    sz = pk[PK_SZ]
    z = pk[PK_Z]
    r_w = pk[PK_RW]
    rrc = pk[PK_RRC]
    # ---- 1. variator: ``vo`` holds it at the current state (evaluated at the end of the previous step
    # or by the caller); the sub-steps use its first-order expansion.
    x_p0 = X[X_XP]
    x_s0 = X[X_XS]
    w_p0 = X[X_V + RP]
    w_s0 = X[X_V + RS]
    F_ps0 = vo[VO_F_P_STATIC]
    F_s0 = vo[VO_F_S]
    T_s0 = vo[VO_T_S_I]
    nu0 = vo[VO_NU]
    R_p = vo[VO_R_P]
    R_s = vo[VO_R_S]
    tb2 = 2.0 * pk[PK_TANB]
    phi = math.asin(min(max((R_p - R_s) / pk[PK_A], -1.0), 1.0))
    g_p = (math.pi + 2.0 * phi) / tb2
    g_s = -(math.pi - 2.0 * phi) / tb2
    kbt = pk[PK_KBT] if F_s0 > 0.0 else 0.0
    r_g0 = R_p / R_s
    v_p = abs(R_p * w_p0)
    den = max(v_p, vp[VP_V_REG])
    dnu_ds = -R_s / den
    dnu_dp = R_p * (1.0 - nu0 * (1.0 if v_p >= vp[VP_V_REG] else 0.0)) / den
    dnu_drg = (1.0 - nu0) / r_g0
    drg_dxp = 1.0 / (tb2 * R_s)
    drg_dxs = r_g0 / (tb2 * R_s)
    ud_regime = r_g0 <= 1.0 and vo[VO_T_P_I] * w_p0 >= 0.0
    use_p = (not ud_regime) and F_ps0 < F_s0
    Ft0 = F_ps0 if use_p else F_s0
    kmu = 2.0 * vo[VO_DMU] * max(Ft0, 0.0) * R_s / pk[PK_COSB]
    kmu_imp = max(kmu, 0.0)  # the implicit Jacobian keeps only the stabilizing part
    loss_p = vo[VO_T_LOSS_P]
    loss_s = vo[VO_T_LOSS_S]
    for _ in range(n_sub):
        q = X[X_Q:X_Q + N_R]
        v = X[X_V:X_V + N_R]
        w_p = v[RP]
        w_s = v[RS]
        x_p = X[X_XP]
        x_s = X[X_XS]
        dL = g_p * (x_p - x_p0) + g_s * (x_s - x_s0)
        F_ps = F_ps0 + kbt * g_p * dL
        F_s = F_s0 - kbt * g_s * dL
        # ---- 2. sheaves (quasi-static, linearly implicit)
        b_s = vp[VP_B_CLOSE] if X[X_XDP] > 0.0 else vp[VP_B_OPEN]
        d_bp = sz * q[RARP] - x_p
        d_bs = x_s - sz * (q[RARP] + q[RARS])
        f1 = pk[PK_KBP] * d_bp + pk[PK_CBP] * sz * v[RARP] - F_ps
        f2 = F_s - pk[PK_KBS] * d_bs + pk[PK_CBS] * sz * (v[RARP] + v[RARS])
        a11 = b_s + pk[PK_CBP] + h * (pk[PK_KBP] + kbt * g_p * g_p)
        a12 = h * kbt * g_p * g_s
        a22 = pk[PK_CBS] + h * (pk[PK_KBS] + kbt * g_s * g_s)
        det = a11 * a22 - a12 * a12
        dxp = h * (a22 * f1 - a12 * f2) / det
        dxs = h * (a11 * f2 - a12 * f1) / det
        x_p_new = x_p + dxp
        x_s_new = x_s + dxs
        if x_p_new < pk[PK_XP_MIN]:
            x_p_new = pk[PK_XP_MIN]
        elif x_p_new > pk[PK_XP_MAX]:
            x_p_new = pk[PK_XP_MAX]
        if x_s_new < pk[PK_XS_MIN]:
            x_s_new = pk[PK_XS_MIN]
        elif x_s_new > pk[PK_XS_MAX]:
            x_s_new = pk[PK_XS_MAX]
        xd_p = (x_p_new - x_p) / h
        xd_s = (x_s_new - x_s) / h
        X[X_XP] = x_p_new
        X[X_XS] = x_s_new
        X[X_XDP] = xd_p
        X[X_XDS] = xd_s
        # ---- 3. forces on the rotations
        d_bp = sz * q[RARP] - x_p_new
        d_bs = x_s_new - sz * (q[RARP] + q[RARS])
        dd_bp = sz * v[RARP] - xd_p
        dd_bs = xd_s - sz * (v[RARP] + v[RARS])
        F_ap = pk[PK_KBP] * d_bp + pk[PK_CBP] * dd_bp
        F_as = pk[PK_KBS] * d_bs + pk[PK_CBS] * dd_bs
        dd_w = v[RMP] - r_w * v[RARP]
        T_w = pk[PK_KW] * (q[RMP] - r_w * q[RARP]) + pk[PK_CW] * dd_w
        dd_c = -v[RMS] / rrc - v[RARS]
        T_c = pk[PK_KC] * (-q[RMS] / rrc - q[RARS]) + pk[PK_CC] * dd_c
        # Torque converter.
        lock_cmd = U[U_LOCK] > 0.5
        dw_tc = v[RD] - v[RP]
        if X[X_TC_LOCKED] > 0.5 and not lock_cmd:
            X[X_TC_LOCKED] = 0.0
        if X[X_TC_LOCKED] < 0.5 and lock_cmd and abs(dw_tc) < 1.0:
            X[X_TC_LOCKED] = 1.0
            X[X_TC_OFFSET] = q[RD] - q[RP]
        T_tc_in = 0.0
        T_tc_out = 0.0
        if X[X_TC_LOCKED] > 0.5:
            T_tc_in = pk[PK_KTC] * (q[RD] - q[RP] - X[X_TC_OFFSET]) + pk[PK_CTC] * dw_tc
            T_tc_out = T_tc_in
        else:
            T_imp, T_tur = tc_open_torques(tc_r, tc_a, tc_b, v[RD], v[RP])
            T_tc_in = T_imp
            T_tc_out = T_tur
            if lock_cmd:
                T_cl = pk[PK_TC_CAP] * math.tanh(dw_tc / 1.0)
                T_tc_in += T_cl
                T_tc_out += T_cl
        # Driveshaft.
        i_f = pk[PK_IFDR]
        T_d = pk[PK_KD] * (i_f * q[RS] - q[RL] / pk[PK_RGB]) + pk[PK_CD] * (i_f * w_s - v[RL] / pk[PK_RGB])
        # Motors.
        lim1 = s1_limit(s1_w, s1_t, v[RD])
        lo1 = -0.1 * lim1 if pk[PK_ENGINE] > 0.5 else -lim1
        T1 = min(max(U[U_TS1], lo1), lim1)
        T2 = min(max(U[U_TS2], -pk[PK_S2MAX]), pk[PK_S2MAX])
        T_rl = 0.0
        if pk[PK_VEH] > 0.5:
            T_rl = road_load_torque(v[RL] * pk[PK_RWHEEL], pk[PK_MASS], pk[PK_FROLL], pk[PK_RHO], pk[PK_CDA],
                                    pk[PK_RWHEEL])
        # LuGre friction: relative speeds and levels (eq. 3.41–3.47).
        ud[0] = r_w * v[RARP]
        ud[1] = z * v[RARP]
        ud[2] = z * (v[RARP] + v[RARS])
        ud[3] = v[RARS]
        ud[4] = v[RMP]
        ud[5] = v[RMS]
        # Worm: the mesh load is the ring's load torque sz (F_act,p − F_act,s), seen at the worm (3.47 with
        # T_in = T_load / (η r_w)): forward efficiency η, and it resists back-driving with the same level.
        g[0] = pk[PK_TWC] + abs(sz * (F_ap - F_as)) / r_w * (1.0 - pk[PK_ETA_W]) / pk[PK_ETA_W]
        g[1] = screw_level(F_ap, pk[PK_S], pk[PK_ETA_S]) + palmgren_torque(
            F_ap, pk[PK_DM], pk[PK_F0], pk[PK_F1], pk[PK_NUOIL], ud[1])
        g[2] = screw_level(F_as, pk[PK_S], pk[PK_ETA_S]) + palmgren_torque(
            F_as, pk[PK_DM], pk[PK_F0], pk[PK_F1], pk[PK_NUOIL], ud[2])
        g[3] = efficiency_level(T_c, pk[PK_ETA_C], pk[PK_TCC])
        g[4] = pk[PK_TSPC]
        g[5] = pk[PK_TSSC]
        for i in range(N_LUGRE):
            s0 = pk[PK_SIG0 + i]
            gi = max(g[i], 1e-9)
            zi = X[X_Z + i]
            zdot = ud[i] - s0 * abs(ud[i]) * zi / gi
            tf[i] = s0 * zi + s0 * pk[PK_TAU1] * zdot + pk[PK_SIG2] * ud[i]
        # Variator torques (first-order in clamping force, slip and ratio; eq. 3.24–3.25, B.8).
        r_g = r_g0 + drg_dxp * (x_p_new - x_p0) + drg_dxs * (x_s_new - x_s0)
        dnu = dnu_dp * (w_p - w_p0) + dnu_ds * (w_s - w_s0) + dnu_drg * (r_g - r_g0)
        dF = (F_ps - F_ps0) if use_p else (F_s - F_s0)
        T_si = T_s0 * (1.0 + dF / Ft0) + kmu * dnu if Ft0 > 0.0 else 0.0
        T_pi = r_g * T_si
        # Generalized forces.
        F[RP] = T_tc_out - T_pi - loss_p - pk[PK_BP] * w_p
        F[RMP] = U[U_TMP] - T_w - tf[4]
        F[RARP] = r_w * T_w - sz * F_ap + sz * F_as - r_w * tf[0] - z * tf[1] - z * tf[2]
        F[RS] = T_si - loss_s - pk[PK_BS] * w_s - i_f * T_d
        F[RMS] = U[U_TMS] + T_c / rrc - tf[5]
        F[RARS] = T_c + sz * F_as - z * tf[2] - tf[3]
        F[RD] = T1 - T_tc_in
        F[RL] = T2 + T_d / pk[PK_RGB] - T_rl
        # Linearly implicit velocity update (M + h D) Δv = h F.
        for i in range(N_R):
            for j in range(N_R):
                A[i, j] = M[i, j]
        c1 = pk[PK_TAU1]
        A[RS, RS] += h * kmu_imp * (-dnu_ds)
        A[RS, RP] += h * kmu_imp * (-dnu_dp)
        A[RP, RS] += h * r_g * kmu_imp * dnu_ds
        A[RP, RP] += h * r_g * kmu_imp * dnu_dp
        A[RARP, RARP] += h * (r_w * r_w * (pk[PK_SIG0] * c1 + pk[PK_SIG2])
                              + z * z * (pk[PK_SIG0 + 1] * c1 + pk[PK_SIG2])
                              + z * z * (pk[PK_SIG0 + 2] * c1 + pk[PK_SIG2]))
        cs2 = z * z * (pk[PK_SIG0 + 2] * c1 + pk[PK_SIG2])
        A[RARP, RARS] += h * cs2
        A[RARS, RARP] += h * cs2
        A[RARS, RARS] += h * (cs2 + pk[PK_SIG0 + 3] * c1 + pk[PK_SIG2])
        A[RMP, RMP] += h * (pk[PK_SIG0 + 4] * c1 + pk[PK_SIG2])
        A[RMS, RMS] += h * (pk[PK_SIG0 + 5] * c1 + pk[PK_SIG2])
        for i in range(N_R):
            dv[i] = h * F[i]
        _solve(A, dv, N_R)
        for i in range(N_R):
            X[X_V + i] += dv[i]
            X[X_Q + i] += h * X[X_V + i]
        v = X[X_V:X_V + N_R]
        # ---- 4. LuGre bristles with the new speeds.
        ud[0] = r_w * v[RARP]
        ud[1] = z * v[RARP]
        ud[2] = z * (v[RARP] + v[RARS])
        ud[3] = v[RARS]
        ud[4] = v[RMP]
        ud[5] = v[RMS]
        diss_f = 0.0
        for i in range(N_LUGRE):
            X[X_Z + i] = lugre_step(X[X_Z + i], ud[i], g[i], pk[PK_SIG0 + i], h)
            diss_f += tf[i] * ud[i]
        # ---- 5. energy (W·h per sub-step).
        X[X_E_MP] += h * U[U_TMP] * v[RMP]
        X[X_E_MS] += h * U[U_TMS] * v[RMS]
        X[X_E_S1] += h * T1 * v[RD]
        X[X_E_S2] += h * T2 * v[RL]
        diss = diss_f
        diss += pk[PK_CW] * dd_w * dd_w + pk[PK_CC] * dd_c * dd_c
        diss += pk[PK_CBP] * dd_bp * dd_bp + pk[PK_CBS] * dd_bs * dd_bs + b_s * xd_p * xd_p
        diss += T_pi * v[RP] - T_si * v[RS]
        diss += loss_p * v[RP] + loss_s * v[RS]
        diss += pk[PK_BP] * v[RP] * v[RP] + pk[PK_BS] * v[RS] * v[RS]
        if X[X_TC_LOCKED] > 0.5:
            diss += pk[PK_CTC] * (v[RD] - v[RP]) ** 2
        else:
            diss += T_tc_in * v[RD] - T_tc_out * v[RP]
        dd_d = i_f * v[RS] - v[RL] / pk[PK_RGB]
        diss += pk[PK_CD] * dd_d * dd_d
        X[X_E_DISS] += h * diss
        X[X_E_LOAD] += h * T_rl * v[RL]
        X[X_E_BELT] += h * (F_ps * xd_p - F_s * xd_s)
        X[X_T] += h
        aux[AUX_TW] = T_w
        aux[AUX_TC] = T_c
        aux[AUX_FAP] = F_ap
        aux[AUX_FAS] = F_as
        aux[AUX_TTC] = T_tc_in
        aux[AUX_TD] = T_d
        aux[AUX_T1] = T1
        aux[AUX_T2] = T2
        aux[AUX_TRL] = T_rl
        aux[AUX_KAPPA] = F_ps / F_s if F_s > 0.0 else 0.0
        for i in range(N_LUGRE):
            aux[AUX_FRICTION + i] = tf[i]
    # The variator at the new state (the next step starts from it; ground truth reads it).
    variator_kernel(vp, X[X_XP], X[X_XS], X[X_XDP], X[X_V + RP], X[X_V + RS], vo)
    aux[AUX_KAPPA] = vo[VO_F_P_STATIC] / vo[VO_F_S] if vo[VO_F_S] > 0.0 else 0.0
    return bool(np.all(np.isfinite(X)))
