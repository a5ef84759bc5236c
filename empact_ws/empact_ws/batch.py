"""Batch runner: plant core + CVT component controller + a source, no ROS (SPEC §2, api.md §3–4).

``empact batch <name|file> [--json] [--out DIR]`` runs every case of a scenario at 1 kHz in the
lockstep order of :mod:`empact_msgs_py.protocols` (measurement t_k → source, K1, K2, K3 answer with stamp
t_k → plant integrates to t_{k+1}), records a RunLog (:mod:`empact_msgs_py.runlog`), and writes a JSON
summary and a PNG figure per case (:mod:`empact_ws.analysis`: :func:`~empact_ws.analysis.rig.summarize` for a
rig script, :func:`~empact_ws.analysis.cycle.summarize` for a drive cycle).

Scenario files (``empact_ws/scenarios/<name>.yaml``) follow api.md §3, plus an optional ``cases:``
list; each case overrides ``initial``, ``source`` and ``controller`` key by key and has a ``name``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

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
from empact_plant.params import PlantParams, load_params, params_problem, yaml_problem
from empact_plant.settle import settle_at_slip_ref
from empact_ws.analysis import cycle
from empact_ws.analysis.plots import plot_case
from empact_ws.analysis.rig import summarize
from empact_ws.bag import write_runlog
from empact_ws.errors import ConfigError, EmpactError, ScenarioError
from empact_ws.sources import OUTPUT_TOPICS, SOURCE_KINDS, SourceOutputs, make_source

__all__ = [
    "MAX_DURATION_S",
    "SAMPLE_PERIOD_S",
    "PreparedCase",
    "check_duration",
    "format_case",
    "load_scenario",
    "plot_case",
    "prepare_case",
    "register",
    "run_case",
    "run_scenario",
    "shipped_scenarios",
    "summarize",
]


_TOP_KEYS = ("name", "description", "config", "duration_s", "seed", "initial", "source", "controller", "cases")


# --------------------------------------------------------------------------------------------------
# Scenario files


def scenario_path(name: str) -> Path:
    """The file of scenario ``name`` (shipped name or a path)."""
    p = Path(name)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise ScenarioError(f"scenario file {name}: no such file")
        return p
    shipped = resources.files("empact_ws").joinpath("scenarios", f"{name}.yaml")
    if not shipped.is_file():
        raise ScenarioError(f"scenario {name!r}: unknown; shipped scenarios: {shipped_scenarios()}")
    return Path(str(shipped))


def shipped_scenarios() -> list[str]:
    """The names of the scenarios shipped in ``empact_ws/scenarios``, sorted."""
    folder = resources.files("empact_ws").joinpath("scenarios")
    return sorted(q.name.removesuffix(".yaml") for q in folder.iterdir() if q.name.endswith(".yaml"))


_SECTIONS = ("initial", "source", "controller")
"""The sections a case overrides key by key (each a mapping)."""

SAMPLE_PERIOD_S = 1e-3
"""The sample period of the plant and the controllers [s] (1 kHz, batch and graph alike)."""
MAX_DURATION_S = 1e6
"""Longest run [s]: the range of the plant node's ``duration_s`` parameter."""


def check_duration(value: Any, what: str, error: type[Exception] = ScenarioError) -> float | None:
    """``value`` as a run duration [s], rounded to whole 1 ms samples (``round(duration_s / dt)``, as both
    runners count them); ``None`` stays ``None`` (the source decides). Raises ``error`` naming ``what``
    (a flag or a key) unless it is a finite number of seconds from one sample to :data:`MAX_DURATION_S`.
    The one check of ``empact batch`` and ``empact run`` (:mod:`empact_ws.graph`)."""
    if value is None:
        return None
    given = f"{what} {value!r}" if what.startswith("--") else f"{what} = {value!r}"  # a flag, or a key
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise error(f"{given}: must be a number of seconds")
    if not math.isfinite(value) or not SAMPLE_PERIOD_S <= value <= MAX_DURATION_S:
        raise error(f"{given}: must be finite, at least {SAMPLE_PERIOD_S:g} s (one 1 ms sample) and at most "
                    f"{MAX_DURATION_S:g} s")
    return float(round(value / SAMPLE_PERIOD_S) * SAMPLE_PERIOD_S)


