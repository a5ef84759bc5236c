"""Bring up the whole graph for a scenario: plant, K1, K2, K3, the scenario's source, the recorder.

The source of a drive cycle runs as two nodes, ``driver`` (:mod:`empact_strategy.nodes.driver_node`:
motor commands, driver signals and the — zero — disturbance) and ``strategy``
(:mod:`empact_strategy.nodes.strategy_node`: references and TC command); a rig script runs as one
``scenario`` node and a recording replayed by ``empact replay --rerun`` as one node named after the
recorded source (:class:`~empact_ws.nodes.source_node.SourceNode`).

In one process by default (every node on one executor, deterministic in lockstep), or one process per
node over DDS (``processes=True``), which is how the graph spreads over several machines. Either way
the plant drives the clock: in lockstep it publishes sample k, waits for every due answer, steps.
"""

from __future__ import annotations

import math
import os
import secrets
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
import yaml

from empact_control.nodes import ratio_controller, slip_controller, velocity_controller
from empact_msgs_py import ros
from empact_msgs_py.cdr import header_stamp_ns
from empact_msgs_py.errors import MessageError
from empact_msgs_py.executor import make_executor
from empact_msgs_py.topics import (
    DIAGNOSTICS,
    DISTURBANCE,
    GROUND_TRUTH,
    MEASUREMENT,
    MOTOR_COMMAND,
    RATIO_COMMAND,
    SLIP_COMMAND,
    TC_COMMAND,
    VELOCITY_COMMAND,
)
from empact_msgs_py.types import Diagnostics
from empact_plant.nodes.plant_node import PlantNode
from empact_plant.params import load_params
from empact_strategy.nodes.driver_node import DriverNode
from empact_strategy.nodes.strategy_node import StrategyNode
from empact_ws.bag import bag_info, mcap_path, recover
from empact_ws.errors import BagError, ConfigError, EmpactError, ScenarioError
from empact_ws.nodes.recorder_node import RecorderNode
from empact_ws.nodes.source_node import SourceNode
from empact_ws.run.batch import prepare_case
from empact_ws.scenario import check_duration, load_scenario

__all__ = ["GraphOptions", "GraphResult", "run_graph", "scenario_case"]

FREE_RUN_STALE_S = 0.1
"""Wall time without a measurement after which a free-running controller node goes safe [s]."""
MAX_LOCKSTEP_TIMEOUT_S = 1800.0
"""Longest ``--lockstep-timeout`` [s]: the controllers' ``stale_after_s`` (2 × it in lockstep) is at most 3600 s."""

CONTROLLERS = {
    "ratio_controller": ("empact_control.nodes.ratio_controller", RATIO_COMMAND),
    "velocity_controller": ("empact_control.nodes.velocity_controller", VELOCITY_COMMAND),
    "slip_controller": ("empact_control.nodes.slip_controller", SLIP_COMMAND),
}
SPLIT_SOURCE = ("driver", "strategy")
"""The nodes that run a drive cycle's source (``empact_strategy.nodes.<name>_node``)."""


FREE_RUN_TIMER_SPIN_US = 600.0
"""Free-run default of :attr:`GraphOptions.timer_spin_us` [µs] (measured, bench/bench_freerun.py --graph on
the 2-core CI machine: the p99 lateness of a bare 1 ms sleep is ~0.18-0.2 ms, so the blocking wait must end
earlier than that; p99 period error 0.30 ms with 0, 0.23 with 300, 0.17-0.23 with 600, 0.16-0.22 with 1000 µs
(run-to-run noise of the VM); the spinning thread polls for the last 0.6 ms of each idle millisecond)."""


def timer_spin_us(opts: GraphOptions) -> float:
    """The executor's busy-wait margin [µs] for ``opts``: the one asked for, else
    :data:`FREE_RUN_TIMER_SPIN_US` in free-run on the lean executor (in one process or in the node processes
    of ``--processes``) and 0 otherwise (rclpy's executors have no margin:
    :func:`empact_msgs_py.executor.make_executor` refuses one for them)."""
    lean = opts.executor == "lean"
    if opts.timer_spin_us is not None:
        if opts.timer_spin_us and not lean:
            raise ConfigError(f"--timer-spin-us {opts.timer_spin_us:g}: needs the lean executor, not {opts.executor!r}")
        return float(opts.timer_spin_us)
    return FREE_RUN_TIMER_SPIN_US if lean and not opts.lockstep else 0.0


