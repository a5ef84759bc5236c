"""Sequential-loop-closing analysis of K1, K2, K3 on the linearized rig (§4.3, §5.4.1, §6.1–6.2).

The plant is :func:`empact_plant.linear.linearize` at LOW, MED, OD (0.5, 1, 2) with ω_p held by the
drive motor's speed PI (as on the rig, :func:`empact_control.drive_motor.speed_pi_gains`), discretized
with a zero-order hold at the controllers' 1 kHz, and the controllers are their *implemented*
discrete realizations (prewarped Tustin, :mod:`empact_control.lti`), so stability and margins are
those of the sampled-data loop that the batch runner and the nodes run.

Loops are closed in the order of §4.3: K1 (θ_mp ← T_mp) on the plant alone; K2 (ω_ms ← T_ms) on the
equivalent plant with K1 closed; K3 (ν ← T_ms, with gain g_K3) on the equivalent plant with K1 and K2
closed; K3's command reaches T_ms directly and through K2's reference (``k2_clamping_compliance``, the
clamping-rate path of :class:`empact_control.controllers.VelocityController`), so the slip loop is
L₃ = G_ω22 · g_K3 K3 · (1 + c K2 (z − 1)/(z² T)). Per loop: bandwidth = the highest crossover (|L| = 1),
``first_crossover_hz`` the lowest one, closed-loop bandwidth (first frequency where |S| = 1/√2,
S = 1/(1 + L); for the velocity loop, without integral action, the −3 dB frequency of T = L/(1 + L)), gain
and phase margins, and closed-loop stability (poles of the discrete interconnection inside the unit circle)
of K1 alone, K1 + K2 (K3 off) and K1 + K2 + K3.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import Any

import control as ct
import numpy as np
import numpy.typing as npt

from empact_control.config import SCHEDULE_ROWS, SLIP_TABLE_6_3, ControllerConfig
from empact_control.design import k1_design, k2_design, k3_design
from empact_control.drive_motor import speed_pi_gains
from empact_control.errors import DesignError
from empact_control.lti import DiscreteRealization, discretize
from empact_control.scheduling import GainSchedule
from empact_plant import actuation as act
from empact_plant import geometry
from empact_plant.linear import OperatingPoint, belt_gradient, linearize, sheave_positions
from empact_plant.traction import traction

__all__ = ["RATIOS", "analyse", "figures_of", "loop_figures", "open_loops", "plant_at", "plot_loops",
           "ratio_gain_window", "tune"]

RATIOS = {"LOW": 0.5, "MED": 1.0, "OD": 2.0}
"""The ratios of the analysis (Table B.1 and the §6 experiments)."""

LOOP_TARGETS_HZ: dict[str, tuple[float, float]] = {"ratio": (8.0, 10.0), "velocity": (18.0, 22.0),
                                                   "slip": (8.0, 10.0)}
"""Target crossover bands the figure shades [Hz]: ratio and slip 8–10 Hz (§6.1.1, §6.2), velocity ≈ 20 Hz
(§5.4.1; ±2 Hz drawn)."""

_OUT = ("theta_mp", "omega_ms", "nu")
_IN = ("T_mp", "T_ms")
F_GRID = np.logspace(-1, math.log10(450.0), 600)
"""Frequency grid of the analysis [Hz] (0.1 Hz … just below Nyquist)."""

Array = npt.NDArray[np.float64]
CArray = npt.NDArray[np.complex128]


def slip_reference(r_g: float) -> float:
    """The §6.3 / §6.4.1 slip reference: 1.8 % at 0.5, 0.8 % at 1 and 2, linear in between."""
    return float(np.interp(r_g, SLIP_TABLE_6_3["r_g"], SLIP_TABLE_6_3["nu"]))


def _controller_ss(r: DiscreteRealization) -> tuple[Array, Array, Array, Array]:
    """(A, B, C, D) of the whole discrete controller, integrator state last."""
    n = r.A.shape[0]
    if not r.k_i:
        return r.A, r.B, r.C, np.array([[r.D]])
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = r.A
    A[n, n] = 1.0
    B = np.vstack([r.B, [[r.k_i * r.T_w]]])
    C = np.hstack([r.C, [[1.0]]])
    return A, B, C, np.array([[r.D + r.k_i * r.T_w / 2.0]])


def plant_at(params: Any, r_g: float, *, omega_p: float = 200.0, T_load: float = -50.0,
             nu: float | None = None, dt: float = 1e-3, length_neutral_shift: bool = False) -> ct.StateSpace:
    """Discrete (ZOH, ``dt``) plant [T_mp, T_ms] → [θ_mp, ω_ms, ν] with the drive-speed PI closed
    (``length_neutral_shift``: the thesis' B.4 simplification, :func:`empact_plant.linear.belt_gradient`)."""
    return _plant_cached(params, float(r_g), float(omega_p), float(T_load),
                         slip_reference(r_g) if nu is None else float(nu), float(dt), bool(length_neutral_shift))


@functools.lru_cache(maxsize=64)
def _plant_cached(params: Any, r_g: float, omega_p: float, T_load: float, nu: float, dt: float,
                  length_neutral_shift: bool = False) -> ct.StateSpace:
    g = params.geometry
    x_p, x_s = geometry.positions_from_ratio(g, r_g)
    _, R_s = geometry.radii(g, x_p, x_s)
    T_s = -T_load * params.driveline.r_GB * params.driveline.i_FDR
    F_s = abs(T_s) * math.cos(g.beta) / (2.0 * float(traction(params.traction, nu, r_g)) * float(R_s))
    T_ms = F_s / params.actuation.r_s
    lm = linearize(params, OperatingPoint(r_g=r_g, omega_p=omega_p, T_ms=T_ms, T_load=T_load, nu=nu),
                   length_neutral_shift=length_neutral_shift)
    ss = lm.ss
    A_full = _with_clamping_traction(params, lm, r_g, nu, float(R_s), length_neutral_shift)
    ins = (*_IN, "T_S1")
    outs = (*_OUT, "omega_p")
    i_idx = [ss.inputs.index(n) for n in ins]
    o_idx = [ss.outputs.index(n) for n in outs]
    sysc = ct.ss(A_full, ss.B[:, i_idx], ss.C[o_idx], ss.D[np.ix_(o_idx, i_idx)])
    # The absolute shaft angles are rigid-body modes no output sees (ν depends on speeds only): remove
    # the unobservable/uncontrollable part (slycot tb01pd) so that "stable" means the loops', not a free
    # shaft's, poles.
    sysc = ct.minreal(sysc, tol=1e-9, verbose=False)
    sysd = ct.c2d(sysc, dt, method="zoh")
    k_p, k_i = speed_pi_gains(params, r_g)
    # PI: x[k+1] = x + k_i dt e, T_S1 = x + k_p e, e = −ω_p (perturbation, reference constant)
    pi = ct.ss([[1.0]], [[-k_i * dt]], [[1.0]], [[-k_p]], dt)
    return _close_pi(sysd, pi, ins, outs)


def _with_clamping_traction(params: Any, lm: Any, r_g: float, nu: float, R_s: float,
                            length_neutral_shift: bool = False) -> Array:
    """State matrix with the clamping-force term of the belt torque added (eq. 3.24).

    :func:`empact_plant.linear.linearize` linearizes T_s,i = 2 μ(ν) F R_s / cos β with respect to the
    shaft speeds only (the belt damper c_br of eq. B.8). The slip loop acts through the clamping force,
    so the F-term is added here: T̃_s,i += c_F F̃_s with c_F = 2 μ(ν₀, r_g) R_s / cos β, on θ_s and
    −r_g × on θ_p, where F̃_s is the belt's generalized force on x_s, −k_bt (∂ΔL/∂x_s)(∇ΔL · q̃), of the
    linear belt spring on ΔL (eq. 3.10).
    """
    n = act.N_Q
    x_p, x_s = sheave_positions(params, r_g, lm.F_s, r_g * 0.0, 200.0)
    g_p, g_s = belt_gradient(params, x_p, x_s, length_neutral_shift=length_neutral_shift)
    row = np.zeros(n)
    row[act.I_XP], row[act.I_XS] = g_p, g_s
    c_F = 2.0 * float(traction(params.traction, nu, r_g)) * R_s / math.cos(params.geometry.beta)
    dF = -lm.k_bt * g_s * row  # F̃_s = dF · q̃
    K_tr = np.zeros((n, n))
    K_tr[act.I_S] = -c_F * dF  # generalized force +c_F F̃_s on θ_s  →  −K_tr q̃
    K_tr[act.I_P] = r_g * c_F * dF  # −r_g c_F F̃_s on θ_p
    Minv = np.linalg.inv(lm.M)
    A = np.array(lm.ss.A, dtype=float, copy=True)
    A[n:, :n] -= Minv @ K_tr
    return A


def _close_pi(sysd: ct.StateSpace, pi: ct.StateSpace, inputs: tuple[str, ...],
              outputs: tuple[str, ...]) -> ct.StateSpace:
    """Close the T_S1 ← PI(ω_p) loop and keep inputs [T_mp, T_ms], outputs [θ_mp, ω_ms, ν]."""
    i_s1 = inputs.index("T_S1")
    o_wp = outputs.index("omega_p")
    A, B, C = (np.asarray(m) for m in (sysd.A, sysd.B, sysd.C))
    Ak, Bk, Ck, Dk = (np.asarray(m) for m in (pi.A, pi.B, pi.C, pi.D))
    # u_S1 = Ck xk + Dk y_wp ; y_wp = C[o_wp] x  (D = 0 for the plant)
    m = Ak.shape[0]
    b1 = B[:, [i_s1]]
    Acl = np.block([[A + b1 @ Dk @ C[[o_wp]], b1 @ Ck], [Bk @ C[[o_wp]], Ak]])
    keep_in = [inputs.index(i) for i in _IN]
    keep_out = [outputs.index(o) for o in _OUT]
    Bcl = np.vstack([B[:, keep_in], np.zeros((m, len(keep_in)))])
    Ccl = np.hstack([C[keep_out], np.zeros((len(keep_out), m))])
    Dcl = np.zeros((len(keep_out), len(keep_in)))
    return ct.ss(Acl, Bcl, Ccl, Dcl, sysd.dt)


def _freq(sys: ct.StateSpace, f: Array) -> CArray:
    """Frequency response array (n_out, n_in, n_f) of a discrete system at f [Hz]."""
    A, B, C = (np.asarray(m) for m in (sys.A, sys.B, sys.C))
    z = np.exp(2j * math.pi * f * sys.dt)
    n = A.shape[0]
    out = np.empty((C.shape[0], B.shape[1], f.size), dtype=np.complex128)
    eye = np.eye(n)
    for k, zk in enumerate(z):
        out[:, :, k] = C @ np.linalg.solve(zk * eye - A, B)
    return out


@functools.lru_cache(maxsize=64)
def _plant_freq(G: ct.StateSpace) -> CArray:
    return _freq(G, F_GRID)


def _kd_resp(r: DiscreteRealization, f: Array) -> CArray:
    return np.asarray(r.freqresp(f), dtype=np.complex128)


def _margins(L: CArray, f: Array) -> dict[str, Any]:
    """Crossover, gain and phase margins of an open loop L(f) on the grid (smallest over crossings)."""
    mag = np.abs(L)
    ph = np.unwrap(np.angle(L))
    crossings: list[float] = []  # every 0 dB crossing, ascending (the grid is)
    pm = math.inf
    cross = np.nonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0) | (mag[:-1] < 1.0) & (mag[1:] >= 1.0))[0]
    for i in (int(v) for v in cross):
        a = (0.0 - math.log(mag[i])) / (math.log(mag[i + 1]) - math.log(mag[i]))
        crossings.append(math.exp(math.log(f[i]) + a * (math.log(f[i + 1]) - math.log(f[i]))))
        phase = ph[i] + a * (ph[i + 1] - ph[i])
        pm = min(pm, 180.0 - abs((math.degrees(phase) + 180.0) % 360.0 - 180.0))  # angular distance to −1
    out: dict[str, Any] = {"crossover_hz": crossings[-1] if crossings else math.nan, "phase_margin_deg": pm,
                           "gain_margin_db": math.inf,
                           "first_crossover_hz": crossings[0] if crossings else math.nan, "crossings_hz": crossings}
    # phase crossings of −180° (mod 360): above the crossover |L| < 1 gives the gain (increase) margin;
    # a crossing with |L| > 1 (conditionally stable loop) gives the gain *reduction* margin.
    out["gain_reduction_margin_db"] = math.inf
    wrapped = (np.degrees(ph) + 180.0) % 360.0 - 180.0  # 0 at −180°
    for j in range(f.size - 1):
        i = j
        if wrapped[i] * wrapped[i + 1] < 0.0 and abs(wrapped[i] - wrapped[i + 1]) < 180.0:
            a = wrapped[i] / (wrapped[i] - wrapped[i + 1])
            m = math.exp(math.log(mag[i]) + a * (math.log(mag[i + 1]) - math.log(mag[i])))
            db = -20.0 * math.log10(m)
            if db >= 0.0:
                out["gain_margin_db"] = min(out["gain_margin_db"], db)
            else:
                out["gain_reduction_margin_db"] = min(out["gain_reduction_margin_db"], -db)
    return out


