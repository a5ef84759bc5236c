"""``empact ident …`` / ``empact design …`` handlers through argparse."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import control
import numpy as np
import pytest
import yaml

from empact_control.ident.cli import register
from empact_control.ident.errors import DataError


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="empact")
    register(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


def test_example_json_has_the_contract_keys(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = _parse(["ident", "example", "--json", "--seeds", "3", "--out", str(tmp_path)])
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    for m in ("impulse", "step"):
        assert set(out[m]) >= {"f_n_hz", "zeta", "dc_gain_db", "max_err_below_10hz", "max_err_above_10hz"}
        assert out[m]["f_n_hz"] == pytest.approx(15.915, rel=0.01)
    assert (tmp_path / "ident_example.png").stat().st_size > 10_000


def test_realize_csv_writes_model_and_bode(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sysd = control.sample_system(control.tf([2.0 * 900.0], [1.0, 2 * 0.2 * 30.0, 900.0]), 1e-3)
    t = np.arange(400) * 1e-3
    u = np.zeros(400)
    u[:5] = 0.5
    y = np.asarray(control.forced_response(sysd, T=t, U=u).outputs)
    csv = tmp_path / "pulse.csv"
    np.savetxt(csv, np.column_stack([t, y]), delimiter=",", header="t,theta_mp", comments="")
    args = _parse(["ident", "realize", str(csv), "--pulse-length", "5", "--amplitude", "0.5",
                   "--hankel-size", "80", "--out", str(tmp_path), "--json"])
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["order"] == 2
    assert out["dc_gain"][0][0] == pytest.approx(2.0, rel=1e-6)
    assert out["modes"][0]["f_n_hz"] == pytest.approx(30.0 / (2 * np.pi), rel=1e-6)
    assert Path(out["figure"]).is_file()
    model = np.load(out["model"])
    assert model["A"].shape == (2, 2)


def test_realize_needs_the_pulse_length(tmp_path: Path) -> None:
    csv = tmp_path / "p.csv"
    np.savetxt(csv, np.column_stack([np.arange(20) * 1e-3, np.ones(20)]), delimiter=",")
    args = _parse(["ident", "realize", str(csv)])
    with pytest.raises(DataError, match="pulse-length"):
        args.func(args)


def test_design_hinf_plant_file_exports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A low-order 2×2 plant in an NPZ (discrete, so the inverse-Tustin path runs) keeps the test fast."""
    s = control.tf("s")
    w = 2 * np.pi
    p = control.combine_tf([[20 / ((s + w * 0.1) * (s / (w * 20) + 1)), 0.05 / (s / (w * 5) + 1) ** 2],
                            [0.02 / (s / (w * 5) + 1) ** 2, 2 / (s / (w * 8) + 1) ** 2]])
    pd = control.sample_system(control.ss(p), 1e-3, method="tustin")
    plant = tmp_path / "plant.npz"
    np.savez(plant, A=pd.A, B=pd.B, C=pd.C, D=pd.D, dt=1e-3)
    args = _parse(["design", "hinf", "--plant", str(plant), "--no-mimo", "--reduce", "4", "999", "--out",
                   str(tmp_path), "--json"])
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert 0.5 < out["gamma"]["K1"] < 1.5
    assert out["order"]["K1"] == 4
    # 999 is above any K3 the synthesis gives: K3 is kept as designed and the summary says so.
    n3 = out["order"]["K3"]
    assert 3 < n3 < 999  # n(G22) + the 3 weight states
    assert out["notes"] == [f"K3 has {n3} states: --reduce 999 keeps it unreduced"]
    assert yaml.safe_load(Path(out["files"]["K3"]).read_text())["meta"]["order"] == n3
    assert Path(out["files"]["K1"]).is_file()
    assert "MIMO" not in out["gamma"]
    bare = _parse(["design", "hinf"])
    with pytest.raises(DataError, match="plant"):
        bare.func(bare)


