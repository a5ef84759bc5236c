"""RigScriptSource: ratio moves at ẋ_p,ref, load events, drive-motor speed PI (§6.3–6.4)."""

from __future__ import annotations

import numpy as np
import pytest

from empact_control.drive_motor import speed_pi_gains
from empact_control.errors import ConfigError
from empact_control.estimator import Estimator
from empact_msgs_py.layouts import MEASUREMENT
from empact_msgs_py.types import Measurement
from empact_plant import geometry
from empact_plant.actuation import servos_from_positions
from empact_plant.params import load_params
from empact_ws.scenario.rig_script import RigScriptSource

P = load_params("rig-p2")


def _meas(stamp_ns: int, r_g: float, omega_p: float) -> Measurement:
    x_p, x_s = (float(v) for v in geometry.positions_from_ratio(P.geometry, r_g))
    th_mp, th_ms = servos_from_positions(P.actuation, x_p, x_s)
    return Measurement(stamp_ns=stamp_ns, **{**dict.fromkeys(MEASUREMENT.names, 0.0), "theta_mp": th_mp,
                                             "theta_ms": th_ms, "omega_p": omega_p, "omega_s": omega_p * r_g,
                                             "omega_d": omega_p, "T_S1": 30.0, "T_S2": -50.0})


def test_ratio_move_and_load_events() -> None:
    src = RigScriptSource.from_config(P, {
        "kind": "rig-script", "omega_p": 200.0, "T_S2": -50.0, "duration_s": 9.0,
        "ratio": [{"t": 0.5, "r_g": 2.0, "x_p_dot": 0.004}],
        "load": [{"t": 1.0, "duration": 0.1, "T": -50.0, "label": "p"}]})
    src.reset()
    xdot, rref, tl = [], [], []
    k = 0
    while not src.done(k * 1_000_000):
        out = src.update(_meas(k * 1_000_000, 0.5, 200.0), None)
        xdot.append(out.references.x_p_dot_ref)
        rref.append(out.references.r_g_ref)
        tl.append(out.disturbance.T_load)
        k += 1
    xdot_a, r_a, tl_a = np.asarray(xdot), np.asarray(rref), np.asarray(tl)
    assert k == 9000
    assert r_a[0] == pytest.approx(0.5, abs=1e-6)
    assert r_a[-1] == pytest.approx(2.0, abs=1e-6)
    # a 4 mm/s ramp through the 3rd-order 5 Hz Butterworth: its rate overshoots by 8.2 % (step response)
    assert 0.004 <= np.max(xdot_a) < 0.004 * 1.09
    assert np.median(xdot_a[1000:4000]) == pytest.approx(0.004, rel=1e-3)
    assert np.all(np.abs(xdot_a[:500]) < 1e-9)
    assert np.sum(tl_a == -50.0) == 100
    # θ_mp,ref is the static reconstruction of r_g,ref
    est = Estimator(P)
    assert est.theta_mp_ref(float(r_a[-1])) == pytest.approx(out.references.theta_mp_ref, abs=1e-3)


def test_speed_pi_gives_about_1hz() -> None:
    k_p, k_i = speed_pi_gains(P, 1.0)
    from empact_control.drive_motor import driveline_inertia

    J = driveline_inertia(P, 1.0)
    w = 2 * np.pi * 1.0
    L = (k_p + k_i / (1j * w)) / (J * 1j * w)
    assert abs(L) == pytest.approx(np.sqrt(1 + 1 / 16), rel=1e-6)  # |L(1 Hz)| ≈ 1: crossover ≈ 1 Hz


def test_bad_scripts_are_rejected_by_name() -> None:
    with pytest.raises(ConfigError, match=r"source\.ratio"):
        RigScriptSource.from_config(P, {"kind": "rig-script", "ratio": [{"t": 1.0, "r_g": 9.0, "x_p_dot": 0.004}]})
    with pytest.raises(ConfigError, match=r"source\.colour"):
        RigScriptSource.from_config(P, {"kind": "rig-script", "colour": "red"})
    with pytest.raises(ConfigError, match="duration"):
        RigScriptSource.from_config(P, {"kind": "rig-script", "load": [{"t": 1.0, "duration": 0.0, "T": -5.0}]})
    with pytest.raises(ConfigError, match=r"source\.slip_ref.*'strategy'"):
        RigScriptSource.from_config(P, {"kind": "rig-script", "slip_ref": "§7.2"})