def _check_sections(path: Path, where: str, data: Mapping[str, Any]) -> None:
    for key in _SECTIONS:
        if data.get(key) is not None and not isinstance(data[key], dict):
            raise ScenarioError(f"scenario file {path}: {where}{key} must be a mapping, got {data[key]!r}")


def load_scenario(name: str) -> dict[str, Any]:
    """Read and check a scenario; returns the mapping with ``cases`` expanded (at least one case)."""
    path = scenario_path(name)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"scenario file {yaml_problem(exc, path)}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"scenario file {path}: cannot be read: {exc}") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario file {path}: must be a mapping")
    unknown = sorted(set(data) - set(_TOP_KEYS), key=str)
    if unknown:
        raise ScenarioError(f"scenario file {path}: unknown key {unknown[0]!r}; known: {list(_TOP_KEYS)}")
    for key in ("name", "config", "initial", "source"):
        if key not in data:
            raise ScenarioError(f"scenario file {path}: missing key {key!r}")
    for key in ("name", "config"):
        if not isinstance(data[key], str) or not data[key]:
            raise ScenarioError(f"scenario file {path}: {key} must be a non-empty string, got {data[key]!r}")
    if data.get("description") is not None and not isinstance(data["description"], str):
        raise ScenarioError(f"scenario file {path}: description must be a string, got {data['description']!r}")
    seed = data.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise ScenarioError(f"scenario file {path}: seed = {seed!r}: must be an integer >= 0")
    for key in ("initial", "source"):
        if not isinstance(data[key], dict):
            raise ScenarioError(f"scenario file {path}: {key} must be a mapping, got {data[key]!r}")
    _check_sections(path, "", data)
    if data["source"].get("kind") not in SOURCE_KINDS:
        raise ScenarioError(f"scenario file {path}: source.kind must be one of {sorted(SOURCE_KINDS)}, "
                            f"got {data['source'].get('kind')!r}")
    check_duration(data.get("duration_s"), f"scenario file {path}: duration_s")
    base = {k: data.get(k) for k in _SECTIONS}
    cases_in = data.get("cases") or [{"name": data["name"]}]
    if not isinstance(cases_in, list):
        raise ScenarioError(f"scenario file {path}: cases must be a list of mappings, got {cases_in!r}")
    cases = []
    for i, c in enumerate(cases_in):
        if not isinstance(c, dict) or "name" not in c:
            raise ScenarioError(f"scenario file {path}: cases[{i}] must be a mapping with a name")
        extra = sorted(set(c) - {"name", *_SECTIONS, "duration_s"}, key=str)
        if extra:
            raise ScenarioError(f"scenario file {path}: cases[{i}] has unknown key {extra[0]!r}")
        _check_sections(path, f"cases[{i}].", c)
        duration = c.get("duration_s", data.get("duration_s"))
        check_duration(duration, f"scenario file {path}: cases[{i}].duration_s")
        case: dict[str, Any] = {"name": str(c["name"]), "duration_s": duration}
        for key in _SECTIONS:
            merged = dict(base[key] or {})
            merged.update(c.get(key) or {})
            case[key] = merged
        if case["source"].get("kind") not in SOURCE_KINDS:
            raise ScenarioError(f"scenario file {path}: cases[{i}].source.kind must be one of "
                                f"{sorted(SOURCE_KINDS)}, got {case['source'].get('kind')!r}")
        where = f"cases[{i}].source" if "duration_s" in (c.get("source") or {}) else "source"
        check_duration(case["source"].get("duration_s"), f"scenario file {path}: {where}.duration_s")
        cases.append(case)
    out = dict(data)
    out["cases"] = cases
    out["path"] = str(path)
    return out


