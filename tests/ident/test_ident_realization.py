"""Impulse / step reconstruction and Kung / Van Helmont realization (eq. 5.3–5.20)."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from empact_control.ident.errors import DataError, OrderError
from empact_control.ident.realization import (
    Method,
    hankel_matrices,
    impulse_from_pulse,
    modal_parameters,
    realize,
    select_order,
    step_from_pulse,
)

DT = 1e-3


def _mimo_plant() -> control.StateSpace:
    s = control.tf("s")
    g = [
        [30.0 / (s**2 + 2 * 0.3 * 60 * s + 60**2) * 60, 0.2 / (0.02 * s + 1)],
        [0.5 / (0.01 * s + 1), 2.0 * 150**2 / (s**2 + 2 * 0.1 * 150 * s + 150**2)],
    ]
    sys = control.tf(
        [[g[i][j].num[0][0] for j in range(2)] for i in range(2)],
        [[g[i][j].den[0][0] for j in range(2)] for i in range(2)],
    )
    return control.sample_system(control.ss(sys), DT, method="zoh")


def _pulse_responses(sysd: control.StateSpace, n: int, l: int, amp: float) -> np.ndarray:
    t = np.arange(n) * DT
    out = np.zeros((n, sysd.noutputs, sysd.ninputs))
    for j in range(sysd.ninputs):
        u = np.zeros((sysd.ninputs, n))
        u[j, :l] = amp
        out[:, :, j] = np.asarray(control.forced_response(sysd, T=t, U=u).outputs).T
    return out


@settings(max_examples=25, deadline=None, derandomize=True)
@given(l=st.integers(1, 30), amp=st.floats(0.1, 5.0))
def test_reconstructions_invert_the_pulse(l: int, amp: float) -> None:
    rng = np.random.default_rng(l)
    h = rng.standard_normal(120)
    u = np.zeros(120)
    u[:l] = amp
    p = np.convolve(h, u)[:120]
    assert np.allclose(impulse_from_pulse(p, pulse_length=l, amplitude=amp)[:, 0, 0], h, atol=1e-9)
    assert np.allclose(step_from_pulse(p, pulse_length=l, amplitude=amp)[:, 0, 0], np.cumsum(h), atol=1e-9)


def test_step_hankel_equals_observability_times_modified_controllability() -> None:
    a = np.array([[0.9, 0.2], [-0.1, 0.7]])
    b = np.array([[1.0], [0.5]])
    c = np.array([[1.0, -1.0]])
    h = np.array([0.0] + [(c @ np.linalg.matrix_power(a, k - 1) @ b).item() for k in range(1, 41)])
    h_e, h_a, h_b, h_c = hankel_matrices(np.cumsum(h), method="step", size=5)
    obs = np.vstack([c @ np.linalg.matrix_power(a, i) for i in range(5)])
    ctr = np.hstack([sum(np.linalg.matrix_power(a, k) for k in range(j + 1)) @ b for j in range(5)])
    assert np.allclose(h_e, obs @ ctr)
    assert np.allclose(h_a, obs @ a @ ctr)
    assert np.allclose(h_b, obs @ b)
    assert np.allclose(h_c, c @ ctr)


@pytest.mark.parametrize("method", ["impulse", "step"])
def test_mimo_realization_recovers_the_plant(method: Method) -> None:
    sysd = _mimo_plant()
    p = _pulse_responses(sysd, 300, 10, 2.0)
    rz = realize(p, pulse_length=10, amplitude=2.0, dt=DT, method=method, hankel_size=60, max_order=12)
    assert rz.order == sysd.nstates
    f = np.logspace(-1, 2.6, 60)
    est = rz.frequency_response(f)
    true = np.moveaxis(np.asarray(sysd(np.exp(1j * 2 * np.pi * f * DT))), -1, 0)
    assert np.max(np.abs(est - true) / (np.abs(true) + 1e-3)) < 1e-6


def test_order_selection_gap_and_threshold() -> None:
    sv = np.array([10.0, 5.0, 4.0, 0.01, 0.009, 0.008])
    assert select_order(sv) == 3
    assert select_order(sv, threshold_db=-20.0) == 3
    assert select_order(sv, threshold_db=-6.5) == 2
    with pytest.raises(OrderError):
        select_order(np.array([1.0]))


def test_modal_parameters_of_a_sampled_oscillator() -> None:
    sysd = control.sample_system(control.ss(control.tf([1.0], [1.0, 2 * 0.1 * 50.0, 2500.0])), DT)
    (mode,) = modal_parameters(np.asarray(sysd.A), DT)
    assert mode.f_n_hz == pytest.approx(50.0 / (2 * np.pi), rel=1e-9)
    assert mode.zeta == pytest.approx(0.1, rel=1e-9)


def test_bad_input_is_rejected() -> None:
    with pytest.raises(DataError, match="pulse_length"):
        step_from_pulse(np.ones(10), pulse_length=0)
    with pytest.raises(DataError, match="hankel size"):
        realize(np.ones(10), pulse_length=2, dt=DT, hankel_size=6)