def test_default_slip_reference_is_the_section_6_3_table() -> None:
    src = RigScriptSource.from_config(P, {"kind": "rig-script"})
    assert [src.nu_ref(r, 30.0) for r in (0.5, 0.75, 1.0, 2.0)] == pytest.approx([0.018, 0.013, 0.008, 0.008])
    assert src.nu_ref(0.5, 0.0) == src.nu_ref(0.5, 200.0) == pytest.approx(0.018)  # the table ignores T_p


def test_strategy_slip_reference_is_the_drive_cycles_one() -> None:
    """``slip_ref: strategy``: the §7.2 reference of the strategy package on this plant, at the drive motor's
    torque command, in the published References too."""
    from empact_strategy.slipref import PlantTraction, SlipReference

    ref = SlipReference(P.geometry, P.actuation.r_s, None, PlantTraction(P.traction))
    src = RigScriptSource.from_config(P, {"kind": "rig-script", "slip_ref": "strategy", "omega_p": 200.0})
    for r_g in (0.5, 1.0, 2.0):
        for T_p in (5.0, 17.0, 40.0, 120.0):
            assert src.nu_ref(r_g, T_p) == ref.reference(r_g, T_p)
            assert src.nu_ref(r_g, -T_p) == ref.reference(r_g, T_p)  # a braking torque needs the same
    # light load lowers it below the table (§7.2: T_ms ≥ 0.1 N·m), high load gives the §6.3 optimum
    assert src.nu_ref(0.5, 17.0) < 0.5 * 0.018
    assert src.nu_ref(0.5, 120.0) == pytest.approx(0.018)
    src.reset()
    out = src.update(_meas(0, 0.5, 200.0), None)
    assert out.references.nu_ref == ref.reference(out.references.r_g_ref, out.motor.T_S1)


def test_strategy_slip_reference_at_no_load_is_zero_and_such_a_rig_still_settles() -> None:
    """§7.2's reference is 0 without load (as on the drive cycles); the batch settle then holds the lowest
    clamping instead of failing to invert eq. 3.24 at ν = 0."""
    from empact_ws.run.batch import prepare_case
    from empact_ws.scenario import load_scenario

    src = RigScriptSource.from_config(P, {"kind": "rig-script", "slip_ref": "strategy"})
    assert src.nu_ref(1.0, 0.0) == 0.0
    base = load_scenario("disturbance")["cases"][1]
    case = {**base, "initial": {**base["initial"], "T_load": 0.0}, "source": {**base["source"], "T_S2": 0.0}}
    prepared = prepare_case(P, case)
    assert abs(prepared.plant.measure()[1].nu) < 1e-3


def test_the_settle_starts_at_a_load_dependent_reference() -> None:
    """The batch settle takes §7.2's reference at the settled drive torque (the rig script's T_p estimate),
    not the §6.3 table: at r_g 0.5 under the disturbance scenario's load 0.77 %, not 1.8 %."""
    from empact_ws.run.batch import prepare_case
    from empact_ws.scenario import load_scenario

    case = load_scenario("disturbance")["cases"][0]
    assert case["name"] == "r_g-0.5"
    assert case["source"]["slip_ref"] == "strategy"
    prepared = prepare_case(P, case)
    meas, truth = prepared.plant.measure()
    ref = prepared.source.nu_ref(0.5, meas.T_S1)
    assert truth.nu == pytest.approx(ref, abs=1e-4)
    assert 0.005 < ref < 0.01


def test_a_source_built_directly_checks_its_slip_table() -> None:
    with pytest.raises(ConfigError, match="needs a table"):
        RigScriptSource(P, omega_p=200.0, T_S2=-50.0, duration_s=1.0, slip_r_g=(), slip_nu=(), moves=(), loads=())
    with pytest.raises(ConfigError, match="match in length"):
        RigScriptSource(P, omega_p=200.0, T_S2=-50.0, duration_s=1.0, slip_r_g=(0.5, 1.0), slip_nu=(0.018,),
                        moves=(), loads=())


@pytest.mark.parametrize(("key", "value"), [("omega_p", -200.0), ("omega_p", 0.0), ("J_eq", -0.1), ("J_eq", 0.0),
                                            ("J_eq", "heavy")])
def test_a_rig_script_refuses_a_backward_primary_and_a_non_physical_inertia(key: str, value: object) -> None:
    with pytest.raises(ConfigError, match=rf"source\.{key}"):
        RigScriptSource.from_config(P, {"kind": "rig-script", key: value})