def _bandwidth(L: CArray, f: Array) -> float:
    """First frequency where |S| = |1/(1 + L)| reaches 1/√2 [Hz]."""
    S = np.abs(1.0 / (1.0 + L))
    idx = np.nonzero(1.0 / math.sqrt(2.0) <= S)[0]
    if idx.size == 0:
        return math.nan
    i = int(idx[0])
    if i == 0:
        return float(f[0])
    a = (1.0 / math.sqrt(2.0) - S[i - 1]) / (S[i] - S[i - 1])
    return float(f[i - 1] + a * (f[i] - f[i - 1]))


def _bandwidth_T(L: CArray, f: Array) -> float:
    """Highest frequency where |T| = |L/(1 + L)| is still ≥ 1/√2 [Hz] (loops without integral action)."""
    T = np.abs(L / (1.0 + L))
    idx = np.nonzero(1.0 / math.sqrt(2.0) <= T)[0]
    if idx.size == 0:
        return math.nan
    i = int(idx[-1])
    if i + 1 >= f.size:
        return float(f[-1])
    a = (T[i] - 1.0 / math.sqrt(2.0)) / (T[i] - T[i + 1])
    return float(f[i] + a * (f[i + 1] - f[i]))


def clamping_path(k2: ct.StateSpace, compliance: float, dt: float) -> ct.StateSpace:
    """F(z) = 1 + c K2(z) (z − 1)/(z² T): how K3's command reaches T_ms through K2's reference, for a
    discrete K2 of sample time ``dt``.

    :class:`empact_control.controllers.VelocityController` adds ``k2_clamping_compliance`` times the rate
    of K3's previous answer, c (u₃[k−1] − u₃[k−2]) / T, to ω_ms,ref, so T_ms = u₃ + K2(c Δu₃/T − ω_ms).
    """
    rate = ct.tf([1.0, -1.0], [dt, 0.0, 0.0], dt)
    return ct.ss(1.0 + compliance * ct.series(rate, k2))