@dataclass(frozen=True, slots=True)
class GraphOptions:
    """What ``empact run`` was asked for."""

    scenario: str
    case: str | None = None
    config: str | None = None
    bag: Path | None = None
    duration_s: float | None = None
    seed: int | None = None
    lockstep: bool = True
    processes: bool = False
    executor: str = "lean"
    """The executor kind (:data:`empact_msgs_py.executor.EXECUTOR_KINDS`); only ``lean`` keeps a second run on the
    domain out."""
    timer_spin_us: float | None = None
    """Busy-wait margin of the lean executor before a timer is due [µs] (see ``LeanExecutor``); ``None``:
    :data:`FREE_RUN_TIMER_SPIN_US` in free-run, 0 in lockstep (no timer is on the lockstep path)."""
    domain_id: int | None = None
    discovery: str = "localhost"
    progress: bool = True
    lockstep_timeout_s: float = 30.0
    # Replay hook (empact_ws.run.replay, `empact replay --rerun`); in-process runs only.
    source: Any = None
    """A ready-made Source answering instead of the scenario's (the case still gives the initial point)."""
    controller: dict[str, Any] | None = None
    """Controller parameters merged over the case's ``controller:`` mapping."""
    input_policy: str = "hold"
    """What a node does with a rejected input message of a new sample: ``hold`` (the last good value, counted
    and reported on /diagnostics) or ``stop`` (the run ends with one line naming topic and sender; lockstep)."""
    run_id: str | None = None
    """The run's tag: every node runs in the namespace ``/empact_run_<run_id>`` and takes input only from
    its own namespace, so a second graph on the same domain is kept out (``None``: random 8 hex digits)."""


@dataclass(slots=True)
class GraphResult:
    """What a run did."""

    bag: Path | None
    sim_s: float
    wall_s: float
    samples: int
    recorded: dict[str, int] = field(default_factory=dict)
    """Messages recorded per topic."""
    interrupted: bool = False
    """Whether Ctrl-C or SIGTERM stopped the run before its duration (the bag is valid, but shorter)."""
    signal: int = 0
    """The signal that stopped the run (``signal.SIGINT`` or ``signal.SIGTERM``; 0 when it ran to its end)."""
    samples_skipped: int | None = None
    """Free-run: the 1 ms periods in which the plant could not step (None in lockstep, or not known)."""
    kept_out: str = ""
    """Messages of another graph on the domain that the recorder kept out of the bag ('' = none; in-process)."""

    @property
    def real_time_factor(self) -> float:
        """Sim time per wall time."""
        return self.sim_s / self.wall_s if self.wall_s > 0 else float("inf")


def scenario_case(opts: GraphOptions) -> tuple[dict[str, Any], dict[str, Any]]:
    """The scenario (as :func:`empact_ws.scenario.load_scenario` expands it) and the case ``opts`` select."""
    scenario = load_scenario(opts.scenario)
    cases = {c["name"]: c for c in scenario["cases"]}
    name = opts.case or scenario["cases"][0]["name"]
    if name not in cases:
        raise ScenarioError(f"scenario {scenario['name']}: no case {name!r}; cases: {sorted(cases)}")
    return scenario, cases[name]


def _durations(opts: GraphOptions, case: dict[str, Any]) -> float | None:
    """The run's duration [s] if the command line or the scenario gives one, as the batch runner takes it
    (:func:`empact_ws.scenario.check_duration`; the scenario file's were checked when it was loaded)."""
    if opts.duration_s is not None:
        return check_duration(opts.duration_s, "--duration", ConfigError)
    return check_duration(case.get("duration_s"), f"case {case['name']}: duration_s")


def _environment(opts: GraphOptions) -> None:
    timer_spin_us(opts)  # refuse a margin the executor cannot have before anything is brought up
    if opts.discovery not in ("localhost", "subnet"):
        raise ConfigError(f"--discovery {opts.discovery!r}: must be 'localhost' or 'subnet'")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = opts.discovery.upper()
    os.environ.pop("ROS_LOCALHOST_ONLY", None)
    if opts.domain_id is not None:
        if not 0 <= opts.domain_id <= 232:
            raise ConfigError(f"--domain {opts.domain_id}: must be 0..232")
        os.environ["ROS_DOMAIN_ID"] = str(opts.domain_id)


