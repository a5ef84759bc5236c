"""K1/K3 from files written by `empact design hinf` (config k1_model / k3_model, thesis §6.1.2)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import control
import numpy as np
import pytest

from empact_control.config import ControllerConfig
from empact_control.design import k1_design, k3_design
from empact_control.errors import ConfigError
from empact_control.ident.design import export_controller
from empact_control.loops import loop_figures
from empact_plant.params import load_params

F = np.logspace(-1, 2.5, 50)


def _resp(k: control.StateSpace, f: np.ndarray) -> np.ndarray:
    return np.array([complex(control.evalfr(k, 2j * np.pi * fi)) for fi in f])


@pytest.mark.parametrize("suffix", [".yaml", ".npz"])
def test_exported_controller_replaces_the_manual_design(tmp_path: Path, suffix: str) -> None:
    s = control.tf("s")
    k = control.ss(0.2 * (s / 30 + 1) / (s * (s / 200 + 1)) + 0.01)
    path = export_controller(k, tmp_path / f"k{suffix}")
    cfg = dataclasses.replace(ControllerConfig(), k1_model=str(path), k3_model=str(path))
    np.testing.assert_allclose(k1_design(cfg).freqresp(F), _resp(k, F), rtol=1e-9)
    # K3: the toolkit designs on ν in % with e = r − y; the controller acts on |ν̂| − ν_ref as a fraction
    np.testing.assert_allclose(k3_design(cfg).freqresp(F), -100.0 * _resp(k, F), rtol=1e-9)
    assert k1_design(ControllerConfig()).freqresp(F[:1]) != k1_design(cfg).freqresp(F[:1])


def test_loops_analyse_an_exported_k1(tmp_path: Path) -> None:
    """The same `control loops` figures for a toolkit K1 as for the manual one: here the manual K1 itself,
    exported and loaded back, gives the manual figures."""
    from empact_control.lti import ContinuousDesign

    manual = k1_design(ControllerConfig())
    assert isinstance(manual, ContinuousDesign)
    path = export_controller(control.ss(control.tf(list(manual.num), list(manual.den))), tmp_path / "k1.yaml")
    params = load_params("rig-p2")
    a = loop_figures(params, ControllerConfig(), 1.0)
    b = loop_figures(params, dataclasses.replace(ControllerConfig(), k1_model=str(path)), 1.0)
    for key in ("crossover_hz", "phase_margin_deg"):
        assert b["ratio"][key] == pytest.approx(a["ratio"][key], rel=1e-4)


def test_bad_model_files_are_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such controller file"):
        k1_design(dataclasses.replace(ControllerConfig(), k1_model=str(tmp_path / "none.yaml")))
    bad = tmp_path / "bad.yaml"
    bad.write_text("A_c: [[1.0]]\n")
    with pytest.raises(ConfigError, match="is not a controller exported by"):
        k1_design(dataclasses.replace(ControllerConfig(), k1_model=str(bad)))
    mimo = export_controller(control.ss(np.eye(2) * -1.0, np.eye(2), np.eye(2), np.zeros((2, 2))),
                             tmp_path / "mimo.yaml")
    with pytest.raises(ConfigError, match="must be a SISO controller"):
        k3_design(dataclasses.replace(ControllerConfig(), k3_model=str(mimo)))


def test_a_higher_order_exported_controller_runs_in_the_component(tmp_path: Path) -> None:
    """An order-6 K1 (above the numba kernel's orders 2–3) runs on the numpy path, in the batch runner's
    ComponentController as in the nodes."""
    from empact_control.component import ComponentController

    s = control.tf("s")
    k = control.ss(0.2 * (s / 30 + 1) ** 2 / (s * (s / 200 + 1) * (s / 300 + 1) * (s / 400 + 1) * (s / 500 + 1)
                                               * (s / 600 + 1)))
    assert k.nstates == 6
    path = export_controller(k, tmp_path / "k1.yaml")
    cfg = dataclasses.replace(ControllerConfig(), k1_model=str(path))
    c = ComponentController(load_params("rig-p2"), cfg)
    assert not c.k1.ctrl._fast
    from test_control_component import _meas, _refs

    c.reset()
    c.preset(0.0, 0.2)
    u = [c.update(_meas(i * 1_000_000), _refs(i * 1_000_000, theta_mp_ref=0.1))[0].T for i in range(50)]
    assert all(np.isfinite(u))
    assert u[-1] > 0.0  # a positive ratio error asks for positive primary torque