def test_pulse_then_realize_pipeline(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("empact_control.loops")
    npz = tmp_path / "pulse.npz"
    args = _parse(["ident", "pulse", "--repetitions", "5", "--samples", "300", "--noise", "0", "0",
                   "--out", str(npz)])
    assert args.func(args) == 0
    data = np.load(npz)
    assert data["pulse_response"].shape == (300, 4)
    assert data["raw"].shape == (5, 350, 4)
    capsys.readouterr()
    args = _parse(["ident", "realize", str(npz), "--hankel-size", "100", "--order", "20", "--out",
                   str(tmp_path), "--json"])
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["order"] == 20
    m = np.load(out["model"])
    sysd = control.ss(m["A"], m["B"], m["C"], m["D"], float(m["dt"]))
    u = np.zeros(300)
    u[:10] = 1.5
    y = np.asarray(control.forced_response(sysd, T=np.arange(300) * 1e-3, U=u).outputs).T
    ref = data["pulse_response"]
    assert np.all(np.sqrt(np.mean((y - ref) ** 2, axis=0)) <= 1e-3 * np.abs(ref).max(axis=0) + 1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("compliance", [None, 0.0])
def test_hinf_k3_on_the_implementations_p_omega_closes_stable_loops(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], compliance: float | None
) -> None:
    """§6.1.2 designs checked by `control loops`: a K3 designed on P_ω with the controllers' K3 → K2
    clamping-rate path (the default) gives stable slip loops at LOW, MED and OD; designed on the thesis' P_ω
    (c = 0), the same synthesis is unstable at one or more of those ratios once that path is in the loop."""
    import dataclasses

    from empact_control.config import ControllerConfig
    from empact_control.loops import loop_figures
    from empact_plant.params import load_params

    argv = ["design", "hinf", "--linearized", "1.0", "--reduce", "6", "6", "--no-mimo", "--json",
            "--out", str(tmp_path)]
    if compliance is not None:
        argv += ["--k2-compliance", str(compliance)]
    args = _parse(argv)
    assert args.func(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["gamma"]["K3"] < 1.2
    cfg = dataclasses.replace(ControllerConfig(), k3_model=str(tmp_path / "k3_hinf.yaml"))
    params = load_params("rig-p2")
    stable = [loop_figures(params, cfg, r_g)["slip"]["stable"] for r_g in (0.5, 1.0, 2.0)]
    if compliance is None:
        assert "c = 6 rad/(N·m)" in summary["plant"]
        assert all(stable), stable
    else:
        assert not all(stable), stable


def test_pulse_on_the_nonlinear_plant_core(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`ident pulse --nonlinear`: the same experiment on the batch runner's plant core; its averaged θ_mp
    response to the p1 pulse rises as the linearization's while the worm slides (the first 30 samples) and
    peaks within a factor 0.4–2 of it; afterwards the core's LuGre worm friction sticks where the
    linearization's viscous friction lets K1 pull it back, so the rest of the response is not compared."""
    out = {}
    for name, extra in (("nonlinear", ["--nonlinear"]), ("linear", ["--noise", "0", "0"])):
        npz = tmp_path / f"{name}.npz"
        args = _parse(["ident", "pulse", "--repetitions", "5", "--samples", "300", "--out", str(npz), *extra])
        assert args.func(args) == 0
        assert name.startswith("nonlinear") == ("nonlinear plant core" in capsys.readouterr().out)
        out[name] = np.load(npz)
    assert out["nonlinear"]["raw"].shape == (5, 350, 4)
    a, b = out["nonlinear"]["pulse_response"][:, 2], out["linear"]["pulse_response"][:, 2]
    assert np.corrcoef(a[:30], b[:30])[0, 1] > 0.95
    assert 0.4 < np.max(np.abs(a)) / np.max(np.abs(b)) < 2.0


def test_rig_b4_is_for_the_linearization_only(capsys: pytest.CaptureFixture[str]) -> None:
    args = _parse(["ident", "rig", "--b4", "--nonlinear", "--ratios", "1.0"])
    assert args.func(args) == 2
    assert "--b4" in capsys.readouterr().err


def test_rga_json_reports_the_b4_linearization_too(capsys: pytest.CaptureFixture[str]) -> None:
    args = _parse(["ident", "rga", "--json", "--ratios", "2.0"])
    assert args.func(args) == 0
    s = json.loads(capsys.readouterr().out)["r_g=2"]
    # App. B.4's Δ_x = 0 decouples the variator (Figure 5.21: |λ11| ≈ 1); the true belt gradients do not
    assert s["abs_lambda11_P_omega_B4_below_10hz_min"] > 0.9 > s["abs_lambda11_P_omega_below_10hz_min"]
