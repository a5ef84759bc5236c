"""Batch runner: plant core + CVT component controller + a source, no ROS (SPEC §2, api.md §3–4).

:func:`run_scenario` (``empact batch``, :mod:`empact_ws.cli.batch`) runs every case of a scenario
(:mod:`empact_ws.scenario`) at 1 kHz in the lockstep order of :mod:`empact_msgs_py.protocols` (measurement t_k →
source, K1, K2, K3 answer with stamp t_k → plant integrates to t_{k+1}), records a RunLog
(:mod:`empact_msgs_py.runlog`), and writes a JSON summary and a PNG figure per case (:mod:`empact_ws.analysis`:
:func:`~empact_ws.analysis.rig.summarize` for a rig script, :func:`~empact_ws.analysis.cycle.summarize` for a
drive cycle).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from empact_control.component import ComponentController
from empact_control.config import ControllerConfig
from empact_msgs_py.lockstep import period_ns
from empact_msgs_py.runlog import Recorder, RunLog
from empact_msgs_py.strict_json import dumps as json_dumps
from empact_msgs_py.topics import GROUND_TRUTH, MEASUREMENT, RATIO_COMMAND, SLIP_COMMAND, VELOCITY_COMMAND
from empact_msgs_py.types import PrimaryServoCommand, SecondaryServoCommand
from empact_plant.errors import SimulationError
from empact_plant.linear import OperatingPoint
from empact_plant.model import Plant, PlantCommand
from empact_plant.params import PlantParams, load_params, params_problem
from empact_plant.settle import settle_at_slip_ref
from empact_ws.analysis import cycle
from empact_ws.analysis.plots import plot_case
from empact_ws.analysis.rig import summarize
from empact_ws.bag import write_runlog
from empact_ws.errors import ConfigError, EmpactError, ScenarioError
from empact_ws.scenario import check_duration, load_scenario
from empact_ws.scenario.sources import OUTPUT_TOPICS, SourceOutputs, make_source

__all__ = ["PreparedCase", "prepare_case", "run_case", "run_scenario"]


@dataclass(slots=True)
class PreparedCase:
    """A case ready to run: the settled plant, its source, the controller and how it starts.

    ``initial`` is the operating point the plant was settled at, with ``T_ms: auto`` resolved, so a
    plant node in another process settles to the very same state; ``hold`` is the command that holds
    it (the controllers start from its torques, bumplessly).
    """

    plant: Plant
    source: Any
    """The case's source (a :class:`~empact_msgs_py.protocols.Source`; rig scripts also have ``phases``)."""
    controller: ComponentController
    cfg: ControllerConfig
    initial: dict[str, Any]
    hold: PlantCommand
    duration_s: float | None


def prepare_case(params: PlantParams, case: Mapping[str, Any], *, seed: int = 0) -> PreparedCase:
    """Build and settle everything a case needs (shared by the batch runner and ``empact run``)."""
    name = case["name"]
    try:
        cfg = ControllerConfig.from_mapping(case.get("controller") or {})
    except (TypeError, ValueError) as exc:  # the control package's ConfigError is a ValueError
        raise ScenarioError(f"case {name}: {_keyed(exc, 'controller')}") from None
    try:
        source = make_source(params, case)
    except EmpactError:
        raise
    except (TypeError, ValueError, KeyError) as exc:  # the packages' parameter errors are ValueErrors
        raise ScenarioError(f"case {name}: {_keyed(exc, 'source')}") from None
    controller = ComponentController(params, cfg)
    plant = Plant(params, seed=seed)
    init = dict(case["initial"])
    try:
        if init.get("T_ms") == "auto":
            hold, init["T_ms"] = settle_at_slip_ref(plant, init, _slip_reference(source))
        else:
            hold = plant.settle(OperatingPoint(**init))
    except SimulationError as exc:  # no clamping carries the initial load
        raise ScenarioError(str(exc)) from None
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"case {case['name']}: bad initial operating point {init}: {exc}") from None
    source.reset()
    controller.reset()
    controller.preset(hold.T_mp, hold.T_ms)
    duration = case.get("duration_s")
    return PreparedCase(plant=plant, source=source, controller=controller, cfg=cfg, initial=init, hold=hold,
                        duration_s=None if duration is None else float(duration))