def _series_ss(r: DiscreteRealization, pre: ct.StateSpace | None) -> tuple[Array, Array, Array, Array]:
    """(A, B, C, D) of ``pre`` · K(z) (``pre`` after the controller), or of K alone."""
    if pre is None:
        return _controller_ss(r)
    k = ct.series(ct.ss(*_controller_ss(r), pre.dt), pre)
    return tuple(np.atleast_2d(np.asarray(m, dtype=float)) for m in (k.A, k.B, k.C, k.D))  # type: ignore[return-value]


def _closed_loop_stable(G: ct.StateSpace, Ks: list[tuple[int, int, DiscreteRealization, float]],
                        pre: dict[int, ct.StateSpace] | None = None) -> bool:
    """Poles of G with the listed loops (out index, in index, controller, sign·gain) closed, u = −sign K y.

    ``pre`` maps a loop's position in ``Ks`` to a filter after its controller (the K3 → K2 path)."""
    A, B, C = (np.asarray(m) for m in (G.A, G.B, G.C))
    blocks = []
    for n_loop, (o, i, r, s) in enumerate(Ks):
        a, b, c, d = _series_ss(r, (pre or {}).get(n_loop))
        blocks.append((o, i, a, s * b, c, s * d))
    n = A.shape[0]
    nk = sum(b[2].shape[0] for b in blocks)
    Acl = np.zeros((n + nk, n + nk))
    Acl[:n, :n] = A
    off = n
    for o, i, a, b, c, d in blocks:
        k = a.shape[0]
        # error e = r − y_o = −y_o: x_k+ = a x_k − b y_o, u_i = c x_k − d y_o
        Acl[:n, :n] += -B[:, [i]] @ d @ C[[o]]
        Acl[:n, off:off + k] += B[:, [i]] @ c
        Acl[off:off + k, :n] = -b @ C[[o]]
        Acl[off:off + k, off:off + k] = a
        off += k
    rho = float(np.max(np.abs(np.linalg.eigvals(Acl))))
    return rho < 1.0 - 1e-9