def _plan(opts: GraphOptions) -> dict[str, Any]:
    """Everything the nodes need, as plain values (shared by both bring-up modes)."""
    scenario, case = scenario_case(opts)
    timeout = opts.lockstep_timeout_s
    if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and 0.0 < timeout <= MAX_LOCKSTEP_TIMEOUT_S):
        raise ConfigError(f"--lockstep-timeout {timeout!r}: must be more than 0 and at most "
                          f"{MAX_LOCKSTEP_TIMEOUT_S:g} s (the controllers go safe after twice it, at most 3600 s)")
    duration = _durations(opts, case)
    case = {**case, "duration_s": duration}  # checked, rounded to whole samples (as the batch runner counts)
    if opts.controller:  # replay hook
        case = {**case, "controller": {**(case.get("controller") or {}), **opts.controller}}
    if opts.source is not None and opts.processes:  # replay hook
        raise ConfigError("a ready-made source (replay --rerun) runs in one process only, not with --processes")
    config = opts.config or scenario["config"]
    params = load_params(config)
    seed = opts.seed if opts.seed is not None else int(scenario.get("seed") or 0)
    prep = prepare_case(params, case, seed=seed)
    source = prep.source if opts.source is None else opts.source  # replay hook
    if duration is None:  # the source's own length, as the batch runner runs until the source is done
        duration = getattr(source, "duration", None)
    if duration is None or not duration > 0:
        raise ScenarioError(f"scenario {scenario['name']}: no duration (give --duration)")
    answers = [f"{t}@1000" for _, t in CONTROLLERS.values()]
    # from the source node, or for a drive cycle: motor command and (zero) disturbance from the driver,
    # TC command from the strategy
    answers += [f"{t}@{source.rate_hz:g}" for t in (MOTOR_COMMAND, TC_COMMAND, DISTURBANCE)]
    drive_cycle = case["source"].get("kind") == "drive-cycle"
    source_nodes = SPLIT_SOURCE if drive_cycle and opts.source is None else (
        "driver" if drive_cycle else "scenario",)
    plant = {
        "config": str(config), "seed": seed, "mode": "lockstep" if opts.lockstep else "free-run",
        "answers": answers, "duration_s": float(duration), "lockstep_timeout_s": float(opts.lockstep_timeout_s),
        # controllers, source node(s), recorder (and the run monitor of --processes)
        "min_subscribers": len(CONTROLLERS) + len(source_nodes) + 1 + (1 if opts.processes else 0),
        # Over DDS between processes, endpoints match a little after they appear in the graph.
        "start_delay_s": 1.0 if opts.processes else 0.0,
        "initial": yaml.safe_dump(dict(prep.initial), default_flow_style=True).strip(),
        "input_policy": opts.input_policy,
    }
    presets = {"ratio_controller": float(prep.hold.T_mp), "velocity_controller": 0.0,
               "slip_controller": float(prep.hold.T_ms)}
    if opts.input_policy not in ("hold", "stop"):
        raise ConfigError(f"--input-policy {opts.input_policy!r}: must be 'hold' or 'stop'")
    run_id = opts.run_id if opts.run_id is not None else secrets.token_hex(4)
    if not run_id or not all(c.isalnum() or c == "_" for c in run_id):
        raise ConfigError(f"--run-id {run_id!r}: letters, digits and '_' only")
    return {"scenario": scenario, "case": case, "config": str(config), "params": params, "source": source,
            "run_id": run_id, "namespace": f"/empact_run_{run_id}",
            "prepared": prep, "plant": plant, "presets": presets, "duration": float(duration),
            # In lockstep the plant's own timeout catches a stall; the controllers go safe only when it is dead.
            # In free-run 0.1 s (100 samples): the watchdog_periods x dt = 5 ms floor tripped ~90 times in 8 s
            # on DDS latency between --processes nodes, each trip answering samples with the safe torque.
            "stale_after_s": 2.0 * float(opts.lockstep_timeout_s) if opts.lockstep else FREE_RUN_STALE_S,
            "controller": dict(case.get("controller") or {}),
            "source_nodes": source_nodes}


