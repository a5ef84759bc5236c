"""Closed-loop estimation of S, PS and P = PS·S⁻¹ on a known 2×2 plant and controller (eq. 5.21–5.22)."""

from __future__ import annotations

from typing import Any

import control
import numpy as np
import pytest

from empact_control.ident.closedloop import (
    PulseRecord,
    identify,
    identify_operating_point,
    plant_frequency_response,
)
from empact_control.ident.errors import DataError

DT = 1e-3


def _plant(gain22: float) -> control.StateSpace:
    """A P_ω-like plant: P11 −1 slope with a pole at 20 Hz, P22 two poles at 8 Hz, weak coupling."""
    s = control.tf("s")
    w1, w8 = 2 * np.pi * 20.0, 2 * np.pi * 8.0
    p11 = 40.0 / (s * (s / w1 + 1))
    p12 = 0.5 / (s / w8 + 1)
    p21 = 0.02 / (s / w1 + 1)
    p22 = gain22 / (s / w8 + 1) ** 2
    ct = control.combine_tf([[p11, p12], [p21, p22]])
    return control.sample_system(control.ss(ct), DT, method="zoh")


def _controller() -> control.StateSpace:
    s = control.tf("s")
    k1 = 0.3 * (s / (2 * np.pi * 3) + 1) / (s / (2 * np.pi * 60) + 1)
    k2 = 2.0 * (s + 2 * np.pi * 2) / s / (s / (2 * np.pi * 80) + 1)
    zero = control.tf([0.0], [1.0], 0)
    kc = control.combine_tf([[k1, zero], [zero, k2]])
    return control.sample_system(control.ss(kc), DT, method="tustin")


class LoopRunner:
    """Pulse runner over a discrete closed loop u = p − K y, y = P u, with noise on the records."""

    def __init__(self, noise: float, seed: int = 0) -> None:
        self.noise = noise
        self.rng = np.random.default_rng(seed)
        self.truth: dict[Any, control.StateSpace] = {}

    def __call__(self, op: Any, input_index: int, pulse_length: int, amplitude: float,
                 repetitions: int) -> PulseRecord:
        p = _plant(op)
        k = _controller()
        ap, bp, cp = np.asarray(p.A), np.asarray(p.B), np.asarray(p.C)
        ak, bk, ck, dk = (np.asarray(m) for m in (k.A, k.B, k.C, k.D))
        # u = p − K y, y = C_p x_p (ZOH plant: D_p = 0); states [x_p; x_k]; outputs [u; y] (eq. 5.21)
        c_u = np.hstack([-dk @ cp, -ck])
        a = np.block([[ap + bp @ c_u[:, : ap.shape[0]], bp @ c_u[:, ap.shape[0]:]],
                      [bk @ cp, ak]])
        b = np.vstack([bp, np.zeros((ak.shape[0], 2))])
        c = np.vstack([c_u, np.hstack([cp, np.zeros((2, ak.shape[0]))])])
        d = np.vstack([np.eye(2), np.zeros((2, 2))])
        stacked = control.ss(a, b, c, d, DT)
        self.truth[op] = p
        n, n_pre = 500, 20
        t = np.arange(n) * DT
        u = np.zeros((2, n))
        u[input_index, n_pre:n_pre + pulse_length] = amplitude
        y = np.asarray(control.forced_response(stacked, T=t, U=u).outputs).T
        reps = y[None] + self.noise * self.rng.standard_normal((repetitions, n, 4))
        return PulseRecord(responses=reps, dt=DT, pulse_length=pulse_length, amplitude=amplitude, n_pre=n_pre)


def test_plant_is_recovered_from_closed_loop_pulses() -> None:
    """Noise 1e-4 on every record (20 repetitions): diagonal elements within 1 % / 5 % over 1–100 Hz."""
    runner = LoopRunner(noise=1e-4)
    model = identify_operating_point(
        runner, 1.0, pulse_length=10, amplitude=1.0, repetitions=20, hankel_size=120, max_order=30
    )
    f = np.logspace(0, 2, 40)
    s_f, ps_f, p_f = model.responses(f)
    truth = np.moveaxis(np.asarray(runner.truth[1.0](np.exp(1j * 2 * np.pi * f * DT))), -1, 0)
    rel = np.abs(p_f - truth) / np.abs(truth)
    assert np.max(rel[:, 0, 0]) < 0.01  # P11
    assert np.max(rel[:, 1, 1]) < 0.05  # P22
    assert np.allclose(plant_frequency_response(s_f, ps_f), p_f, rtol=1e-6, atol=1e-9)
    assert np.allclose(model.h.D[:2], np.eye(2), atol=1e-3)  # S(∞) = I: strictly proper plant


def test_identify_runs_steps_over_operating_points() -> None:
    runner = LoopRunner(noise=0.0)
    out = identify({"step1": runner}, [0.5, 2.0], pulse_length=10, repetitions=2, hankel_size=80,
                   threshold_db=-80.0)
    assert list(out) == ["step1"]
    f = np.array([2.0, 8.0])
    g = [np.abs(m.responses(f)[2][:, 1, 1]) for m in out["step1"]]
    assert g[1] / g[0] == pytest.approx(4.0, rel=0.01)  # P22 gain scales with the operating point
    with pytest.raises(DataError, match="identification step"):
        identify({"step9": runner}, [1.0])