def _keyed(exc: BaseException, section: str) -> str:
    """The message of an error about a key of scenario section ``section`` as ``<key> = <value>: <problem>``,
    the key written as the scenario spells it (``controller.k1_gain``, ``source.ratio[0]``).

    The packages' parameter errors carry ``name``, ``value`` and ``problem`` and prefix their message with
    what they are about ("controller parameter", "strategy parameter"): in a scenario the key says that already.
    """
    name, value, problem = getattr(exc, "name", None), getattr(exc, "value", None), getattr(exc, "problem", None)
    if not isinstance(name, str) or not isinstance(problem, str):
        text = str(exc)
        return f"{section}: {text}" if text else f"{section}: {type(exc).__name__}"
    key = name if name == section or name.startswith((f"{section}.", f"{section}[")) else f"{section}.{name}"
    return f"{key} = {value!r}: {problem}"


def _governed(case: Mapping[str, Any]) -> Mapping[str, Any]:
    """``case`` with its ``duration_s`` (if any) also as its source's: the run length decides, as in the
    graph runner, and a source whose own ``duration_s`` is shorter keeps producing until the end."""
    duration = case.get("duration_s")
    if duration is None:
        return case
    return {**case, "duration_s": float(duration), "source": {**case["source"], "duration_s": float(duration)}}


def run_case(params: PlantParams, case: Mapping[str, Any], *, seed: int = 0, progress: bool = True,
             label: str = "") -> tuple[RunLog, Any]:
    """Run one case; returns (RunLog, the source object).

    The order is the graph's lockstep order, message for message: at sample t_k the source answers if
    it is due (its outputs held and re-stamped, as the source node publishes them), the controllers
    answer with the references of that sample, the plant applies everything for one period. The
    RunLog holds exactly the messages the graph would record (references and motor commands at the
    source's rate), so a batch run and a recorded graph run compare one to one.

    The case's ``duration_s`` is the run length, as in the graph runner: the source gets it as its own
    ``duration_s`` too, so a source written for a shorter run keeps producing. Without one the run ends
    when the source is done.
    """
    case = _governed(case)
    prep = prepare_case(params, case, seed=seed)
    plant, source, controller = prep.plant, prep.source, prep.controller
    n_max = math.inf if prep.duration_s is None else round(prep.duration_s / plant.dt)
    src_period = period_ns(source.rate_hz, round(plant.dt * 1e9))
    outputs = SourceOutputs(source, tc_lock_initial=bool(prep.initial.get("tc_locked", True)))
    rec = Recorder()
    meas, truth = plant.measure()
    last: dict[str, Any] = {}
    bar = None
    if progress:
        from tqdm import tqdm  # noqa: PLC0415 — tqdm is optional: only a run with a progress bar needs it

        bar = tqdm(total=None if n_max == math.inf else int(n_max), desc=label or case["name"], unit="ms",
                   file=sys.stderr, mininterval=0.5, leave=False)
    add_meas = rec.adder(MEASUREMENT, type(meas))
    add_truth = rec.adder_values(GROUND_TRUTH, type(truth))
    truth_values = plant.truth_values()  # the ground truth is only recorded: no GroundTruth per step
    # the command adders are made after the first source answer: the RunLog keeps the topics' first-message order
    add_c1 = add_c2 = add_c3 = None
    update, step, done, answer = controller.update, plant.step_fields, source.done, outputs.answer
    k = 0
    while k < n_max and not done(meas.stamp_ns):
        add_meas(meas)
        add_truth(meas.stamp_ns, truth_values)
        if meas.stamp_ns % src_period == 0:  # lockstep.is_due, inlined
            for key, value in answer(meas).items():
                last[key] = value
                rec.add(OUTPUT_TOPICS[key], value)
            refs, motor, dist, tc = last["references"], last["motor"], last["disturbance"], last["tc"]
        c1, c2, c3 = update(meas, refs)
        if add_c1 is None or add_c2 is None or add_c3 is None:
            add_c1 = rec.adder(RATIO_COMMAND, PrimaryServoCommand)
            add_c2 = rec.adder(VELOCITY_COMMAND, SecondaryServoCommand)
            add_c3 = rec.adder(SLIP_COMMAND, SecondaryServoCommand)
        add_c1(c1)
        add_c2(c2)
        add_c3(c3)
        # the fields of PlantCommand(T_mp=c1.T, T_ms=c2.T + c3.T, T_S1=motor.T_S1, ...), no object per step
        meas, truth_values = step(c1.T, c2.T + c3.T, motor.T_S1, motor.T_S2, tc.lock, dist.p1, dist.p2, dist.T_load)
        k += 1
        if bar is not None and k % 250 == 0:
            bar.update(250)
    if bar is not None:
        bar.close()
    if k == 0:
        raise ScenarioError(f"case {case['name']}: the source is done at t = 0 s, nothing ran "
                            "(give the case a duration_s)")
    return rec.log(), source