# --------------------------------------------------------------------------------------------------
# Running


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


# --------------------------------------------------------------------------------------------------
# CLI


def _cmd_batch(args: argparse.Namespace) -> int:
    duration = check_duration(args.duration, "--duration", ConfigError)
    out = Path(args.out) if args.out else Path("out") / "batch" / Path(args.scenario).stem
    result = run_scenario(args.scenario, out, progress=not args.no_progress, cases=args.case or None,
                          duration_s=duration, bag=Path(args.bag) if args.bag else None)
    if args.json:
        print(json_dumps(result))
        return 0
    print(f"scenario {result['scenario']}: {len(result['cases'])} case(s), written to {out}")
    for name, s in result["cases"].items():
        for line in format_case(name, s):
            print(line)
    return 0


def format_case(name: str, s: Mapping[str, Any]) -> list[str]:
    """The text lines of one case's summary (``empact batch``, and ``empact run`` for a rig script)."""
    if "phases" not in s:  # a drive cycle
        return [f"  {name}: speed within 2 km/h {s['speed_within_2kmh_pct']:.1f} % of the time, engine torque "
                f"p95 {s['engine_torque_p95_Nm']:.0f} N·m, mean P_mp {s['mean_P_mp_W']:.1f} W, mean P_ms "
                f"{s['mean_P_ms_W']:.1f} W, max |e_θmp| {s['max_abs_e_theta_mp_rad']:.2f} rad "
                f"({s['wall_s']:.0f} s wall)"]
    lines = [f"  {name}: slip peak {s['slip_peak'] * 100:.2f} %, max |e_θmp| "
             f"{s['max_abs_e_theta_mp_rad']:.3f} rad, servo power peak {s['P_servo_peak_W']:.0f} W"]
    for p in s["phases"]:
        if p["kind"] == "load":
            back = p["time_back_0p5pct_s"]
            back_text = f"in {back:.3f} s" if math.isfinite(back) else "not by the end of its window"
            lines.append(f"    {p['label']}: peak {p['slip_peak'] * 100:.2f} %, back within 0.5 % {back_text}, "
                         f"below 3 % after {p['time_below_3pct_s']:.3f} s")
        else:
            lines.append(f"    {p['label']}: max |e_θmp| {p['max_abs_e_theta_mp_rad']:.3f} rad, "
                         f"slip peak {p['slip_peak'] * 100:.2f} %, power peak {p['P_servo_peak_W']:.0f} W")
    return lines


def register(subparsers: Any) -> None:
    """Add ``batch <name|file> [--json] [--out DIR] [--case C] [--duration S] [--bag B]``."""
    p = subparsers.add_parser(
        "batch", help="run a scenario with the plant core and controllers (no ROS)",
        description="Run every case of a scenario at 1 kHz with the plant core, K1, K2, K3 and the scenario's "
        "source, in the graph's lockstep order but without ROS; write summary.json (the figures of every case) "
        "and one PNG figure per case to --out.")
    p.add_argument("scenario", help="scenario name (disturbance, shift, shift-rig, switching, ...) or YAML file")
    p.add_argument("--json", action="store_true", help="print the JSON summary on stdout")
    p.add_argument("--out", metavar="DIR", help="output directory: summary.json (every case's figures) and one "
                   "PNG figure per case, <case>.png (default out/batch/<name>)")
    p.add_argument("--case", action="append", help="run only this case (repeatable)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--duration", type=float, metavar="S",
                   help="run every case for S seconds of sim time, as `empact run --duration` does (default: the "
                   "scenario's duration_s, or until its source is done)")
    p.add_argument("--bag", help="also write the run as a bag (one per case under it if several)")
    p.set_defaults(func=_cmd_batch)
