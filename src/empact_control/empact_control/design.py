"""Continuous-time designs of K1, K2, K3 (thesis §5.4.1, §6.1.1) from a :class:`ControllerConfig`.

Each function returns the transfer function K(s) (unit-gain-scheduling) as a :class:`ContinuousDesign`;
:mod:`empact_control.controllers` discretizes them and :mod:`empact_control.loops` analyses them on the
linearized plant. Sign convention: every controller acts on its *error* as defined in its controller
class (K1: θ_mp,ref − θ_mp; K2: ω_ms,ref − ω_ms; K3: |ν̂| − ν_ref, since more clamping means less slip).
"""

from __future__ import annotations

import math

import numpy as np

from empact_control.config import ControllerConfig
from empact_control.lti import ContinuousDesign

__all__ = ["k1_design", "k2_design", "k3_design"]


def _w(f_hz: float) -> float:
    return 2.0 * math.pi * f_hz


def _first(f_hz: float) -> np.ndarray:
    """s/ω + 1."""
    return np.array([1.0 / _w(f_hz), 1.0])


def _lowpass(f_hz: float, zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """ω² / (s² + 2ζω s + ω²) as (num, den)."""
    w = _w(f_hz)
    return np.array([w * w]), np.array([1.0, 2.0 * zeta * w, w * w])


def _design(num: np.ndarray, den: np.ndarray) -> ContinuousDesign:
    return ContinuousDesign(num=tuple(float(c) for c in num), den=tuple(float(c) for c in den))


def k1_design(cfg: ControllerConfig) -> ContinuousDesign:
    """K1(s) = g₁ · (s + ω_i)/s · (s/ω_z + 1)/(s/ω_p + 1) · Butterworth₂(30 Hz)  [N·m/rad], §5.4.1.

    Lag part with its pole at the origin ("maximal integral control"), lead part for minimum phase loss
    around 10–15 Hz, 2nd-order Butterworth low-pass at 30 Hz against measurement noise.
    """
    lp_n, lp_d = _lowpass(cfg.k1_lowpass_hz, 1.0 / math.sqrt(2.0))
    num = cfg.k1_gain * np.polymul(np.polymul([1.0, _w(cfg.k1_integrator_zero_hz)], _first(cfg.k1_lead_zero_hz)),
                                   lp_n)
    den = np.polymul(np.polymul([1.0, 0.0], _first(cfg.k1_lead_pole_hz)), lp_d)
    return _design(num, den)


def k2_design(cfg: ControllerConfig) -> ContinuousDesign:
    """K2(s) = g₂ · (s/ω_lz + 1)/(s/ω_lp + 1) · (s/ω_z + 1)/(s/ω_p + 1)  [N·m/(rad/s)], §5.4.1.

    Lead-lag with *no* integral action: the lag's DC gain is finite so θ_ms is not held stiff (§4.2).
    """
    num = cfg.k2_gain * np.polymul(_first(cfg.k2_lag_zero_hz), _first(cfg.k2_lead_zero_hz))
    den = np.polymul(_first(cfg.k2_lag_pole_hz), _first(cfg.k2_lead_pole_hz))
    return _design(num, den)


def k3_design(cfg: ControllerConfig) -> ContinuousDesign:
    """K3(s) = g₃ · (s²/ω_z² + 2ζ_z s/ω_z + 1) / (s (s/ω_p + 1)) · ω_f²/(s² + 2ζ_f ω_f s + ω_f²), §6.1.1.

    Integrator, complex zero pair at 6.32 Hz with ζ = 0.61, pole at 175 Hz, 2nd-order low-pass ζ = 1 at
    13 Hz. g₃ = ``k3_gain`` is the integral gain [N·m/s per unit slip]; the schedule multiplies it.
    """
    wz = _w(cfg.k3_zero_hz)
    zeros = np.array([1.0 / (wz * wz), 2.0 * cfg.k3_zero_zeta / wz, 1.0])
    lp_n, lp_d = _lowpass(cfg.k3_lowpass_hz, cfg.k3_lowpass_zeta)
    num = cfg.k3_gain * np.polymul(zeros, lp_n)
    den = np.polymul(np.polymul([1.0, 0.0], _first(cfg.k3_pole_hz)), lp_d)
    return _design(num, den)