def open_loops(params: Any, cfg: ControllerConfig, r_g: float, *, nu: float | None = None,
               omega_p: float = 200.0, T_load: float = -50.0) -> dict[str, Any]:
    """The three open loops at one ratio, closed in the order of §4.3 (see the module docstring):
    ``{"f": F_GRID, "ratio": L₁, "velocity": L₂, "slip": L₃, ...}`` as complex responses on ``f`` [Hz],
    with the operating point, g_K3, the plant and the discrete controllers for the stability checks."""
    nu = slip_reference(r_g) if nu is None else nu
    G = plant_at(params, r_g, omega_p=omega_p, T_load=T_load, nu=nu, dt=cfg.dt)
    f = F_GRID
    P = _plant_freq(G)  # (3, 2, n_f)
    r1 = discretize(k1_design(cfg), cfg.dt, cfg.prewarp_hz)
    r2 = discretize(k2_design(cfg), cfg.dt, cfg.prewarp_hz)
    r3 = discretize(k3_design(cfg), cfg.dt, cfg.prewarp_hz)
    g3 = GainSchedule(cfg)(nu, r_g)
    K = np.zeros((2, 3, f.size), dtype=np.complex128)
    k1, k2, k3 = _kd_resp(r1, f), _kd_resp(r2, f), -g3 * _kd_resp(r3, f)
    z = np.exp(2j * math.pi * f * cfg.dt)
    k3 = k3 * (1.0 + cfg.k2_clamping_compliance * k2 * (z - 1.0) / (z * z * cfg.dt))

    def equivalent(Kpart: CArray, o: int, i: int) -> CArray:
        res = np.empty(f.size, dtype=np.complex128)
        for n in range(f.size):
            Gn = P[:, :, n]
            cl = np.linalg.solve(np.eye(3) + Gn @ Kpart[:, :, n], Gn)
            res[n] = cl[o, i]
        return res

    # Loop 1: K1 on θ_mp ← T_mp, plant alone
    L1 = P[0, 0] * k1
    K[0, 0] = k1
    # Loop 2: K2 on ω_ms ← T_ms, loop 1 closed
    L2 = equivalent(K, 1, 1) * k2
    K[1, 1] = k2
    # Loop 3: K3 on ν ← T_ms, loops 1 and 2 closed
    L3 = equivalent(K, 2, 1) * k3
    return {"f": f, "ratio": L1, "velocity": L2, "slip": L3, "r_g": r_g, "nu": nu, "omega_p": omega_p,
            "T_load": T_load, "g_K3": g3, "plant": G, "controllers": (r1, r2, r3)}