def _controller_params_file(plan: dict[str, Any], workdir: Path) -> str:
    if not plan["controller"]:
        return ""
    path = workdir / "controller.yaml"
    path.write_text(yaml.safe_dump(plan["controller"]))
    return str(path)


def _bag_path(opts: GraphOptions, plan: dict[str, Any]) -> Path:
    if opts.bag is not None:
        bag = Path(opts.bag)
    else:
        bag = Path("bags") / f"{plan['scenario']['name']}_{time.strftime('%Y%m%d_%H%M%S')}"
    if bag.exists():
        raise ConfigError(f"bag {bag}: already exists (choose another --bag or remove it)")
    bag.parent.mkdir(parents=True, exist_ok=True)
    return bag


class _Progress:
    def __init__(self, enabled: bool, duration: float, label: str) -> None:
        self.bar = None
        self.start = time.monotonic()
        if enabled:
            from tqdm import tqdm  # noqa: PLC0415 — tqdm is optional: only a run with a progress bar needs it

            self.bar = tqdm(total=round(duration, 3), desc=label, unit="s sim", file=sys.stderr, mininterval=0.5,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s sim "
                                       "[{elapsed}<{remaining}{postfix}]")
        self.shown = 0.0

    def update(self, sim_s: float) -> None:
        if self.bar is None or sim_s - self.shown < 0.25:
            return
        self.bar.update(sim_s - self.shown)
        self.shown = sim_s
        wall = time.monotonic() - self.start
        self.bar.set_postfix_str(f"RTF {sim_s / wall:.2f}" if wall > 0 else "", refresh=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class _Stopped:
    """Which signal asked the run to stop (0: none yet), and whether the handler raises at once."""

    signum: int = 0
    raising: bool = True
    """False while the in-process graph spins: a KeyboardInterrupt inside a callback could cut a sample
    short (its measurement published, its ground truth not); the spin loop checks ``signum`` instead."""


@contextmanager
def _sigterm_as_interrupt() -> Iterator[type[_Stopped]]:
    """SIGTERM stops a run as Ctrl-C does (KeyboardInterrupt in the main thread), so the bag is closed, the
    node processes are stopped and the temporary directory is removed; the signal is kept for the exit code."""
    _Stopped.signum = 0
    _Stopped.raising = True
    previous_int = signal.getsignal(signal.SIGINT)
    previous_term = signal.getsignal(signal.SIGTERM)

    def on_signal(signum: int, _frame: Any) -> None:
        if _Stopped.signum:
            return  # already stopping: a second signal must not cut the clean-up short
        _Stopped.signum = signum
        if _Stopped.raising:
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        yield _Stopped
    finally:
        signal.signal(signal.SIGINT, previous_int)
        signal.signal(signal.SIGTERM, previous_term)


def run_graph(opts: GraphOptions) -> GraphResult:
    """Run the scenario through the graph and record it; Ctrl-C or SIGTERM stops cleanly with a valid bag."""
    _environment(opts)
    plan = _plan(opts)
    bag = _bag_path(opts, plan)
    with _sigterm_as_interrupt() as stopped, tempfile.TemporaryDirectory(prefix="empact_run_") as tmp:
        if opts.processes:
            result = _run_processes(opts, plan, bag, Path(tmp))
        else:
            result = _run_in_process(opts, plan, bag, Path(tmp))
        if result.interrupted:
            result.signal = stopped.signum or int(signal.SIGINT)
        return result


def _run_in_process(opts: GraphOptions, plan: dict[str, Any], bag: Path, workdir: Path) -> GraphResult:
    context = rclpy.Context()
    domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    rclpy.init(context=context, domain_id=domain)
    nodes: list[Any] = []
    recorder = None
    progress = _Progress(opts.progress, plan["duration"], plan["scenario"]["name"])
    start = time.monotonic()
    plant = None
    interrupted = False
    try:
        cfg_file = _controller_params_file(plan, workdir)
        ns = plan["namespace"]
        recorder = RecorderNode(bag=bag, context=context, namespace=ns,
                                custom_data={"empact.config": plan["config"],
                                             "empact.scenario": plan["scenario"]["name"],
                                             "empact.case": plan["case"]["name"],
                                             "empact.seed": str(plan["plant"]["seed"]),
                                             "empact.run_id": plan["run_id"]})
        nodes.append(recorder)
        rate = plan["source"].rate_hz
        for name, make in (("ratio_controller", ratio_controller.make_node),
                           ("velocity_controller", velocity_controller.make_node),
                           ("slip_controller", slip_controller.make_node)):
            nodes.append(make(context, namespace=ns, input_policy=opts.input_policy, config=plan["config"],
                              controller_params=cfg_file,
                              references_rate_hz=float(rate), preset_T=plan["presets"][name],
                              stale_after_s=plan["stale_after_s"]))
        if plan["source_nodes"] == SPLIT_SOURCE:
            nodes.append(DriverNode(plan["source"].driver_core, context, namespace=ns,
                                    input_policy=opts.input_policy))
            nodes.append(StrategyNode(plan["source"].strategy_core, context, namespace=ns,
                                      input_policy=opts.input_policy))
        else:
            nodes.append(SourceNode(plan["source_nodes"][0], plan["source"], context, namespace=ns,
                                    input_policy=opts.input_policy,
                                    tc_lock_initial=bool(plan["case"]["initial"].get("tc_locked", True))))
        plant = PlantNode(context, plant=plan["prepared"].plant, namespace=ns, **plan["plant"])
        nodes.append(plant)
        executor = make_executor(opts.executor, context, timer_spin_us=timer_spin_us(opts))
        for n in nodes:
            executor.add_node(n)
        try:
            _Stopped.raising = False
            if _Stopped.signum:
                raise KeyboardInterrupt
            while not plant.finished:
                executor.spin_once(timeout_sec=0.1)
                progress.update(plant.runner.plant.t_ns * 1e-9)
                if recorder.error is not None:  # the bag cannot be written (a full disk): the run stops here
                    raise recorder.error
                if _Stopped.signum:
                    raise KeyboardInterrupt
            _drain(executor, recorder, plant.runner.samples_published)
        except KeyboardInterrupt:
            interrupted = True
            print("empact run: interrupted; closing the bag", file=sys.stderr)
        finally:
            _Stopped.raising = True
            executor.shutdown(timeout_sec=1.0)
    finally:
        progress.close()
        wall = time.monotonic() - start
        recorded: dict[str, int] = {}
        kept_out = ""
        if recorder is not None:
            recorded = dict(recorder.close().messages)
            kept_out = recorder.foreign_summary()
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown(context=context)
    sim = plant.runner.plant.t_ns * 1e-9 if plant is not None else 0.0
    return GraphResult(bag=bag, sim_s=sim, wall_s=wall, samples=plant.runner.samples_published if plant else 0,
                       recorded=recorded, interrupted=interrupted, kept_out=kept_out,
                       samples_skipped=None if opts.lockstep or plant is None else plant.samples_skipped)


def _drain(executor: Any, recorder: Any, samples: int, timeout_s: float = 5.0) -> None:
    """Spin until the recorder holds every 1 kHz message of the run (the last answers are in flight) and no
    message whose publisher discovery has not named yet (another run's, started beside this one)."""
    deadline = time.monotonic() + timeout_s
    topics = [MEASUREMENT, GROUND_TRUTH, *(t for _, t in CONTROLLERS.values())]
    while time.monotonic() < deadline:
        counts = recorder.stats().messages
        if all(counts.get(t, 0) >= samples for t in topics):
            break
        executor.spin_once(timeout_sec=0.01)
    deadline = time.monotonic() + ros.UNDISCOVERED_S
    while ros.holding(recorder) and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)


