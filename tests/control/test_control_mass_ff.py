"""K1's mass feedforward: J_eq θ̈_mp,ref from the differenced ẋ_p,ref, and J_eq against the plant's mass line."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from empact_control.config import ControllerConfig
from empact_control.controllers import RatioController
from empact_control.errors import ConfigError
from empact_control.loops import F_GRID, RATIOS, _plant_freq, plant_at
from empact_msgs_py.types import References, ShiftMode
from empact_plant.params import load_params

P = load_params("rig-p2")
CFG = ControllerConfig()
J = CFG.k1_accel_ff  # kg·m², the shipped value: test_k1_accel_ff_is_the_mass_line_of_p11 checks it


def _refs(stamp_ns: int, v: float) -> References:
    return References(stamp_ns=stamp_ns, r_g_ref=1.0, x_p_dot_ref=v, theta_mp_ref=0.0, nu_ref=0.008,
                      T_p_est=50.0, T_ice=50.0, tc_locked=True, shift_mode=ShiftMode.NORMAL)


def _vel_ff(cfg: ControllerConfig, v: float) -> float:
    return (cfg.k1_velocity_ff_up if v > 0 else cfg.k1_velocity_ff) * P.actuation.r_p * v


def test_mass_feedforward_is_j_times_the_reference_acceleration() -> None:
    k1 = RatioController(P, CFG)
    r_p = P.actuation.r_p
    k1.set_reference(_refs(0, 0.001))
    assert k1.accel_ff == 0.0  # the first reference: nothing to difference against
    assert k1.ff == pytest.approx(_vel_ff(CFG, 0.001))
    k1.set_reference(_refs(10_000_000, 0.002))  # +1 mm/s in 10 ms: ẍ_p,ref = 0.1 m/s²
    assert k1.accel_ff == pytest.approx(J * r_p * 0.1)
    assert k1.ff == pytest.approx(_vel_ff(CFG, 0.002) + J * r_p * 0.1)
    k1.set_reference(_refs(10_000_000, 0.002))  # the same reference delivered again: the same feedforward
    assert k1.accel_ff == pytest.approx(J * r_p * 0.1)
    k1.set_reference(_refs(20_000_000, -0.002))  # a reversal: −4 mm/s in 10 ms, braking the servo
    assert k1.accel_ff == pytest.approx(-J * r_p * 0.4)
    assert k1.snapshot()["T_mp_accel_ff"] == k1.accel_ff
    # a gap of more than 0.1 s (a restarted reference stream): no acceleration term, nor after a reset
    k1.set_reference(_refs(500_000_000, 0.003))
    assert k1.accel_ff == 0.0
    k1.set_reference(_refs(510_000_000, 0.004))
    assert k1.accel_ff == pytest.approx(J * r_p * 0.1)
    k1.reset()
    k1.set_reference(_refs(530_000_000, 0.004))
    assert k1.accel_ff == 0.0


def test_mass_feedforward_off_and_bad_values() -> None:
    k1 = RatioController(P, dataclasses.replace(CFG, k1_accel_ff=0.0))
    k1.set_reference(_refs(0, 0.0))
    k1.set_reference(_refs(10_000_000, 0.004))
    assert k1.accel_ff == 0.0
    assert k1.ff == pytest.approx(_vel_ff(CFG, 0.004))
    with pytest.raises(ConfigError, match="k1_accel_ff"):
        ControllerConfig(k1_accel_ff=-1e-4)


def test_k1_accel_ff_is_the_mass_line_of_p11() -> None:
    """The inertia the primary servo sees, 1/(|P11| ω²) on the linearized rig between 15 and 30 Hz (above the
    belt modes, below the 68 Hz dip of P11 and the worm's 127 Hz mode), at LOW, MED and OD: within 5 % of J."""
    for r_g in RATIOS.values():
        Pf = _plant_freq(plant_at(P, r_g, dt=CFG.dt))
        for f in (15.0, 20.0, 25.0, 30.0):
            j = int(np.argmin(np.abs(np.log(F_GRID / f))))
            w = 2.0 * math.pi * F_GRID[j]
            assert 1.0 / (abs(Pf[0, 0, j]) * w * w) == pytest.approx(J, rel=0.05), (r_g, f)