def loop_figures(params: Any, cfg: ControllerConfig, r_g: float, *, nu: float | None = None,
                 omega_p: float = 200.0, T_load: float = -50.0, at_hz: float | None = None) -> dict[str, Any]:
    """Per-loop figures at one ratio (see the module docstring)."""
    loops = open_loops(params, cfg, r_g, nu=nu, omega_p=omega_p, T_load=T_load)
    if at_hz is not None:
        j = int(np.argmin(np.abs(np.log(loops["f"] / at_hz))))
        return {name: {"abs_L_at": float(abs(loops[name][j]))} for name in ("ratio", "velocity", "slip")}
    return figures_of(loops, cfg)


def figures_of(loops: dict[str, Any], cfg: ControllerConfig) -> dict[str, Any]:
    """The figures of :func:`open_loops`' loops (``cfg``: the controller they were built with)."""
    f, L1, L2, L3 = loops["f"], loops["ratio"], loops["velocity"], loops["slip"]
    G, (r1, r2, r3), g3 = loops["plant"], loops["controllers"], loops["g_K3"]
    out: dict[str, Any] = {k: loops[k] for k in ("r_g", "nu", "omega_p", "T_load", "g_K3")}
    clamp = (clamping_path(ct.ss(*_controller_ss(r2), cfg.dt), cfg.k2_clamping_compliance, cfg.dt)
             if cfg.k2_clamping_compliance else None)
    stable1 = _closed_loop_stable(G, [(0, 0, r1, 1.0)])
    stable12 = _closed_loop_stable(G, [(0, 0, r1, 1.0), (1, 1, r2, 1.0)])
    stable123 = _closed_loop_stable(G, [(0, 0, r1, 1.0), (1, 1, r2, 1.0), (2, 1, r3, -g3)],
                                    None if clamp is None else {2: clamp})
    for name, L, stable in (("ratio", L1, stable1), ("velocity", L2, stable12), ("slip", L3, stable123)):
        entry = _margins(L, f)
        # bandwidth: the open-loop 0 dB crossover (the usual motion-control definition); the −3 dB
        # frequencies of S (ratio, slip) or T (velocity, no integral action) are reported beside it.
        entry["bandwidth_hz"] = entry["crossover_hz"]
        entry["closed_loop_bandwidth_hz"] = _bandwidth_T(L, f) if name == "velocity" else _bandwidth(L, f)
        entry["stable"] = stable
        out[name] = entry
    out["stable_K1"] = stable1
    out["stable_K1_K2"] = stable12
    out["stable_all"] = stable123
    return out