def _slip_reference(source: Any) -> Callable[[float, float], float]:
    """The source's slip reference ν_ref(r_g, T_p) [-] to settle the plant at; 1 % for a source without one."""
    if hasattr(source, "nu_ref"):
        return lambda r_g, T_p: float(source.nu_ref(r_g, T_p))
    return lambda r_g, T_p: 0.01


def run_scenario(name: str, out_dir: Path | None = None, *, progress: bool = True,
                 cases: list[str] | None = None, duration_s: float | None = None,
                 bag: Path | None = None) -> dict[str, Any]:
    """Run every case of a scenario; write summary.json and one PNG per case to ``out_dir`` if given.

    Drive cycles are summarized by :func:`empact_ws.analysis.cycle.summarize` (speed tracking, engine
    torque, servo powers, …), rig scripts by :func:`empact_ws.analysis.rig.summarize` (slip peaks, recovery,
    tracking, power).
    ``duration_s`` is every case's run length (its own ``duration_s`` and its source's are replaced, as
    ``empact run --duration`` does); ``bag`` also writes each case's RunLog as a bag (``<bag>`` for one
    case, ``<bag>/<case>`` for several) that ``empact analyze`` reads like a graph run's; an existing bag
    is refused before anything runs.
    """
    duration_s = check_duration(duration_s, "duration_s", ConfigError)
    scenario = load_scenario(name)
    try:
        params = load_params(scenario["config"])
    except EmpactError:
        raise
    except Exception as exc:  # the plant's ParameterError is not an EmpactError
        raise ConfigError(f"scenario file {scenario['path']}: config = {scenario['config']!r}: "
                          f"{params_problem(exc)}") from None
    result: dict[str, Any] = {"scenario": scenario["name"], "description": scenario.get("description", ""),
                              "config": scenario["config"], "cases": {}}
    selected = [c for c in scenario["cases"] if not cases or c["name"] in cases]
    if cases and not selected:
        raise ScenarioError(f"scenario {scenario['name']}: no case {cases}; cases: "
                            f"{[c['name'] for c in scenario['cases']]}")
    bags = {c["name"]: bag if len(selected) == 1 else bag / c["name"] for c in selected} if bag is not None else {}
    for target in bags.values():
        if target.exists():
            raise ConfigError(f"bag {target}: already exists (choose another --bag or remove it)")
    for case in selected:
        case = dict(case)
        if duration_s is not None:
            case["duration_s"] = duration_s
        start = time.monotonic()
        try:
            log, source = run_case(params, case, seed=int(scenario.get("seed") or 0), progress=progress,
                                   label=f"{scenario['name']}/{case['name']}")
        except ScenarioError as exc:
            raise ScenarioError(f"scenario file {scenario['path']}: {exc}") from None
        wall = time.monotonic() - start
        drive_cycle = case["source"].get("kind") == "drive-cycle"
        summary: dict[str, Any]
        if drive_cycle:
            summary = dict(cycle.summarize(log, params))
        else:
            phases = source.phases() if hasattr(source, "phases") else []
            summary = summarize(log, params, phases)
        summary["wall_s"] = wall
        summary["controller"] = case.get("controller") or {}
        result["cases"][case["name"]] = summary
        if out_dir is not None:
            png = out_dir / f"{case['name']}.png"
            if drive_cycle:
                cycle.plot(log, params, png)
            else:
                plot_case(log, params, f"{scenario['name']} / {case['name']}", png)
        if bag is not None:
            write_runlog(bags[case["name"]], log,
                         custom_data={"empact.config": str(scenario["config"]), "empact.scenario": scenario["name"],
                                      "empact.case": case["name"]})
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "summary.json").write_text(json_dumps(result))
    return result
