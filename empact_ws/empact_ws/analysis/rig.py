"""The summary of a rig-script case (§6.3 slip recovery, §7.2 ratio steps) from its RunLog.

The figures ``empact batch`` writes to ``summary.json`` for a rig script and that
:func:`empact_ws.analysis.bag_summary.summarize_bag` gives for the bag of the same case run as a graph: over the
run, max |e_θmp|, slip peaks and the largest slip error, the servo power (peak, and mean at rest); per load event,
the slip peak, the time back within 0.5 % of the reference and the time below 3 %; per ratio step, its tracking,
slip and power. The signals are :mod:`empact_ws.analysis.signals`'.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from empact_control.estimator import Estimator
from empact_msgs_py.runlog import RunLog
from empact_msgs_py.topics import GROUND_TRUTH, MEASUREMENT, REFERENCES
from empact_plant import geometry
from empact_plant.params import PlantParams
from empact_ws.analysis.signals import max_abs, servo_powers, slip_from_speeds, theta_error, topic

__all__ = ["summarize"]


def _settle_time(t: np.ndarray, err: np.ndarray, band: float, t0: float, t1: float) -> float:
    """Time from t0 until |err| stays within ``band`` up to t1 [s]; inf if it never does."""
    sel = (t >= t0) & (t < t1)
    ts, es = t[sel], np.abs(err[sel])
    outside = np.nonzero(es > band)[0]
    if outside.size == 0:
        return 0.0
    i = outside[-1]
    if i + 1 >= ts.size:
        return math.inf
    return float(ts[i + 1] - t0)


def summarize(log: RunLog, params: PlantParams, phases: list[dict[str, Any]]) -> dict[str, Any]:
    """The case summary of a rig script (§6.3, §7.2): slip peaks and recovery per load event, per ratio step the
    tracking and power, and over the run max |e_θmp|, the slip peaks (true ν and ν̂ from the servo angles and
    pulley speeds, eq. 4.2, 3.9, 3.6) and the servo power (eq. 2.3–2.4), peak and at rest. ``phases`` are the
    source's (:meth:`empact_ws.scenario.rig_script.RigScriptSource.phases`). The topics are paired sample by
    sample: a lockstep run has each at every sample (a free-run bag:
    :func:`empact_ws.analysis.bag_summary.on_common_stamps`)."""
    m, g, r = topic(log, MEASUREMENT), topic(log, GROUND_TRUTH), topic(log, REFERENCES)
    t = m["stamp_ns"] * 1e-9
    phases = [p for p in phases if t.size and p["t"] < t[-1]]
    nu = g["nu"]
    x_p, x_s = Estimator(params).sheaves(m["theta_mp"], m["theta_ms"])  # eq. 4.2, element by element
    r_hat = geometry.ratio(params.geometry, x_p, x_s)
    nu_hat = slip_from_speeds(m["omega_p"], m["omega_s"], r_hat, standstill=0.0)
    nu_ref = r["nu_ref"]
    e_theta = theta_error(m, r)
    P_mp, P_ms = servo_powers(m, params.servo_p, params.servo_s)
    moving = np.abs(r["x_p_dot_ref"]) > 1e-5
    quiet = ~moving & (t > 0.5)
    for p in phases:
        lo = p["t"] - 0.05
        hi = p["t"] + p.get("duration", 0.0) + 0.5
        quiet &= ~((t >= lo) & (t < hi))
    summary: dict[str, Any] = {
        "duration_s": float(t[-1] - t[0] + 1e-3) if t.size else 0.0,
        "max_abs_e_theta_mp_rad": max_abs(e_theta),
        "slip_peak": float(np.max(np.abs(nu))),
        "slip_peak_est": float(np.max(np.abs(nu_hat))),
        "max_abs_slip_error": float(np.max(np.abs(np.abs(nu) - nu_ref))),
        "P_mp_peak_W": float(np.max(P_mp)),
        "P_ms_peak_W": float(np.max(P_ms)),
        "P_servo_peak_W": float(np.max(P_mp + P_ms)),
        "P_servo_stationary_W": float(np.mean((P_mp + P_ms)[quiet])) if np.any(quiet) else None,
        "phases": [],
    }
    for p in phases:
        entry = dict(p)
        if p["kind"] == "load":
            t0, dur = p["t"], p["duration"]
            pulse = dur < 0.5
            # a pulse is one event (its removal within the window); a step's onset and its release are two,
            # and the peak, the time back and the time below 3 % are all of the onset
            win_end = t0 + (1.5 if pulse else dur)
            sel = (t >= t0) & (t < (t0 + dur + 0.5 if pulse else win_end))
            entry["slip_peak"] = float(np.max(np.abs(nu[sel])))
            entry["slip_peak_est"] = float(np.max(np.abs(nu_hat[sel])))
            entry["nu_ref"] = float(np.mean(nu_ref[sel]))
            if not pulse:
                release = (t >= t0 + dur) & (t < t0 + dur + 0.2)
                entry["release_slip_peak"] = float(np.max(np.abs(nu[release]))) if np.any(release) else math.nan
            entry["time_back_0p5pct_s"] = _settle_time(t, np.abs(nu) - nu_ref, 0.005, t0, win_end)
            below = (t >= t0) & (t < win_end) & (np.abs(nu) >= 0.03)
            entry["time_below_3pct_s"] = float(t[below][-1] + 1e-3 - t0) if np.any(below) else 0.0
        else:
            t0 = p["t"]
            later = [q["t"] for q in phases if q["kind"] == "ratio" and q["t"] > t0]
            t1 = later[0] if later else t[-1] + 1e-3
            sel = (t >= t0) & (t < t1)
            entry["max_abs_e_theta_mp_rad"] = max_abs(e_theta[sel])
            entry["slip_peak"] = float(np.max(np.abs(nu[sel])))
            entry["max_abs_slip_error"] = float(np.max(np.abs(np.abs(nu[sel]) - nu_ref[sel])))
            entry["P_servo_peak_W"] = float(np.max((P_mp + P_ms)[sel]))
        summary["phases"].append(entry)
    return summary
