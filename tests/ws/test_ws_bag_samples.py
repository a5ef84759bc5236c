"""Synthetic typed messages shared by the bag, analysis and report tests (helpers only, no tests)."""

from __future__ import annotations

from dataclasses import fields

from empact_msgs_py.types import (
    DiagnosticLevel,
    Diagnostics,
    DiagnosticStatus,
    GroundTruth,
    Measurement,
    PrimaryServoCommand,
    References,
    ShiftMode,
)

MS = 1_000_000


def measurement(k: int, **values: float) -> Measurement:
    """Measurement at sample k (1 ms) with every field ``k + i/100`` unless given."""
    names = [f.name for f in fields(Measurement) if f.name != "stamp_ns"]
    data = {n: float(k) + i / 100.0 for i, n in enumerate(names)}
    data.update(values)
    return Measurement(stamp_ns=k * MS, **data)


def ground_truth(k: int, **values: float) -> GroundTruth:
    names = [f.name for f in fields(GroundTruth) if f.name != "stamp_ns"]
    data = {n: -float(k) - i / 10.0 for i, n in enumerate(names)}
    data.update(values)
    return GroundTruth(stamp_ns=k * MS, **data)


def references(k: int, **values: float | bool | ShiftMode) -> References:
    data: dict[str, float | bool | ShiftMode] = {
        "r_g_ref": 1.0, "x_p_dot_ref": 0.001, "theta_mp_ref": 0.5 * k, "nu_ref": 0.02, "T_p_est": 40.0, "T_ice": 41.0,
        "tc_locked": bool(k % 2), "shift_mode": ShiftMode(k % 3)}
    data.update(values)
    return References(stamp_ns=k * MS, **data)  # type: ignore[arg-type]


def command(k: int, T: float) -> PrimaryServoCommand:
    return PrimaryServoCommand(stamp_ns=k * MS, T=T)


def diagnostics(k: int, mode: str) -> Diagnostics:
    return Diagnostics(stamp_ns=k * MS, status=(
        DiagnosticStatus(name="slip_controller", level=DiagnosticLevel.OK, message=mode,
                         values={"mode": mode, "integrator": "on"}),))
