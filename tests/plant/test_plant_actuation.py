"""Empact actuation kinematics (eq. 3.29–3.38, 4.1–4.2): hand-computed cases and identities."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from empact_plant import actuation as act
from empact_plant.params import load_params

P = load_params("rig-p2")


def test_epicyclic_speeds_hand_computed() -> None:
    # z = 2: a single set ω_s = (z+1) ω_c − z ω_a; shaft at 30 rad/s, primary ring at 1 rad/s.
    w = act.epicyclic_speeds(2.0, 30.0, 1.0, 0.0, 0.0)
    assert w["c_p"] == pytest.approx(10.0)  # (3.29): 30 / 3
    assert w["sr_p"] == pytest.approx(28.0)  # (3.30): 30 − 2·1
    assert w["pl_p"] == pytest.approx(-30.0)  # (3.31): −30 / 1
    assert w["pr_p"] == pytest.approx(-26.0)  # (3.32): (−30 + 4) / 1
    # Both sets of the primary share the carrier: the single-set relation holds for each.
    assert 3.0 * w["c_p"] - 2.0 * 0.0 == pytest.approx(30.0)  # left set: annulus fixed, sun = shaft
    assert 3.0 * w["c_p"] - 2.0 * 1.0 == pytest.approx(w["sr_p"])  # right set: annulus = ring
    # Secondary: the left annulus meshes with the primary ring (turns at −ω_arp).
    w = act.epicyclic_speeds(2.0, 0.0, 1.0, 20.0, 0.5)
    assert w["c_s"] == pytest.approx((20.0 + 1.0) / 3.0)  # (3.33)
    assert w["sl_s"] == pytest.approx(2.0 + 20.0 + 1.0)  # (3.34)
    assert 3.0 * w["c_s"] - 2.0 * 0.5 == pytest.approx(20.0)  # right set: sun fixed to the shaft
    assert 3.0 * w["c_s"] - 2.0 * (-1.0) == pytest.approx(w["sl_s"])  # left set, annulus at −ω_arp


def test_no_ring_motion_no_sheave_motion() -> None:
    # §2.1: with the adjustment rings still the suns turn together and the sheaves stay put.
    w = act.epicyclic_speeds(P.actuation.z, 100.0, 0.0, 70.0, 0.0)
    assert w["sr_p"] == pytest.approx(100.0)
    assert w["sl_s"] == pytest.approx(70.0)


def test_rigid_reconstruction_eq_4_2() -> None:
    a = P.actuation
    x_p, x_s = act.positions_from_servos(a, 10.0, 0.0)
    # Rotating only the primary servo moves both sheaves by the same amount (meshing rings, §2.1).
    assert x_p == pytest.approx(10.0 * 5e-5)
    assert x_s == pytest.approx(x_p)


@settings(derandomize=True)
@given(st.floats(-200.0, 200.0), st.floats(-500.0, 500.0))
def test_servo_position_round_trip(theta_mp: float, theta_ms: float) -> None:
    a = P.actuation
    x_p, x_s = act.positions_from_servos(a, theta_mp, theta_ms)
    back = act.servos_from_positions(a, x_p, x_s)
    assert back == pytest.approx((theta_mp, theta_ms), abs=1e-9)


def test_springs_unstretched_along_rigid_motion() -> None:
    # A rigid actuation motion (eq. 4.1: θ_mp = r_w θ_arp, θ_ms = −r_r r_c θ_ars, nuts on the sheaves)
    # stretches no spring.
    a = P.actuation
    sz = a.s * a.z
    q = np.zeros(act.N_Q)
    q[act.I_ARP], q[act.I_ARS] = 0.3, -0.1
    q[act.I_MP] = a.r_w * 0.3
    q[act.I_MS] = -a.r_r * a.r_c * -0.1
    q[act.I_XP] = sz * 0.3
    q[act.I_XS] = sz * (0.3 - 0.1)
    for spring in act.springs(P):
        assert spring.row @ q == pytest.approx(0.0, abs=1e-12), spring.name


def test_kinetic_energy_is_sum_over_bodies() -> None:
    rng = np.random.default_rng(3)
    qd = rng.normal(size=act.N_Q)
    M = act.mass_matrix(P)
    by_body = sum(0.5 * b.inertia * float(b.row @ qd) ** 2 for b in act.bodies(P))
    assert 0.5 * qd @ M @ qd == pytest.approx(by_body, rel=1e-12)