class _QuotedStrings(yaml.SafeDumper):
    """Writes every string double-quoted: rcl's parameter parser reads a plain scalar that strtod accepts as
    a double (a run id ``7810774e`` as 7810774.0), whatever YAML itself says it is."""


_QuotedStrings.add_representer(str, lambda dumper, value: dumper.represent_scalar("tag:yaml.org,2002:str", value,
                                                                                  style='"'))


def _node_command(module: str, params: dict[str, Any], name: str, workdir: Path, namespace: str) -> list[str]:
    path = workdir / f"{name}.yaml"
    path.write_text(yaml.dump({"/**": {"ros__parameters": params}}, Dumper=_QuotedStrings))
    return [sys.executable, "-m", module, "--ros-args", "-r", f"__ns:={namespace}", "--params-file", str(path)]


def _run_processes(opts: GraphOptions, plan: dict[str, Any], bag: Path, workdir: Path) -> GraphResult:
    cfg_file = _controller_params_file(plan, workdir)
    rate = float(plan["source"].rate_hz)
    ns = plan["namespace"]
    specs: list[tuple[str, list[str]]] = [
        ("recorder", _node_command("empact_ws.nodes.recorder_node",
                                   {"bag": str(bag), "config": plan["config"],
                                    "scenario": plan["scenario"]["name"], "case": plan["case"]["name"],
                                    "seed": str(plan["plant"]["seed"]), "run_id": plan["run_id"]},
                                   "recorder", workdir, ns)),
    ]
    for name, (module, _) in CONTROLLERS.items():
        specs.append((name, _node_command(module, {"config": plan["config"], "controller_params": cfg_file,
                                                   "references_rate_hz": rate, "preset_T": plan["presets"][name],
                                                   "stale_after_s": plan["stale_after_s"],
                                                   "input_policy": opts.input_policy},
                                          name, workdir, ns)))
    case_params = {"scenario": plan["scenario"]["path"], "case": plan["case"]["name"], "config": plan["config"],
                   "input_policy": opts.input_policy}
    if plan["source_nodes"] == SPLIT_SOURCE:  # handed the resolved case: they do not read scenario files
        cycle_params = {"source": yaml.safe_dump(dict(plan["case"]["source"]), sort_keys=True),
                        "config": plan["config"], "input_policy": opts.input_policy}
        for name in SPLIT_SOURCE:
            specs.append((name, _node_command(f"empact_strategy.nodes.{name}_node", cycle_params, name, workdir, ns)))
    else:
        name = plan["source_nodes"][0]
        specs.append((name, _node_command("empact_ws.nodes.source_node", {**case_params, "name": name},
                                          name, workdir, ns)))
    specs.append(("plant", _node_command("empact_plant.nodes.plant_node", plan["plant"], "plant", workdir, ns)))
    procs: dict[str, subprocess.Popen[bytes]] = {}
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(os.environ.get("ROS_DOMAIN_ID", "0")))
    monitor = rclpy.create_node("run_monitor", context=context, namespace=ns)
    last: dict[str, Any] = {"t": 0.0, "n": 0, "wall": time.monotonic(), "skipped": None}

    def on_meas(data: bytes, _sender: str, foreign: bool) -> None:  # raw: only the stamp is needed
        if foreign:
            return
        stamp = header_stamp_ns(data)
        if stamp is not None:
            last["t"] = stamp * 1e-9
        last["n"] += 1
        last["wall"] = time.monotonic()

    def on_diag(data: bytes, _sender: str, foreign: bool) -> None:  # the free-run plant's samples_skipped
        if foreign:
            return
        try:
            statuses = ros.from_cdr(Diagnostics, data).status
        except MessageError:
            return  # another node's bad status is that node's problem, not the monitor's
        for status in statuses:
            if status.name == "plant" and "samples_skipped" in status.values:
                last["skipped"] = int(status.values["samples_skipped"])

    ros.create_input_subscription(monitor, MEASUREMENT, on_meas)
    if not opts.lockstep:
        ros.create_input_subscription(monitor, DIAGNOSTICS, on_diag)
    executor = make_executor(opts.executor, context)
    executor.add_node(monitor)
    progress = _Progress(opts.progress, plan["duration"], plan["scenario"]["name"])
    start = time.monotonic()
    failed: list[str] = []
    interrupted = False
    try:
        for name, cmd in specs:
            # a process group of its own: a Ctrl-C at the terminal reaches the parent only, which stops the
            # nodes in order (the recorder last), instead of every node at once
            procs[name] = subprocess.Popen(cmd, env={**os.environ, "EMPACT_EXECUTOR": opts.executor,
                                                     "EMPACT_TIMER_SPIN_US": str(timer_spin_us(opts))},
                                           process_group=0)
        while procs["plant"].poll() is None:
            executor.spin_once(timeout_sec=0.1)
            progress.update(last["t"])
            for name, proc in procs.items():
                if name != "plant" and proc.poll() is not None:
                    raise EmpactError(f"node {name} {_exit_text(proc.returncode)} mid-run")
            # a plant that stopped publishing (stopped or hung) is caught here: its own lockstep timeout
            # cannot fire when the plant itself is what stalls
            if last["n"] and time.monotonic() - last["wall"] > plan["plant"]["lockstep_timeout_s"]:
                raise EmpactError(f"node plant published no measurement for {time.monotonic() - last['wall']:.1f} s "
                                  f"(after t = {last['t']:.3f} s; --lockstep-timeout "
                                  f"{plan['plant']['lockstep_timeout_s']:g} s)")
        if procs["plant"].returncode:
            failed.append(f"plant {_exit_text(procs['plant'].returncode)}")
        else:  # the last samples may still be on their way to the monitor
            deadline = time.monotonic() + 1.0
            while last["t"] + 1.5e-3 < plan["duration"] and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            if last["t"] + 1.5e-3 < plan["duration"]:
                failed.append(f"plant stopped at t = {last['t']:.3f} s, before the end of the run "
                              f"({plan['duration']:g} s): stopped from outside?")
    except KeyboardInterrupt:
        interrupted = True
        print("empact run: interrupted; closing the bag", file=sys.stderr)
    finally:
        progress.close()
        wall = time.monotonic() - start
        _stop_processes(procs)
        monitor.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown(context=context)
        _recover_if_unclosed(bag)
    if failed:
        raise EmpactError("; ".join(failed))
    return GraphResult(bag=bag, sim_s=last["t"] + 1e-3, wall_s=wall, samples=last["n"], recorded=_recorded(bag),
                       interrupted=interrupted, samples_skipped=last["skipped"])