def analyse(params: Any, cfg: ControllerConfig, **kw: Any) -> dict[str, Any]:
    """:func:`loop_figures` at LOW, MED and OD."""
    return {name: loop_figures(params, cfg, r, **kw) for name, r in RATIOS.items()}


def _loop_gain_at(params: Any, cfg: ControllerConfig, loop: str, r_g: float, nu: float, f_hz: float) -> float:
    """|L| of ``loop`` at ``f_hz`` (other loops closed in the sequential order) with the gains of ``cfg``."""
    figs = loop_figures(params, cfg, r_g, nu=nu, at_hz=f_hz)
    return float(figs[loop]["abs_L_at"])


def _best_slip_gain(params: Any, c: ControllerConfig, r_g: float, nu: float, target_hz: float,
                    min_pm_deg: float, min_gm_db: float = 6.0) -> float:
    """Largest K3 gain factor with a stable loop, PM ≥ ``min_pm_deg`` and GM ≥ ``min_gm_db`` at every
    crossing, and its first (slip-loop) crossover ≤ ``target_hz``; a further crossing at a drive-line
    resonance is allowed when it keeps those margins. A 41-point logarithmic grid over 1e-2…1e3, then
    eight bisections (in log) between the largest admissible point and the next one up (to ≈ 0.1 %)."""

    def admissible(factor: float) -> bool:
        cc = dataclasses.replace(c, k3_gain=c.k3_gain * factor)
        s = loop_figures(params, cc, r_g, nu=nu)["slip"]
        return bool(s["stable"] and s["phase_margin_deg"] >= min_pm_deg and s["gain_margin_db"] >= min_gm_db
                    and math.isfinite(s["first_crossover_hz"]) and s["first_crossover_hz"] <= target_hz)

    grid = np.geomspace(1e-2, 1e3, 41)
    ok = [i for i, factor in enumerate(grid) if admissible(float(factor))]
    if not ok:
        return math.nan
    lo = math.log(float(grid[ok[-1]]))
    if ok[-1] + 1 == grid.size:
        return math.exp(lo)
    hi = math.log(float(grid[ok[-1] + 1]))
    for _ in range(8):
        mid = 0.5 * (lo + hi)
        if admissible(math.exp(mid)):
            lo = mid
        else:
            hi = mid
    return math.exp(lo)


