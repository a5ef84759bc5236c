"""Interaction analysis (eq. 5.23–5.26), equivalent plants, and Figure 5.22 on the direct-actuation variator."""

from __future__ import annotations

import control
import numpy as np
import pytest

from empact_control.ident.design import reference_plant
from empact_control.ident.interaction import (
    complementary_sensitivity,
    equivalent_plants,
    frequency_response,
    input_combination,
    interaction_bound,
    nyquist_encirclements,
    nyquist_interaction_test,
    relative_error_matrix,
    rga,
    rga_lambda11,
    rijnsdorp_kappa,
    spectral_radius,
)

F = np.logspace(-1, 2, 60)


def test_rga_identities_and_the_spectral_radius_bound() -> None:
    g = frequency_response(reference_plant(), F)
    lam = rga(g)
    assert np.allclose(lam[:, 0, 0], rga_lambda11(g))
    assert np.allclose(lam.sum(axis=1), 1.0)  # rows of an RGA sum to one
    # ρ(E) of eq. 5.24 equals |κ|^(1/2) for a 2×2 plant, so eq. 5.25's two forms agree
    assert np.allclose(1.0 / spectral_radius(relative_error_matrix(g)), interaction_bound(g))
    # the P_ω-shaped plant is diagonally dominant (Figure 5.21)
    assert np.max(np.abs(rga_lambda11(g) - 1.0)) < 0.05
    assert np.max(np.abs(rijnsdorp_kappa(g))) < 0.05


def test_nyquist_counts_encirclements() -> None:
    s = control.tf("s")
    f = np.linspace(1e-4, 200.0, 40000)
    assert nyquist_encirclements(frequency_response(4 / (s + 1) ** 3, f)[:, 0, 0]) == 0
    assert nyquist_encirclements(frequency_response(10 / (s + 1) ** 3, f)[:, 0, 0]) == 2  # gain margin is 8


def test_equivalent_plants_match_closing_the_other_loop() -> None:
    p = reference_plant()
    s = control.tf("s")
    k1 = 0.5 * (s / 20 + 1) / (s / 400 + 1)
    k2 = 0.8 * (s + 30) / s / (s / 500 + 1)
    g = frequency_response(p, F)
    k1f = frequency_response(k1, F)[:, 0, 0]
    k2f = frequency_response(k2, F)[:, 0, 0]
    g11, g22 = equivalent_plants(g, k1f, k2f)
    zero = control.ss([], [], [], [[0.0]])
    loop1 = control.feedback(p, control.append(control.ss(k1), zero))
    loop2 = control.feedback(p, control.append(zero, control.ss(k2)))
    assert np.allclose(g22, frequency_response(loop1[1, 1], F)[:, 0, 0], rtol=1e-6)
    assert np.allclose(g11, frequency_response(loop2[0, 0], F)[:, 0, 0], rtol=1e-6)
    h1 = complementary_sensitivity(g[:, 0, 0], k1f)
    assert np.all(np.abs(h1) < 2.0)


def test_nyquist_interaction_test_is_zero_for_weak_coupling() -> None:
    p = reference_plant()
    s = control.tf("s")
    f = np.linspace(1e-3, 500.0, 20000)
    g = frequency_response(p, f)
    k1 = frequency_response(0.5 * (s / 20 + 1) / (s / 400 + 1), f)[:, 0, 0]
    k3 = frequency_response(0.8 * (s + 30) / s / (s / 500 + 1), f)[:, 0, 0]
    h1 = complementary_sensitivity(g[:, 0, 0], k1)
    h2 = complementary_sensitivity(g[:, 1, 1], k3)
    assert nyquist_interaction_test(h1, h2, rijnsdorp_kappa(g)) == 0
    # a strongly coupled plant with the same loops does encircle −1 (κ ≈ 4 at low frequency)
    assert nyquist_interaction_test(h1, h2, 4.0 * np.ones_like(h1)) != 0


@pytest.mark.parametrize("r_g", [0.5, 1.0, 2.0])
def test_direct_actuation_variator_is_not_diagonally_dominant(r_g: float) -> None:
    """Figure 5.22: u = [F_p,act, F_s,act] → λ11 far from 1; [F_p,act − κF_s,act, F_s,act] → λ11 ≈ 1.

    κ is the static force ratio (1 at r_g = 1, where the plain [F_p − F_s, F_s] pairing of §5.5 is
    exact); operating point ω_p = 200 rad/s, T_ms = 0.3 N·m, T_S2 = −50 N·m.
    """
    pytest.importorskip("empact_plant.linear")
    from empact_plant.linear import OperatingPoint, variator_model
    from empact_plant.params import load_params

    v = variator_model(load_params("rig-p2"), OperatingPoint(r_g=r_g, omega_p=200.0, T_ms=0.3, T_load=-50.0))
    g = frequency_response(control.ss(v.A, v.B, v.C, v.D), F)
    assert np.min(np.abs(rga_lambda11(g) - 1.0)) > 0.4
    kappa = float(np.real(-g[0, 0, 1] / g[0, 0, 0]))
    assert np.max(np.abs(rga_lambda11(input_combination(g, kappa)) - 1.0)) < 0.01
    if r_g == 1.0:
        assert kappa == pytest.approx(1.0, abs=1e-3)
        assert np.max(np.abs(rga_lambda11(input_combination(g, 1.0)) - 1.0)) < 0.01
