"""Pushbelt clamping-force model, thesis §3.2.2 (eq. 3.11–3.23), in all four regimes UD, UR, OD, OR.

The bands are a closed string with Coulomb friction μ1 to the blocks, the blocks a 1-D continuum with
Coulomb friction μ2 to the sheaves (Vroemen [111], Kobayashi [54]). Along a wrapped arc, with the
radial load per unit angle P = S − F_B − Q − F_C (the integrand of eq. 3.22–3.23):

* bands sliding over the blocks:          dS/dθ = ∓ μ1 (S − F_B)                (gives eq. 3.13–3.16)
* blocks sliding over the sheaves:        d(S − Q)/dθ = ∓ (μ2 / sin β) P      (gives eq. 3.17–3.18)
* clamping force per unit angle:          dF = P / (2 tan β)                    (eq. 3.22–3.23)

Regimes and the symmetry used to derive UR, OD, OR from the thesis' UD
-----------------------------------------------------------------------
The thesis writes UD (r_g ≤ 1, T_p ω_p ≥ 0) only. Its structure has two independent roles:

1. *Driving / driven pulley* (D/R letter). The compression Q is built up from 0 to Q_0 over the active
   arc φ1 of the DRIVING pulley, ending where the belt leaves into the dense (pushing) strand; it is
   reduced from Q_0 to 0 over the active arc φ2 of the DRIVEN pulley, ending where the belt leaves
   into the slack strand. The torque balance (3.19) holds at the driving pulley,
   T_d = Q_0 R_d + (S_1 − S_0)(R_d + ΔR).
2. *Smaller / larger wrap* (U/O letter). The bands slide over the whole SMALLER wrap φ_A = min(φ_p, φ_s)
   and over an equally long arc of the larger wrap (eq. 3.13–3.15); the rest of the larger wrap is an
   idle tension arc at S = S_0, adjacent to the dense strand. S_1 = (S_0 − F_B) e^{μ1 φ_A} + F_B (3.16).

UD: driving = primary = smaller.   OD: driving = primary = larger (the secondary is the smaller).
UR: driving = secondary = larger.  OR: driving = secondary = smaller.
Swapping D ↔ R swaps which pulley plays "driving" in 1. (its torque being |T_s,i| = |T_p,i| / r_g);
swapping U ↔ O swaps which pulley has the smaller wrap in 2. With u = S_0 − F_B, k = μ2 / sin β and
φ_i = φ_d − φ_A the idle tension arc of the driving pulley (0 in UD, OR), the active-arc equations
become, for every regime,

    Q_0 = u − F_C − (u e^{μ1 max(0, φ1 − φ_i)} − F_C) e^{−k φ1}                     (driving; 3.20 if φ_i = 0)
    Q_0 = u e^{μ1 max(0, φ_A − φ2)} − F_C − (u e^{μ1 φ_A} − F_C) e^{−k φ2}          (driven;  3.21)

which reduce to eq. 3.20–3.21 in UD. Note: eq. 3.17–3.18 as printed (… + F_C − (S(θ1) + F_C) …) do
not reproduce the thesis' own eq. 3.20–3.21; the form that does, and is used here, is
Q(θ) = S(θ) − F_B − F_C − (S(θ_1) − F_B − F_C) e^{k(θ_1 − θ)} (P decays as e^{−kθ} over the active arc).
Likewise the last term of eq. 3.12 is the idle tension arc S_0 R |φ_p − φ_s| = S_0 R 4|φ|.

Low torque (not covered by the thesis' UD condition (S_1 − S_0) R_p ≤ T_p, caption of Figure 3.4):
when the driving torque is below the band torque u (e^{μ1 φ_A} − 1)(R_d + ΔR), Q_0 would be negative.
The bands then carry the whole torque with a partial tension arc φ_t < φ_A (capstan creep theory):
Q_0 = 0 and S_1 − S_0 = u (e^{μ1 φ_t} − 1) = T_d / (R_d + ΔR). This joins the full-slip case
continuously at φ_t = φ_A and gives F_p / F_s = φ_p / φ_s at zero torque.

Belt elongation (3.11–3.12): EA ΔL = ∫ S dy = S_0 L + u c_t with
c_t = (R_d + R_n)((e^{μ1 φ_t} − 1)/μ1 − φ_t) + (e^{μ1 φ_t} − 1) a cos φ, explicit in S_0 in full slip.

Two solvers: :func:`clamping_exact` (root finding on eq. 3.20/3.21 and 3.11 with brentq, numerical
quadrature of eq. 3.11 and 3.22–3.23; for tests) and :func:`clamping_kernel` (numba, closed-form arc
integrals and safeguarded Newton iterations; for the plant loop). Their agreement is tested.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import numpy.typing as npt
from numba import njit
from scipy import integrate, optimize

from empact_plant.errors import ParameterError
from empact_plant.geometry import GeometryParams

__all__ = [
    "CL_DFP_DT",
    "CL_DFS_DT",
    "CL_FLAGS",
    "CL_F_P",
    "CL_F_S",
    "CL_N",
    "CL_PHI1",
    "CL_PHI2",
    "CL_PHI_T",
    "CL_Q0",
    "CL_REGIME",
    "CL_S0",
    "CL_S1",
    "CP_N",
    "FLAG_BUCKLING",
    "FLAG_GROSS_SLIP_DRIVEN",
    "FLAG_GROSS_SLIP_DRIVING",
    "FLAG_PARTIAL_BAND_SLIP",
    "FLAG_SLACK",
    "BeltParams",
    "ClampingResult",
    "Regime",
    "axial_stiffness",
    "clamping_exact",
    "clamping_fast",
    "clamping_kernel",
    "pack_clamping_params",
    "positions_for",
    "select_regime",
]


class Regime(IntEnum):
    """Operating regime of §3.2.2: U/O by r_g ≤ 1, D/R by the sign of T_p ω_p."""

    UD = 0
    UR = 1
    OD = 2
    OR = 3


FLAG_BUCKLING = 1
"""Q_0 > S_0: the compression exceeds the band tension, the belt could buckle (Figure 3.5, dashed)."""
FLAG_GROSS_SLIP_DRIVING = 2
"""Eq. 3.20 has no root within the driving wrap: φ1 saturated at the full wrap."""
FLAG_GROSS_SLIP_DRIVEN = 4
"""Eq. 3.21 has no root within the driven wrap: φ2 saturated at the full wrap."""
FLAG_SLACK = 8
"""S_0 − F_B ≤ F_C: the belt does not press on the sheaves; F_p = F_s = 0."""
FLAG_PARTIAL_BAND_SLIP = 16
"""Torque below the band torque: Q_0 = 0, the bands slide over a partial arc φ_t < φ_A."""


@dataclass(frozen=True, slots=True)
class BeltParams:
    """Pushbelt parameters of the clamping-force model (§3.2.2) and the Shafai model (§3.2.4)."""

    EA: float
    """Axial stiffness of the band packs E·A [N] (eq. 3.11)."""
    mu1: float
    """Band–block Coulomb friction coefficient μ1 [-] (eq. 3.13)."""
    mu2: float
    """Block–sheave Coulomb friction coefficient μ2 [-] (eq. 3.17)."""
    rho_b: float
    """Band mass per unit length ρ_b [kg/m] (F_B = ρ_b v², eq. 3.13)."""
    rho_c: float
    """Block mass per unit length ρ_c [kg/m] (F_C = ρ_c v², eq. 3.17)."""
    dR: float
    """Radial distance ΔR between band radius and block rocking edge [m] (eq. 3.19)."""
    b_s_close: float
    """Shafai damping b_s for ẋ_p > 0 [N·s/m] (eq. 3.26)."""
    b_s_open: float
    """Shafai damping b_s for ẋ_p < 0 [N·s/m] (eq. 3.26)."""

    def __post_init__(self) -> None:
        for name in ("EA", "rho_b", "rho_c", "b_s_close", "b_s_open"):
            if not getattr(self, name) > 0.0:
                raise ParameterError(f"belt.{name}", getattr(self, name), "must be > 0")
        for name in ("mu1", "mu2"):
            if not 0.0 < getattr(self, name) < 1.0:
                raise ParameterError(f"belt.{name}", getattr(self, name), "must lie in (0, 1)")
        if not 0.0 <= self.dR < 0.01:
            raise ParameterError("belt.dR", self.dR, "must lie in [0, 0.01) m")


# Packed parameter vector of the numba kernel (geometry + belt).
CP_BETA, CP_A, CP_L0, CP_EA, CP_MU1, CP_MU2, CP_RHO_B, CP_RHO_C, CP_DR = range(9)
CP_N = 9
"""Length of the clamping parameter vector made by :func:`pack_clamping_params`."""

# Output vector of the numba kernel.
(CL_F_P, CL_F_S, CL_S0, CL_S1, CL_Q0, CL_PHI1, CL_PHI2, CL_REGIME, CL_FLAGS, CL_PHI_T, CL_DFP_DT,
 CL_DFS_DT) = range(12)
CL_N = 12
"""Length of the output vector written by :func:`clamping_kernel`."""


def pack_clamping_params(g: GeometryParams, belt: BeltParams) -> npt.NDArray[np.float64]:
    """Parameter vector [β, a, L_0, EA, μ1, μ2, ρ_b, ρ_c, ΔR] of :func:`clamping_kernel`."""
    return np.array([g.beta, g.a, g.L0, belt.EA, belt.mu1, belt.mu2, belt.rho_b, belt.rho_c, belt.dR])


@dataclass(frozen=True, slots=True)
class ClampingResult:
    """Steady clamping state of the belt (§3.2.2)."""

    F_p: float
    """Primary clamping force F_p [N], eq. 3.22."""
    F_s: float
    """Secondary clamping force F_s [N], eq. 3.23."""
    S0: float
    """Band tension in the dense strand S_0 [N]."""
    S1: float
    """Band tension in the slack strand S_1 [N], eq. 3.16."""
    Q0: float
    """Block compression in the dense strand Q_0 [N], eq. 3.19."""
    phi1: float
    """Active compression arc of the driving pulley φ1 [rad], eq. 3.20."""
    phi2: float
    """Active compression arc of the driven pulley φ2 [rad], eq. 3.21."""
    phi_t: float
    """Active band (tension) arc φ_t [rad]: the smaller wrap, or less at low torque."""
    regime: Regime
    flags: int
    """Bit set of FLAG_* values."""

    @property
    def buckling(self) -> bool:
        """Q_0 > S_0 (Figure 3.5, dashed area)."""
        return bool(self.flags & FLAG_BUCKLING)

    @property
    def kappa(self) -> float:
        """Thrust ratio κ = F_p / F_s [-] (eq. B.1; equals F_p* / F_s when not shifting)."""
        return self.F_p / self.F_s if self.F_s > 0.0 else math.nan


def select_regime(r_g: float, T_p: float, omega_p: float) -> Regime:
    """Regime of §3.2.2: U if r_g ≤ 1 else O; D if T_p ω_p ≥ 0 else R."""
    under = r_g <= 1.0
    driving = T_p * omega_p >= 0.0
    if under:
        return Regime.UD if driving else Regime.UR
    return Regime.OD if driving else Regime.OR


# ----------------------------------------------------------------------------------------------
# Fast kernel (numba)
# ----------------------------------------------------------------------------------------------

@njit(cache=True)
def _solve_phi1(u: float, F_C: float, Q0: float, mu1: float, k: float, phi_d: float,
                phi_i: float) -> tuple[float, bool]:
    """Root φ1 ∈ [0, φ_d] of the generalized eq. 3.20; (φ_d, True) if none (gross slip)."""
    if Q0 <= 0.0:
        return 0.0, False
    # Inside the idle tension arc the equation is explicit.
    w = u - F_C
    x = 1.0 - Q0 / w
    if x > 0.0:
        phi = -math.log(x) / k
        if phi <= phi_i:
            return phi, False
    lo = phi_i
    hi = phi_d
    g_hi = w - (u * math.exp(mu1 * (hi - phi_i)) - F_C) * math.exp(-k * hi) - Q0
    if g_hi < 0.0:
        return phi_d, True
    # Start from the root with e^{μ1 φ} e^{−k φ} ≈ e^{−(k − μ1) φ} and F_C ≈ 0 (inside the bracket).
    y = 1.0 - (Q0 + F_C) / u
    phi = phi_i - math.log(y) / (k - mu1) if y > 0.0 and k > mu1 else 0.5 * (lo + hi)
    if not lo < phi < hi:
        phi = 0.5 * (lo + hi)
    for _ in range(60):
        e1 = u * math.exp(mu1 * (phi - phi_i))
        ek = math.exp(-k * phi)
        g = w - (e1 - F_C) * ek - Q0
        if abs(g) <= 1e-12 * (u + Q0):
            return phi, False
        if g > 0.0:
            hi = phi
        else:
            lo = phi
        dg = ek * ((k - mu1) * e1 - k * F_C)
        new = phi - g / dg if dg > 0.0 else 0.5 * (lo + hi)
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        if abs(new - phi) < 1e-13:
            return new, False
        phi = new
    return phi, False


@njit(cache=True)
def _solve_phi2(u: float, F_C: float, Q0: float, mu1: float, k: float, phi_n: float,
                phi_A: float) -> tuple[float, bool]:
    """Root φ2 ∈ [0, φ_n] of the generalized eq. 3.21; (φ_n, True) if none (gross slip)."""
    if Q0 <= 0.0:
        return 0.0, False
    p_end = u * math.exp(mu1 * phi_A) - F_C
    hi = min(phi_A, phi_n)
    lo = 0.0
    g_hi = u * math.exp(mu1 * (phi_A - hi)) - F_C - p_end * math.exp(-k * hi) - Q0
    if g_hi < 0.0:
        if phi_n <= phi_A:
            return phi_n, True
        # Beyond the active tension arc (a larger driven wrap) eq. 3.21 is explicit.
        x = (u - F_C - Q0) / p_end
        if x <= 0.0:
            return phi_n, True
        phi = -math.log(x) / k
        if phi > phi_n:
            return phi_n, True
        return phi, False
    # Start from the linearization at φ2 = 0 (inside the bracket).
    slope0 = (k - mu1) * u * math.exp(mu1 * phi_A) - k * F_C
    phi = Q0 / slope0 if slope0 > 0.0 else 0.5 * (lo + hi)
    if not lo < phi < hi:
        phi = 0.5 * (lo + hi)
    for _ in range(60):
        e1 = u * math.exp(mu1 * (phi_A - phi))
        ek = math.exp(-k * phi)
        g = e1 - F_C - p_end * ek - Q0
        if abs(g) <= 1e-12 * (u + Q0):
            return phi, False
        if g > 0.0:
            hi = phi
        else:
            lo = phi
        dg = -mu1 * e1 + k * p_end * ek
        new = phi - g / dg if dg > 0.0 else 0.5 * (lo + hi)
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        if abs(new - phi) < 1e-13:
            return new, False
        phi = new
    return phi, False


@njit(cache=True)
def _partial_u(rhs: float, L: float, c_arcs: float, D: float, mu1: float, u0: float) -> float:
    """u = S_0 − F_B solving u L − c_arcs u ln(1 + D/u)/μ1 = rhs (partial band slip, eq. 3.12)."""
    u = max(u0, 1e-6)
    for _ in range(60):
        lg = math.log1p(D / u)
        h = u * L - c_arcs * u * lg / mu1 - rhs
        dh = L - c_arcs * (lg - D / (u + D)) / mu1
        new = u - h / dh
        if new <= 0.0:
            new = 0.5 * u
        if abs(new - u) <= 1e-10 * (1.0 + abs(u)):
            return new
        u = new
    return u


@njit(cache=True)
def clamping_kernel(cp: npt.NDArray[np.float64], x_p: float, x_s: float, T_p_i: float,
                    omega_p: float, out: npt.NDArray[np.float64]) -> None:
    """Clamping forces from sheave positions and belt torque, all regimes (eq. 3.10–3.23).

    cp: :func:`pack_clamping_params`; x_p, x_s [m]; T_p_i [N·m] the torque the primary pulley
    transmits into the belt (positive with ω_p when the primary drives, as T_p in §3.2.2);
    omega_p [rad/s]. Writes CL_N values into ``out`` (indices CL_*), including the analytic
    sensitivities ∂F_p/∂T_p,i and ∂F_s/∂T_p,i at fixed sheave positions (CL_DFP_DT, CL_DFS_DT) [1/m]:
    with Q_0 > 0, ∂F_d/∂Q_0 = −(e^{k φ1} − 1) / (2k tan β) and ∂F_n/∂Q_0 = −(φ_n − φ2) / (2 tan β)
    (the φ-derivatives of the arc integrals vanish by continuity of P); with partial band slip,
    the derivative through D = S_1 − S_0 and the implicit S_0(D) of eq. 3.12.
    """
    beta = cp[CP_BETA]
    a = cp[CP_A]
    mu1 = cp[CP_MU1]
    k = cp[CP_MU2] / math.sin(beta)
    tb2 = 2.0 * math.tan(beta)
    R0 = (cp[CP_L0] - 2.0 * a) / (2.0 * math.pi)
    R_p = max(x_p / tb2 + R0, 1e-4)
    R_s = max(-x_s / tb2 + R0, 1e-4)
    sphi = min(max((R_p - R_s) / a, -1.0), 1.0)
    phi = math.asin(sphi)
    cphi = math.cos(phi)
    phi_p = math.pi + 2.0 * phi
    phi_s = math.pi - 2.0 * phi
    L = 2.0 * a * cphi + phi_p * R_p + phi_s * R_s
    dL = L - cp[CP_L0]
    v = R_p * omega_p
    F_B = cp[CP_RHO_B] * v * v
    F_C = cp[CP_RHO_C] * v * v
    under = R_p <= R_s
    driving = T_p_i * omega_p >= 0.0
    regime = (0 if driving else 1) if under else (2 if driving else 3)
    if driving:
        R_d, phi_d, R_n, phi_n = R_p, phi_p, R_s, phi_s
        T_d = abs(T_p_i)
    else:
        R_d, phi_d, R_n, phi_n = R_s, phi_s, R_p, phi_p
        T_d = abs(T_p_i) * R_s / R_p
    phi_A = min(phi_p, phi_s)
    EAdL = cp[CP_EA] * dL
    eA = math.exp(mu1 * phi_A)
    c_full = (R_d + R_n) * ((eA - 1.0) / mu1 - phi_A) + (eA - 1.0) * a * cphi
    u = (EAdL - F_B * L) / (L + c_full)
    flags = 0
    Q0 = 0.0
    phi_t = phi_A
    D = u * (eA - 1.0)
    T_band = D * (R_d + cp[CP_DR])
    if u > 0.0 and T_d < T_band:
        flags |= FLAG_PARTIAL_BAND_SLIP
        D = T_d / (R_d + cp[CP_DR])
        rhs = EAdL - F_B * L - D * (R_d + R_n) / mu1 - D * a * cphi
        u = _partial_u(rhs, L, R_d + R_n, D, mu1, u)
        phi_t = math.log1p(D / u) / mu1 if u > 0.0 else 0.0
    elif u > 0.0:
        Q0 = (T_d - T_band) / R_d
    if u - F_C <= 0.0:
        out[CL_F_P] = 0.0
        out[CL_F_S] = 0.0
        out[CL_S0] = u + F_B
        out[CL_S1] = u + F_B
        out[CL_Q0] = 0.0
        out[CL_PHI1] = 0.0
        out[CL_PHI2] = 0.0
        out[CL_REGIME] = regime
        out[CL_FLAGS] = FLAG_SLACK
        out[CL_PHI_T] = 0.0
        out[CL_DFP_DT] = 0.0
        out[CL_DFS_DT] = 0.0
        return
    et = math.exp(mu1 * phi_t)
    phi1, gs1 = _solve_phi1(u, F_C, Q0, mu1, k, phi_d, phi_d - phi_t)
    phi2, gs2 = _solve_phi2(u, F_C, Q0, mu1, k, phi_n, phi_t)
    if gs1:
        flags |= FLAG_GROSS_SLIP_DRIVING
    if gs2:
        flags |= FLAG_GROSS_SLIP_DRIVEN
    S0 = u + F_B
    if Q0 > S0:
        flags |= FLAG_BUCKLING
    # Driving wrap, s from the slack-strand entry: S − F_B = u e^{μ1 (φ_t − s)} for s < φ_t.
    s1 = phi_d - phi1
    sa = min(s1, phi_t)
    int_d = u * (et - math.exp(mu1 * (phi_t - sa))) / mu1 + u * max(0.0, s1 - phi_t) - F_C * s1
    P1 = u * math.exp(mu1 * max(0.0, phi_t - s1)) - F_C
    int_d += P1 * (1.0 - math.exp(-k * phi1)) / k
    # Driven wrap, s from the dense-strand entry: S − F_B = u e^{μ1 (s − ψ)} for s > ψ = φ_n − φ_t.
    psi = phi_n - phi_t
    s2 = phi_n - phi2
    int_n = u * min(s2, psi)
    if s2 > psi:
        int_n += u * (math.exp(mu1 * (s2 - psi)) - 1.0) / mu1
    int_n -= (Q0 + F_C) * s2
    int_n += (u * et - F_C) * (1.0 - math.exp(-k * phi2)) / k
    F_d = int_d / tb2
    F_n = int_n / tb2
    out[CL_F_P] = F_d if driving else F_n
    out[CL_F_S] = F_n if driving else F_d
    out[CL_S0] = S0
    out[CL_S1] = u * et + F_B
    out[CL_Q0] = Q0
    out[CL_PHI1] = phi1
    out[CL_PHI2] = phi2
    out[CL_REGIME] = regime
    out[CL_FLAGS] = flags
    out[CL_PHI_T] = phi_t
    # Sensitivities to the belt torque at fixed positions (used by the variator's Newton loop).
    tau = (1.0 if driving else R_s / R_p) * (1.0 if T_p_i >= 0.0 else -1.0)   # ∂T_d/∂T_p,i
    if flags & FLAG_PARTIAL_BAND_SLIP:
        c_arcs = R_d + R_n
        H_u = L - c_arcs * (math.log1p(D / u) - D / (u + D)) / mu1
        H_D = c_arcs * D / (u + D) / mu1 + a * cphi
        du = -H_D / H_u
        dphi_t = ((du + 1.0) / (u + D) - du / u) / mu1
        common = 1.0 / mu1 - du * phi_t - u * dphi_t
        dD = tau / (R_d + cp[CP_DR])
        dF_d = (phi_d * du + common) / tb2 * dD
        dF_n = (phi_n * du + common) / tb2 * dD
    else:
        dQ = tau / R_d
        dF_d = 0.0 if gs1 else -math.expm1(k * phi1) / (k * tb2) * dQ
        dF_n = -s2 / tb2 * dQ
    out[CL_DFP_DT] = dF_d if driving else dF_n
    out[CL_DFS_DT] = dF_n if driving else dF_d


def _result(out: npt.NDArray[np.float64]) -> ClampingResult:
    return ClampingResult(
        F_p=float(out[CL_F_P]), F_s=float(out[CL_F_S]), S0=float(out[CL_S0]), S1=float(out[CL_S1]),
        Q0=float(out[CL_Q0]), phi1=float(out[CL_PHI1]), phi2=float(out[CL_PHI2]),
        phi_t=float(out[CL_PHI_T]), regime=Regime(int(out[CL_REGIME])), flags=int(out[CL_FLAGS]))


def clamping_fast(g: GeometryParams, belt: BeltParams, x_p: float, x_s: float, T_p_i: float,
                  omega_p: float) -> ClampingResult:
    """:func:`clamping_kernel` wrapped into a :class:`ClampingResult`."""
    out = np.zeros(CL_N)
    clamping_kernel(pack_clamping_params(g, belt), float(x_p), float(x_s), float(T_p_i),
                    float(omega_p), out)
    return _result(out)


def axial_stiffness(g: GeometryParams, belt: BeltParams, x_p: float, x_s: float, T_p_i: float,
                    omega_p: float, h: float = 1e-7) -> npt.NDArray[np.float64]:
    """Belt axial stiffness [[∂F_p/∂x_p, ∂F_p/∂x_s], [∂F_s/∂x_p, ∂F_s/∂x_s]] [N/m] (k_bt of App. B.4).

    Central differences of the fast kernel with step h [m] at constant belt torque.
    """
    cp = pack_clamping_params(g, belt)
    jac = np.zeros((2, 2))
    out_p = np.zeros(CL_N)
    out_m = np.zeros(CL_N)
    for j, (dxp, dxs) in enumerate(((h, 0.0), (0.0, h))):
        clamping_kernel(cp, x_p + dxp, x_s + dxs, T_p_i, omega_p, out_p)
        clamping_kernel(cp, x_p - dxp, x_s - dxs, T_p_i, omega_p, out_m)
        jac[0, j] = (out_p[CL_F_P] - out_m[CL_F_P]) / (2.0 * h)
        jac[1, j] = (out_p[CL_F_S] - out_m[CL_F_S]) / (2.0 * h)
    return jac


# ----------------------------------------------------------------------------------------------
# Exact solver (scipy): brentq on eq. 3.11/3.20/3.21, quadrature of eq. 3.11 and 3.22–3.23
# ----------------------------------------------------------------------------------------------

def clamping_exact(g: GeometryParams, belt: BeltParams, x_p: float, x_s: float, T_p_i: float,
                   omega_p: float) -> ClampingResult:
    """Clamping state by root finding and numerical integration (reference for the fast kernel).

    Same model and conventions as :func:`clamping_kernel`; written along the thesis' steps:
    tension S(θ) (3.13–3.16) and S_0 from the elongation (3.10–3.12), Q_0 from the torque (3.19),
    active arcs from (3.20–3.21), forces by integrating (3.22–3.23).
    """
    tb2 = 2.0 * g.tan_beta
    R_p = max(float(x_p) / tb2 + g.R0, 1e-4)
    R_s = max(-float(x_s) / tb2 + g.R0, 1e-4)
    phi = math.asin(min(max((R_p - R_s) / g.a, -1.0), 1.0))
    phi_p, phi_s = math.pi + 2.0 * phi, math.pi - 2.0 * phi
    L = 2.0 * g.a * math.cos(phi) + phi_p * R_p + phi_s * R_s       # eq. 3.7
    dL = L - g.L0                                                      # eq. 3.10
    v = R_p * omega_p
    F_B, F_C = belt.rho_b * v * v, belt.rho_c * v * v
    mu1, k = belt.mu1, belt.mu2 / math.sin(g.beta)
    regime = select_regime(R_p / R_s, T_p_i, omega_p)
    if regime in (Regime.UD, Regime.OD):
        R_d, phi_d, R_n, phi_n, T_d = R_p, phi_p, R_s, phi_s, abs(T_p_i)
    else:
        R_d, phi_d, R_n, phi_n, T_d = R_s, phi_s, R_p, phi_p, abs(T_p_i) * R_s / R_p
    phi_A = min(phi_p, phi_s)
    a_cos = g.a * math.cos(phi)

    def tension_arc(S0: float) -> float:
        """Active band arc φ_t: the smaller wrap, or the partial arc that carries T_d (3.16, 3.19)."""
        u = S0 - F_B
        if T_d >= u * math.expm1(mu1 * phi_A) * (R_d + belt.dR):
            return phi_A
        return math.log1p(T_d / (R_d + belt.dR) / u) / mu1

    def S_driving(s: float, S0: float, phi_t: float) -> float:
        """Band tension on the driving wrap, s from the slack-strand entry (eq. 3.13)."""
        return (S0 - F_B) * math.exp(mu1 * max(0.0, phi_t - s)) + F_B

    def S_driven(s: float, S0: float, phi_t: float) -> float:
        """Band tension on the driven wrap, s from the dense-strand entry (eq. 3.14–3.15)."""
        return (S0 - F_B) * math.exp(mu1 * max(0.0, s - (phi_n - phi_t))) + F_B

    def band_integral(S0: float) -> float:
        """∫ S dy over the whole belt (eq. 3.11–3.12) by quadrature."""
        phi_t = tension_arc(S0)
        S1 = S_driving(0.0, S0, phi_t)
        i_d = integrate.quad(S_driving, 0.0, phi_d, args=(S0, phi_t), points=[phi_t])[0]
        i_n = integrate.quad(S_driven, 0.0, phi_n, args=(S0, phi_t), points=[phi_n - phi_t])[0]
        return i_d * R_d + i_n * R_n + (S0 + S1) * a_cos

    target = belt.EA * dL
    lo = F_B + 1e-9
    flags = 0
    if band_integral(lo) >= target:
        return ClampingResult(0.0, 0.0, lo, lo, 0.0, 0.0, 0.0, 0.0, regime, FLAG_SLACK)
    hi = max(2.0 * lo, 1.0)
    while band_integral(hi) < target:
        hi *= 2.0
    S0 = float(optimize.brentq(lambda S: band_integral(S) - target, lo, hi, xtol=1e-10, rtol=1e-13))
    phi_t = tension_arc(S0)
    S1 = S_driving(0.0, S0, phi_t)
    if S0 - F_B - F_C <= 0.0:
        return ClampingResult(0.0, 0.0, S0, S1, 0.0, 0.0, 0.0, 0.0, regime, FLAG_SLACK)
    if phi_t < phi_A:
        flags |= FLAG_PARTIAL_BAND_SLIP
        Q0 = 0.0
    else:
        Q0 = (T_d - (S1 - S0) * (R_d + belt.dR)) / R_d                 # eq. 3.19

    def Q_driving(s: float, phi1: float) -> float:
        """Compression on the active arc of the driving wrap (eq. 3.17 in the form that gives 3.20)."""
        s1 = phi_d - phi1
        P1 = S_driving(s1, S0, phi_t) - F_B - F_C
        return S_driving(s, S0, phi_t) - F_B - F_C - P1 * math.exp(-k * (s - s1))

    def Q_driven(s: float, phi2: float) -> float:
        """Compression on the active arc of the driven wrap (eq. 3.18 with Q = 0 at the slack exit)."""
        P_end = S1 - F_B - F_C
        return S_driven(s, S0, phi_t) - F_B - F_C - P_end * math.exp(-k * (phi_n - s))

    phi1 = phi2 = 0.0
    if Q0 > 0.0:
        f1 = lambda p1: Q_driving(phi_d, p1) - Q0  # noqa: E731  (eq. 3.20)
        if f1(phi_d) < 0.0:
            phi1, flags = phi_d, flags | FLAG_GROSS_SLIP_DRIVING
        else:
            phi1 = float(optimize.brentq(f1, 0.0, phi_d, xtol=1e-13, rtol=1e-14))
        f2 = lambda p2: Q_driven(phi_n - p2, p2) - Q0  # noqa: E731  (eq. 3.21)
        if f2(phi_n) < 0.0:
            phi2, flags = phi_n, flags | FLAG_GROSS_SLIP_DRIVEN
        else:
            phi2 = float(optimize.brentq(f2, 0.0, phi_n, xtol=1e-13, rtol=1e-14))
    if Q0 > S0:
        flags |= FLAG_BUCKLING

    def P_driving(s: float) -> float:
        q = Q_driving(s, phi1) if s > phi_d - phi1 else 0.0
        return S_driving(s, S0, phi_t) - F_B - F_C - q

    def P_driven(s: float) -> float:
        q = Q_driven(s, phi2) if s > phi_n - phi2 else Q0
        return S_driven(s, S0, phi_t) - F_B - F_C - q

    pts_d = sorted({phi_t, phi_d - phi1} - {0.0, phi_d})
    pts_n = sorted({phi_n - phi_t, phi_n - phi2} - {0.0, phi_n})
    F_d = integrate.quad(P_driving, 0.0, phi_d, points=pts_d or None, epsabs=1e-10, epsrel=1e-12)[0] / tb2
    F_n = integrate.quad(P_driven, 0.0, phi_n, points=pts_n or None, epsabs=1e-10, epsrel=1e-12)[0] / tb2
    if regime in (Regime.UD, Regime.OD):
        F_p, F_s = F_d, F_n                                            # eq. 3.22–3.23
    else:
        F_p, F_s = F_n, F_d
    return ClampingResult(F_p=F_p, F_s=F_s, S0=S0, S1=S1, Q0=Q0, phi1=phi1, phi2=phi2, phi_t=phi_t,
                          regime=regime, flags=flags)


def _radii_for(g: GeometryParams, r_g: float, L: float) -> tuple[float, float]:
    """Running radii (R_p, R_s) at ratio r_g for a belt of length L (Newton on eq. 3.7)."""
    R_s = g.R0
    for _ in range(60):
        R_p = r_g * R_s
        phi = math.asin(min(max((R_p - R_s) / g.a, -1.0), 1.0))
        f = 2.0 * g.a * math.cos(phi) + (math.pi + 2.0 * phi) * R_p + (math.pi - 2.0 * phi) * R_s - L
        step = f / ((math.pi + 2.0 * phi) * r_g + (math.pi - 2.0 * phi))
        R_s -= step
        if abs(step) < 1e-15:
            break
    return r_g * R_s, R_s


def positions_for(g: GeometryParams, belt: BeltParams, r_g: float, F_s: float, T_p_i: float,
                  omega_p: float) -> tuple[float, float]:
    """Sheave positions (x_p, x_s) [m] at ratio r_g where the belt carries the clamping force F_s [N].

    The belt elongation ΔL is found by brentq on the fast kernel (F_s grows monotonically with ΔL).
    """
    if not F_s > 0.0:
        raise ParameterError("F_s", F_s, "must be > 0 N")
    cp = pack_clamping_params(g, belt)
    out = np.empty(CL_N)
    tb2 = 2.0 * g.tan_beta

    def xs_of(dL: float) -> tuple[float, float]:
        R_p, R_s = _radii_for(g, r_g, g.L0 + dL)
        return tb2 * (R_p - g.R0), -tb2 * (R_s - g.R0)

    def f(dL: float) -> float:
        x_p, x_s = xs_of(dL)
        clamping_kernel(cp, x_p, x_s, T_p_i, omega_p, out)
        return float(out[CL_F_S]) - F_s

    hi = 1e-5
    while f(hi) < 0.0:
        hi *= 2.0
        if hi > 0.05:
            raise ParameterError("F_s", F_s, f"not reachable at r_g = {r_g} and T_p,i = {T_p_i}")
    dL = float(optimize.brentq(f, 0.0, hi, xtol=1e-15, rtol=1e-13))
    return xs_of(dL)
