"""The plant's vectors have names (issue 22): the layouts, the kernel's and the sensors' index constants, the
sensors' writes and the message fields agree."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from empact_msgs_py.layouts import GROUND_TRUTH, MEASUREMENT, Layout, check_constants
from empact_msgs_py.types import Measurement, unchecked
from empact_plant import kernel, layouts, model, sensors
from empact_plant.model import OperatingPoint, Plant
from empact_plant.params import load_params

P = load_params("rig-p2")


def test_generated_blocks_are_current() -> None:
    assert layouts.regenerate(check=True) == []
    assert layouts.main(["--check"]) == 0


@pytest.mark.parametrize("entry", layouts.GENERATED, ids=lambda e: f"{e[0]}:{e[1]}")
def test_index_constants_are_a_permutation_of_the_layout(entry: tuple[str, str, Layout, str]) -> None:
    name, _tag, layout, prefix = entry
    module = {"kernel.py": kernel, "sensors.py": sensors}[name]
    check_constants(vars(module), layout, prefix, layouts.BLOCKS.get(layout.name))
    values = [getattr(module, prefix + s.name.upper()) for s in layout]
    assert values == list(range(len(layout)))  # none duplicated, none missing
    assert getattr(module, prefix + "N") == len(layout)


def test_kernel_slices_follow_the_rotations() -> None:
    for i, r in enumerate(layouts.ROTATIONS.names):
        assert getattr(kernel, f"R_{r.upper()}") == i
        assert layouts.STATE.names[kernel.X_Q + i] == f"theta_{r}"
        assert layouts.STATE.names[kernel.X_V + i] == f"omega_{r}"
    for i, b in enumerate(layouts.BRISTLES.names):
        assert layouts.STATE.names[kernel.X_Z + i] == f"z_{b}"
        assert layouts.AUX.names[kernel.AUX_FRICTION + i] == f"T_f_{b}"
        assert layouts.PARAMETERS.names[kernel.PK_SIG0 + i] == f"sig0_{b}"


def test_each_measurement_field_is_what_its_sensor_reads() -> None:
    """Sense a known state without noise: every named signal lands in the same-named message attribute."""
    plant = Plant(P, seed=0)
    plant.settle(OperatingPoint(r_g=1.0, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    s = plant._sensors
    s.sp[[sensors.SP_JIT, sensors.SP_TN, sensors.SP_DN, sensors.SP_IN]] = 0.0  # no noise, no jitter
    X = plant.X.copy()
    rng = np.random.default_rng(1)
    X[: kernel.X_N] = rng.uniform(1.0, 2.0, kernel.X_N)
    U = np.arange(1.0, kernel.U_N + 1.0) * 0.25
    aux = np.arange(1.0, kernel.AUX_N + 1.0) * 3.0
    out = np.full(len(MEASUREMENT), math.nan)
    sensors.sense(s.sp, X, U, aux, 1e-3, 1e-3, s.prev, s.prev_q, s.motor_hist, s.motor_head, s.hall, s.edge_t,
                  s.edge_n, s.draw(), s.k, out)
    assert np.all(np.isfinite(out))  # every slot written
    meas = unchecked(Measurement, 0, out.tolist())
    fields = {f.name: getattr(meas, f.name) for f in dataclasses.fields(meas) if f.name != "stamp_ns"}
    assert list(fields) == list(MEASUREMENT.names)
    for name in MEASUREMENT.names:
        assert fields[name] == out[getattr(sensors, "M_" + name.upper())]
    # Torques: the true value (no noise) of the same-named signal of the input or the kernel's outputs.
    assert meas.T_mp == pytest.approx(U[kernel.U_T_MP], rel=1e-15)
    assert meas.T_ms == pytest.approx(U[kernel.U_T_MS], rel=1e-15)
    assert (meas.T_p, meas.T_d, meas.T_S1, meas.T_S2) == (aux[kernel.AUX_T_TC], aux[kernel.AUX_T_D],
                                                          aux[kernel.AUX_T_S1], aux[kernel.AUX_T_S2])
    # Angles: the same-named state angle, quantized by its encoder (servos ×4 of 2048 lines, motors 1024)
    # or by its Hall pick-up's teeth (24 / 35).
    for name, counts in (("theta_mp", 4 * 2048), ("theta_ms", 4 * 2048), ("theta_d", 1024), ("theta_l", 1024),
                         ("theta_p", 24), ("theta_s", 35)):
        true = X[getattr(kernel, "X_" + name.upper())]
        step = 2 * math.pi / counts
        assert true - step < fields[name] <= true, name
        assert fields[name] / step == pytest.approx(round(fields[name] / step), abs=1e-6), name


def test_ground_truth_reads_the_same_named_state() -> None:
    plant = Plant(P, seed=0)
    hold = plant.settle(OperatingPoint(r_g=0.9, omega_p=150.0, T_ms=0.2, T_load=-20.0))
    for _ in range(5):
        _, truth = plant.step(hold)
    assert set(model.TRUTH_SOURCES) == set(GROUND_TRUTH.names)
    names = set(GROUND_TRUTH.names)
    for i, name in enumerate(layouts.STATE.names):
        if name in names:  # e.g. x_p, omega_s, theta_arp: the ground truth is that state
            assert getattr(truth, name) == plant.X[i], name
    assert truth.T_worm == plant._aux[kernel.AUX_T_W]
    assert truth.T_chain == plant._aux[kernel.AUX_T_C]
    assert plant.truth_values() == [getattr(truth, n) for n in GROUND_TRUTH.names]
