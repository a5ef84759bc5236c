"""Linear model of App. B.4: Table B.1 by spring within 3 %, the §4.1 worm, rigid-body modes, state space sanity."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from empact_plant import actuation as act
from empact_plant.errors import ParameterError
from empact_plant.linear import (
    INPUTS,
    OUTPUTS,
    RATIOS,
    TABLE_B1,
    OperatingPoint,
    calibrate_stiffnesses,
    eigenfrequencies,
    identified_modes,
    linearize,
    mode_energies,
    modes,
    variator_model,
    worm_stiffness_bound,
)
from empact_plant.params import load_params

P = load_params("rig-p2")


@pytest.mark.parametrize("name", ["LOW", "MED", "OD"])
def test_table_b1_modes_1_3_4_5_within_3_percent(name: str) -> None:
    """Each of Table B.1's modes #1, #3, #4, #5 is the model's mode of the same spring (App. B.4, Figure B.1),
    within 3 %."""
    f = identified_modes(P, RATIOS[name])
    for i in (0, 2, 3, 4):
        assert abs(f[i] / TABLE_B1[name][i] - 1.0) <= 0.03, (name, i, f)


def test_worm_at_the_section_4_1_bound() -> None:
    """§4.1: at T_mp = 10 N·m eq. 4.2's sheave position is off by < 2e-5 m; the worm twist alone moves the
    sheave by (T_mp / k_w) s z / r_w, which the shipped worm keeps at the bound."""
    a = P.actuation
    assert P.compliance.k_w == pytest.approx(worm_stiffness_bound(P), rel=1e-3)
    assert 10.0 / P.compliance.k_w * a.s * a.z / a.r_w == pytest.approx(2e-5, rel=1e-3)
    assert worm_stiffness_bound(P) == pytest.approx(25.0, rel=1e-3)


@pytest.mark.xfail(strict=True, reason="Table B.1 #2 (21 Hz, the worm in App. B.4) needs k_w <= 1.58 N·m/rad with the "
                   "servo inertia of Table A.1, against §4.1's bound (>= 25 N·m/rad); the model keeps §4.1, so its "
                   "worm mode lies at 127 Hz. With the 21 Hz worm (calibrate_stiffnesses(fit='identity'): k_w "
                   "0.75 N·m/rad) the twist puts 1.27 % into the slip estimate while shifting and `shift` runs away")
def test_worm_mode_is_table_b1s_21_hz() -> None:
    for name, r_g in RATIOS.items():
        f = identified_modes(P, r_g)
        assert abs(f[1] / TABLE_B1[name][1] - 1.0) <= 0.10, (name, f)


def test_default_calibration_reproduces_the_shipped_stiffnesses() -> None:
    """From the stiffnesses of the earlier sorted-frequency fit, not from the answer."""
    k = calibrate_stiffnesses(_with({"k_w": 4.215, "k_c": 2593.0, "k_b": 1.223e9, "k_tc": 1218.9, "k_d": 14897.0}))
    shipped = {"k_w": P.compliance.k_w, "k_c": P.compliance.k_c, "k_b": P.compliance.k_bp, "k_tc": P.driveline.k_tc,
               "k_d": P.driveline.k_d}
    for name, value in shipped.items():
        assert k[name] == pytest.approx(value, rel=1e-3), name


def test_mode_energies_sum_to_one_and_name_every_spring() -> None:
    for f, share in mode_energies(P, 1.0):
        assert 0.0 < f < 100.0
        assert set(share) == {"worm", "chain", "TC", "driveshaft", "primary thrust bearing",
                              "secondary thrust bearing", "belt"}
        assert sum(share.values()) == pytest.approx(1.0, abs=1e-9)


def _with(k: dict[str, float]) -> Any:
    from dataclasses import replace

    return replace(P, compliance=replace(P.compliance, k_w=k["k_w"], k_c=k["k_c"], k_bp=k["k_b"], k_bs=k["k_b"]),
                   driveline=replace(P.driveline, k_tc=k["k_tc"], k_d=k["k_d"]))


def test_identity_calibration_puts_each_spring_on_its_table_b1_mode() -> None:
    """``fit="identity"`` fits all five Table B.1 modes, the worm's too, by spring: a far softer worm."""
    k = calibrate_stiffnesses(P, fit="identity")
    q = _with(k)
    for name, r_g in RATIOS.items():
        for got, want in zip(identified_modes(q, r_g), TABLE_B1[name], strict=True):
            assert abs(got / want - 1.0) <= 0.03, (name, got, want)
    assert k["k_w"] < 2.0  # a 21 Hz servo-side worm: far below §4.1's bound (the xfail above)


def test_unknown_fit_is_a_parameter_error() -> None:
    with pytest.raises(ParameterError, match="fit"):
        calibrate_stiffnesses(P, fit="best")


def test_mode1_falls_from_low_to_od() -> None:
    # Table B.1: 8.7 -> 7.7 -> 7.3 Hz (the belt's share of the compliance grows with r_g).
    f1 = [modes(P, RATIOS[n])[0] for n in ("LOW", "MED", "OD")]
    assert f1[0] > f1[1] > f1[2]


@pytest.mark.parametrize("r_g", [0.5, 1.0, 2.0])
def test_three_rigid_body_modes_and_three_above_100_hz(r_g: float) -> None:
    f = eigenfrequencies(P, r_g)
    assert np.sum(f < 0.05) == 3
    assert np.sum(f > 100.0) == 3  # the sheave translations on the thrust bearings and the §4.1 worm


def test_mass_matrix_symmetric_positive_definite() -> None:
    M = act.mass_matrix(P)
    assert np.allclose(M, M.T)
    assert np.all(np.linalg.eigvalsh(M) > 0.0)


def test_state_space_shapes_and_stability_on_stable_branch() -> None:
    lm = linearize(P, OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    ss = lm.ss
    assert ss.A.shape == (20, 20)
    assert ss.B.shape == (20, len(INPUTS))
    assert ss.C.shape == (len(OUTPUTS), 20)
    assert lm.c_br > 0.0  # below the traction peak: positive slope (eq. B.8)
    ev = np.linalg.eigvals(ss.A)
    # Rigid-body modes (free driveline rotation and the actuation) stay at 0; none is unstable.
    assert np.max(ev.real) < 1e-6


def test_static_gain_theta_mp_to_x_p() -> None:
    # eq. 4.2: 1 rad of θ_mp = s z / r_w = 0.05 mm of sheave travel.
    a = P.actuation
    x_p, _ = act.positions_from_servos(a, 1.0, 0.0)
    assert x_p == pytest.approx(5e-5, rel=1e-9)


def test_variator_model_forces_at_sheaves() -> None:
    ss = variator_model(P, OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    assert ss.inputs == ("F_p_act", "F_s_act")
    assert ss.outputs == ("x_p", "nu")
    n = ss.A.shape[0] // 2
    assert n == 6
    # A closing primary force moves x_p forward (positive acceleration at the x_p coordinate).
    assert ss.B[n + 1, 0] > 0.0