def _exit_text(returncode: int) -> str:
    """``exited with status 1`` or ``was killed by SIGKILL``."""
    if returncode < 0:
        try:
            return f"was killed by {signal.Signals(-returncode).name}"
        except ValueError:
            return f"was killed by signal {-returncode}"
    return f"exited with status {returncode}"


def _stop_processes(procs: dict[str, subprocess.Popen[bytes]], timeout_s: float = 20.0) -> None:
    """Stop the node processes with SIGTERM: the plant (the clock) first, then the controllers and sources,
    the recorder last, once nothing more can reach it, so that it records every message in flight (it
    takes SIGTERM as SIGINT: drain, close the bag). SIGTERM ends a node that is still starting quietly,
    where SIGINT would print a KeyboardInterrupt traceback. A stopped process (SIGSTOP) is continued
    first, so that it can take the signal."""
    order = ["plant", *(n for n in procs if n not in ("plant", "recorder")), "recorder"]
    for group in (order[:1], order[1:-1], order[-1:]):
        running = [procs[n] for n in group if n in procs]
        for proc in running:
            if proc.poll() is None:
                proc.send_signal(signal.SIGCONT)
                proc.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + timeout_s
        for proc in running:
            while True:
                try:
                    proc.wait(timeout=max(0.0, deadline - time.monotonic()))
                    break
                except subprocess.TimeoutExpired:
                    proc.kill()
                except KeyboardInterrupt:
                    continue  # a second Ctrl-C while stopping: keep stopping cleanly


def _recover_if_unclosed(bag: Path) -> None:
    """Rebuild the bag from its complete chunks if its recorder died before closing it (SIGKILL)."""
    if not mcap_path(bag).exists() or (bag / "metadata.yaml").exists():
        return
    try:
        report = recover(bag)
    except BagError as exc:
        print(f"empact run: the recorder did not close the bag and it cannot be rebuilt: {exc}", file=sys.stderr)
        return
    print(f"empact run: the recorder did not close the bag; rebuilt it from its complete chunks "
          f"({report.total_messages} messages kept, {report.dropped_tail_bytes} B of an unfinished chunk dropped)",
          file=sys.stderr)


def _recorded(bag: Path) -> dict[str, int]:
    """Messages per topic of the recorder process's bag, from its metadata (empty if it was not closed)."""
    try:
        return {topic: count for topic, (_, count) in bag_info(bag).topics.items()}
    except BagError:
        return {}
