"""An in-process graph in a run namespace of its own, for the fault tests: the nodes `empact run` brings
up (without the recorder: a monitor node collects the measurements and /diagnostics instead), on the
project's executor, which hands the callbacks the publisher GID the nodes name senders by."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import rclpy

from empact_msgs_py import ros
from empact_msgs_py.errors import MessageError
from empact_msgs_py.executor import LeanExecutor
from empact_msgs_py.types import Diagnostics, DiagnosticStatus, Measurement
from empact_ws.run.graph import CONTROLLERS, FREE_RUN_TIMER_SPIN_US, SPLIT_SOURCE, GraphOptions, _plan

NAMESPACE = "/empact_run_0000test"
"""The run's namespace: every node of the graph, the monitor and the in-run injectors."""


@dataclass
class Monitor:
    """What the test sees of a run: the measurements' bytes and every /diagnostics status with its stamp."""

    node: Any
    measurements: list[bytes] = field(default_factory=list)
    statuses: list[tuple[int, DiagnosticStatus]] = field(default_factory=list)
    on_measurement: list[Callable[[Measurement], None]] = field(default_factory=list)

    def of(self, name: str) -> list[tuple[int, DiagnosticStatus]]:
        """The statuses of the node ``name``."""
        return [(stamp, s) for stamp, s in self.statuses if s.name == name]


@dataclass
class Graph:
    """A brought-up graph: its nodes by name, the monitor, the executor and the plan it was built from."""

    nodes: dict[str, Any]
    monitor: Monitor
    executor: Any
    plan: dict[str, Any]
    context: Any

    @property
    def plant(self) -> Any:
        return self.nodes["plant"]

    def spin(self, timeout_s: float = 60.0) -> None:
        """Run until the plant has run its duration (a callback's exception propagates)."""
        deadline = time.monotonic() + timeout_s
        while not self.plant.finished:
            if time.monotonic() > deadline:
                raise AssertionError(f"the run did not finish in {timeout_s:g} s: plant at "
                                     f"{self.plant.runner.plant.t_ns * 1e-9:.3f} s, waiting for "
                                     f"{self.plant.runner.barrier.missing()}")
            self.executor.spin_once(timeout_sec=0.1)
        end = time.monotonic() + 0.3  # the last answers and statuses in flight
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def add(self, node: Any) -> Any:
        """Add a test node (an injector) to the run's executor."""
        self.nodes[node.get_name() + "@" + node.get_namespace()] = node
        self.executor.add_node(node)
        return node


@contextmanager
def graph(context: Any, scenario: str, duration_s: float, *, namespace: str = NAMESPACE,
          without: tuple[str, ...] = (), plant: dict[str, Any] | None = None, lockstep: bool = True,
          ) -> Iterator[Graph]:
    """The graph of ``empact run SCENARIO --duration duration_s`` (``--realtime`` unless ``lockstep``) in
    ``namespace``, without the nodes named in ``without`` (a test node answers for them), plant parameters
    overridden by ``plant``."""
    from empact_control.nodes import ratio_controller, slip_controller, velocity_controller
    from empact_plant.nodes.plant_node import PlantNode
    from empact_strategy.nodes.driver_node import DriverNode
    from empact_strategy.nodes.strategy_node import StrategyNode
    from empact_ws.nodes.source_node import SourceNode

    plan = _plan(GraphOptions(scenario=scenario, duration_s=duration_s, progress=False, lockstep=lockstep))
    rate = float(plan["source"].rate_hz)
    nodes: dict[str, Any] = {}
    executor = LeanExecutor(context=context, timer_spin_us=0.0 if lockstep else FREE_RUN_TIMER_SPIN_US)
    monitor_node = rclpy.create_node("monitor", namespace=namespace, context=context)
    monitor = Monitor(monitor_node)

    def on_meas(data: bytes) -> None:
        try:
            meas = ros.from_cdr(Measurement, data)
        except MessageError:
            return  # a test's injected bad one
        monitor.measurements.append(bytes(data))
        for cb in monitor.on_measurement:
            cb(meas)

    def on_diag(msg: Any) -> None:
        d = ros.from_msg(Diagnostics, msg)
        monitor.statuses.extend((d.stamp_ns, s) for s in d.status)

    ros.create_subscription(monitor_node, "/empact/measurement", on_meas, raw=True)
    ros.create_subscription(monitor_node, "/diagnostics", on_diag)
    try:
        makers = {"ratio_controller": ratio_controller.make_node, "velocity_controller": velocity_controller.make_node,
                  "slip_controller": slip_controller.make_node}
        for name in CONTROLLERS:
            if name not in without:
                nodes[name] = makers[name](context, namespace=namespace, config=plan["config"],
                                           references_rate_hz=rate, preset_T=plan["presets"][name],
                                           stale_after_s=plan["stale_after_s"])
        if plan["source_nodes"] == SPLIT_SOURCE:
            nodes["driver"] = DriverNode(plan["source"].driver_core, context, namespace=namespace)
            nodes["strategy"] = StrategyNode(plan["source"].strategy_core, context, namespace=namespace)
        else:
            name = plan["source_nodes"][0]
            nodes[name] = SourceNode(name, plan["source"], context, namespace=namespace,
                                     tc_lock_initial=bool(plan["case"]["initial"].get("tc_locked", True)))
        params = {**plan["plant"], **(plant or {})}
        nodes["plant"] = PlantNode(context, plant=plan["prepared"].plant, namespace=namespace, **params)
        for node in (monitor_node, *nodes.values()):
            executor.add_node(node)
        yield Graph(nodes, monitor, executor, plan, context)
    finally:
        executor.shutdown(timeout_sec=1.0)
        for node in (*nodes.values(), monitor_node):
            node.destroy_node()
