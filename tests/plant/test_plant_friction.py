"""Friction (eq. 3.39–3.47): Palmgren units, LuGre bristle update, efficiency levels."""

from __future__ import annotations

import math

import pytest

from empact_plant.friction import efficiency_level, lugre_step, lugre_torque, palmgren_torque, screw_level


def test_palmgren_hand_computed() -> None:
    # d_m = 50 mm, F = 10 kN, f1 = 5e-4: T_l = 5e-4 · 1e4 · 0.05 = 0.25 N·m; at standstill T_v = 160e-7 f0 d_m³ N·mm.
    level = palmgren_torque(1e4, 0.05, 1.5, 5e-4, 8.0, 0.0)
    assert level == pytest.approx(0.25 + 1e-3 * 160e-7 * 1.5 * 50.0**3)
    # Above N ν = 2000 the viscous term follows (N ν)^(2/3) (eq. 3.45).
    w = 1000.0 * 2 * math.pi / 60.0
    T_fast = palmgren_torque(0.0, 0.05, 1.5, 5e-4, 8.0, w)
    assert T_fast == pytest.approx(1e-3 * 1e-7 * 1.5 * (8000.0) ** (2 / 3) * 50.0**3)


def test_efficiency_levels() -> None:
    # eq. 3.47: T_f = T_in (1 − η); driving through it delivers η T_in.
    assert efficiency_level(2.0, 0.75, 0.0) == pytest.approx(0.5)
    # Spindle: with T_in = F s / η the friction is F s (1 − η) / η.
    assert screw_level(1e4, 4.77e-4, 0.9) == pytest.approx(1e4 * 4.77e-4 * 0.1 / 0.9)


def test_lugre_steady_sliding_and_stick() -> None:
    sigma0, g = 100.0, 0.5
    z = 0.0
    for _ in range(2000):
        z = lugre_step(z, 1.0, g, sigma0, 1e-4)
    assert sigma0 * z == pytest.approx(g, rel=1e-6)  # sliding: friction = level (eq. 3.41)
    z2 = lugre_step(z, 0.0, g, sigma0, 1e-3)
    assert z2 == pytest.approx(z)  # stick: the bristle holds
    z3 = lugre_step(0.0, 1e-6, g, sigma0, 1e-3)
    assert z3 == pytest.approx(1e-9, rel=1e-3)  # pre-sliding: ż ≈ u̇
    assert lugre_torque(z, 0.0, 1.0, sigma0, 1.0, 0.01) == pytest.approx(g + 0.01)


def test_lugre_step_never_exceeds_level_however_stiff() -> None:
    z = lugre_step(0.0, 1e3, 1.0, 1e9, 1e-3)
    assert abs(1e9 * z) <= 1.0 + 1e-9
