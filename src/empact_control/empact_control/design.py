"""Continuous-time designs of K1, K2, K3 (thesis §5.4.1, §6.1.1) from a :class:`ControllerConfig`.

Each function returns the transfer function K(s) (unit-gain-scheduling) as a :class:`ContinuousDesign`;
:mod:`empact_control.controllers` discretizes them and :mod:`empact_control.loops` analyses them on the
linearized plant. Sign convention: every controller acts on its *error* as defined in its controller
class (K1: θ_mp,ref − θ_mp; K2: ω_ms,ref − ω_ms; K3: |ν̂| − ν_ref, since more clamping means less slip).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml
from scipy import signal

from empact_control.config import ControllerConfig
from empact_control.errors import ConfigError
from empact_control.lti import ContinuousDesign

__all__ = ["exported_design", "k1_design", "k2_design", "k3_design"]

EXPORT_TOLERANCE = 1e-6
"""Largest relative difference between the exported state-space controller and the transfer function it
becomes, 0.01–500 Hz; above it the file's controller is refused (reduce its order: design hinf --reduce)."""


def exported_design(path: str, *, scale: float = 1.0, key: str = "model") -> ContinuousDesign:
    """``scale`` × the continuous controller of a file written by ``empact design hinf``
    (:func:`empact_control.ident.design.export_controller`: A_c, B_c, C_c, D_c as YAML lists or NPZ);
    ``key`` is the parameter that named the file, for the error messages."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(key, path, "no such controller file (write one with `empact design hinf`)")
    try:
        if p.suffix == ".npz":
            with np.load(p) as z:
                mats = [np.asarray(z[n], dtype=float) for n in ("A_c", "B_c", "C_c", "D_c")]
        else:
            doc = yaml.safe_load(p.read_text(encoding="utf-8"))
            mats = [np.atleast_2d(np.asarray(doc[n], dtype=float)) for n in ("A_c", "B_c", "C_c", "D_c")]
    except (KeyError, TypeError, ValueError, OSError, yaml.YAMLError) as exc:  # UnicodeDecodeError is a ValueError
        raise ConfigError(key, path, f"is not a controller exported by `empact design hinf` ({exc})") from None
    A, B, C, D = mats
    A = A.reshape(A.shape[0], -1) if A.size else np.zeros((0, 0))
    if B.shape[1:] != (1,) and B.size:
        B = B.reshape(-1, 1)
    if C.size and C.shape[0] != 1:
        C = C.reshape(1, -1)
    if D.size != 1 or (A.size and (B.shape[0] != A.shape[0] or C.shape[1] != A.shape[0])):
        raise ConfigError(key, path, f"must be a SISO controller (A {A.shape}, B {B.shape}, C {C.shape}, "
                          f"D {D.shape})")
    if A.size:
        num2, den = signal.ss2tf(A, B, C, D.reshape(1, 1))
        num = np.trim_zeros(np.where(np.abs(num2[0]) > 1e-14 * np.max(np.abs(num2[0])), num2[0], 0.0), "f")
    else:
        num, den = np.array([float(D.item())]), np.array([1.0])
    design = _design(scale * num, den)
    f = np.logspace(-2, np.log10(500.0), 400)
    s = 2j * np.pi * f
    ss = np.array([(C @ np.linalg.solve(si * np.eye(A.shape[0]) - A, B)).item() if A.size else 0.0 for si in s])
    exact = scale * (ss + D.item())
    err = np.max(np.abs(design.freqresp(f) - exact) / np.maximum(np.abs(exact), 1e-300))
    if not err <= EXPORT_TOLERANCE:
        raise ConfigError(key, path, f"order {A.shape[0]}: its transfer function differs from the state-space "
                          f"model by {err:.1e} (> {EXPORT_TOLERANCE:g}); reduce it (`empact design hinf --reduce`)")
    return design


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
    around 10–15 Hz, 2nd-order Butterworth low-pass at 30 Hz against measurement noise. With
    ``cfg.k1_model`` set, the exported design of that file instead.
    """
    if cfg.k1_model:
        return exported_design(cfg.k1_model, key="k1_model")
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
    13 Hz. g₃ = ``k3_gain`` is the integral gain [N·m/s per unit slip]; the schedule multiplies it. With
    ``cfg.k3_model`` set, −100 × the exported design of that file instead.
    """
    if cfg.k3_model:
        return exported_design(cfg.k3_model, scale=-100.0, key="k3_model")  # ν % and e = r − y there (config.k3_model)
    wz = _w(cfg.k3_zero_hz)
    zeros = np.array([1.0 / (wz * wz), 2.0 * cfg.k3_zero_zeta / wz, 1.0])
    lp_n, lp_d = _lowpass(cfg.k3_lowpass_hz, cfg.k3_lowpass_zeta)
    num = cfg.k3_gain * np.polymul(zeros, lp_n)
    den = np.polymul(np.polymul([1.0, 0.0], _first(cfg.k3_pole_hz)), lp_d)
    return _design(num, den)