def ratio_gain_window(params: Any, cfg: ControllerConfig,
                      band_hz: tuple[float, float] = LOOP_TARGETS_HZ["ratio"]) -> tuple[float, float]:
    """(lowest, highest) factor on ``cfg.k1_gain`` that puts K1's highest crossover within ``band_hz`` at
    LOW, MED and OD at once; lowest > highest when no single gain does.

    A factor g puts the highest crossover at or above f_lo when g max_{f ≥ f_lo} |L₁| ≥ 1, and at or below
    f_hi when g max_{f > f_hi} |L₁| ≤ 1 (|L₁| log-log interpolated at the band edges)."""
    f_lo, f_hi = (float(f) for f in band_hz)
    if not float(F_GRID[0]) <= f_lo < f_hi < float(F_GRID[-1]):
        raise DesignError(f"ratio band {f_lo:g}–{f_hi:g} Hz: must lie within {F_GRID[0]:g}–{F_GRID[-1]:.0f} Hz "
                          "with low < high")
    lows, highs = [], []
    for name, r_g in RATIOS.items():
        mag = np.abs(open_loops(params, cfg, r_g)["ratio"])
        if not (np.all(np.isfinite(mag)) and float(mag.min()) > 0.0):
            raise DesignError(f"ratio loop at {name} (r_g {r_g:g}): |L1| not finite and positive on the grid")
        peak = [max(math.exp(float(np.interp(math.log(f0), np.log(F_GRID), np.log(mag)))),
                    float(np.max(mag[f0 < F_GRID]))) for f0 in (f_lo, f_hi)]
        lows.append(1.0 / peak[0])
        highs.append(1.0 / peak[1])
    return max(lows), min(highs)


def tune(params: Any, cfg: ControllerConfig, *, ratio_band_hz: tuple[float, float] = LOOP_TARGETS_HZ["ratio"],
         velocity_hz: float = 20.0, slip_hz: float = 9.5, min_pm_deg: float = 30.0,
         on_k1_window: Callable[[float, float], None] | None = None) -> ControllerConfig:
    """Gains loop by loop in the sequential order (§4.3, §5.4.1, §6.1.1) and the g_K3 schedule (§6.2).

    K1 (on the plant): the geometric centre of :func:`ratio_gain_window`, the gains that put its highest
    crossover within ``ratio_band_hz`` (8–10 Hz, §6.1.1) at LOW, MED and OD at once; the thesis does not
    schedule K1. Where that window is empty the centre splits the miss evenly between its two ends;
    ``on_k1_window`` is called with the window's gains [N·m/rad] (the CLI reports them). An exported K1
    (``k1_model``) ignores ``k1_gain``, so it is left alone. K2: scaled by
    1 / |L(``velocity_hz``)| at MED (the equivalent plant with K1 closed). K3 (on the equivalent plant with
    K1 and K2 closed) and every entry of the schedule: the largest gain whose loop is stable with a phase
    margin ≥ ``min_pm_deg``, a gain margin ≥ 6 dB and a crossover ≤ ``slip_hz`` (:func:`_best_slip_gain`,
    which resolves it to ≈ 0.1 %), so the thesis' fixed K3 structure is kept
    and the margin, not the bandwidth, gives way where the plant does not allow both. The nominal point
    is MED at the slip reference 0.8 % (the §6 design point r_g = 1, ν = 1 % lies beyond this plant's
    MED traction peak, where the slip plant is open-loop unstable).
    """
    n = len(cfg.schedule_slip)
    ones: dict[str, Any] = dict.fromkeys(SCHEDULE_ROWS, (1.0,) * n)
    c = dataclasses.replace(cfg, **ones)
    r_med, nu_nom = RATIOS["MED"], slip_reference(RATIOS["MED"])
    if not c.k1_model:
        lo, hi = ratio_gain_window(params, c, ratio_band_hz)
        if on_k1_window is not None:
            on_k1_window(c.k1_gain * lo, c.k1_gain * hi)
        c = dataclasses.replace(c, k1_gain=c.k1_gain * math.sqrt(lo * hi))
    c = dataclasses.replace(c, k2_gain=c.k2_gain / _loop_gain_at(params, c, "velocity", r_med, nu_nom,
                                                                 velocity_hz))
    g = _best_slip_gain(params, c, r_med, nu_nom, slip_hz, min_pm_deg)
    if not math.isfinite(g):
        raise DesignError(f"no stable K3 gain with PM >= {min_pm_deg} deg at MED, nu = {nu_nom}")
    c = dataclasses.replace(c, k3_gain=c.k3_gain * g)
    rows = []
    for r_g in cfg.schedule_ratios:
        row = [_best_slip_gain(params, c, r_g, nu, slip_hz, min_pm_deg) for nu in cfg.schedule_slip]
        finite = [v for v in row if math.isfinite(v)]
        if not finite:
            raise DesignError(f"no stable K3 gain anywhere on the schedule row r_g = {r_g}")
        # beyond the traction peak no gain meets the margin: hold the nearest feasible entry
        for i, v in enumerate(row):
            if not math.isfinite(v):
                j = min((k for k, w in enumerate(row) if math.isfinite(w)), key=lambda k: abs(k - i))
                row[i] = row[j]
        rows.append(tuple(round(v, 4) for v in row))
    tuned: dict[str, Any] = dict(zip(SCHEDULE_ROWS, rows, strict=True))
    return dataclasses.replace(c, **tuned)


def plot_loops(loops: dict[str, dict[str, Any]], figures: dict[str, dict[str, Any]], path: Any) -> Any:
    """Bode plot of the three open loops (columns) at each analysed ratio (lines): |L| and ∠L, the 0 dB and
    −180° lines, every 0 dB crossing marked, the target crossover band shaded; the legend carries each
    loop's highest crossover and smallest margins (``figures``: :func:`figures_of` those loops). Writes ``path``
    (format from its suffix) and returns it."""
    import matplotlib  # noqa: PLC0415 — matplotlib is optional: only the figure needs it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415 — matplotlib is optional: only the figure needs it

    fig, axes = plt.subplots(2, 3, figsize=(15, 7.5), sharex=True)
    for col, loop in enumerate(("ratio", "velocity", "slip")):
        am, ph = axes[0, col], axes[1, col]
        lo, hi = LOOP_TARGETS_HZ[loop]
        for ax in (am, ph):
            ax.axvspan(lo, hi, color="0.9", zorder=0)
        am.axhline(0.0, color="k", lw=0.8)
        ph.axhline(-180.0, color="k", lw=0.8)
        for name, lp in loops.items():
            f, L = lp["f"], lp[loop]
            fig_l = figures[name][loop]
            mag = 20.0 * np.log10(np.abs(L) + 1e-300)
            phase = np.degrees(np.unwrap(np.angle(L)))
            phase -= 360.0 * round(phase[0] / 360.0)  # start within ±180°
            gm = fig_l["gain_margin_db"]
            label = (f"{name}: {fig_l['crossover_hz']:.1f} Hz, PM {fig_l['phase_margin_deg']:.0f}°, "
                     f"GM {'∞' if not math.isfinite(gm) else f'{gm:.1f}'} dB")
            (line,) = am.semilogx(f, mag, label=label)
            ph.semilogx(f, phase, color=line.get_color())
            am.plot(fig_l["crossings_hz"], [0.0] * len(fig_l["crossings_hz"]), "o", color=line.get_color(), ms=4)
        am.set(title=f"{loop} loop L = " + {"ratio": "K1·P11", "velocity": "K2·G (K1 closed)",
                                            "slip": "g_K3·K3·G (K1, K2 closed)"}[loop], ylabel="|L| [dB]",
               ylim=(-60.0, 60.0))
        am.legend(fontsize=8, loc="lower left")
        am.grid(True, which="both", alpha=0.3)
        ph.set(xlabel="frequency [Hz]", ylabel="∠L [°]", xlim=(F_GRID[0], F_GRID[-1]))
        ph.grid(True, which="both", alpha=0.3)
    fig.suptitle("Open loops closed in the order of §4.3 (shaded: target crossover band)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
