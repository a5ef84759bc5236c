"""A node that runs a :class:`~empact_ws.protocols.Source` on the graph: a scenario script, or a recording
replayed by ``empact replay --rerun``. (A drive cycle runs as two nodes, ``driver`` and ``strategy``:
:mod:`empact_strategy.nodes`; this node can still run its composed :class:`DriveCycleSource`.)

At every sample where the source is due (its ``rate_hz``), the node answers the measurement with the
source's outputs, all stamped with the measurement's stamp: references, motor command, TC command and
disturbance on every due sample (a value the source did not renew is held and re-stamped), driver
signals whenever the source has produced any. Nothing bypasses the graph: the plant and the
controllers get all of it over topics, so the same scenario drives a real rig whose driver publishes
the plant's topics.
"""

from __future__ import annotations

from rclpy.context import Context
from rclpy.node import Node

from empact_msgs_py import ros
from empact_msgs_py.lockstep import period_ns
from empact_msgs_py.types import Measurement
from empact_ws.errors import ScenarioError
from empact_ws.protocols import Source
from empact_ws.sources import OUTPUT_TOPICS, SourceOutputs

__all__ = ["SourceNode", "main", "make_node"]



class SourceNode(Node):
    """Publishes a source's outputs in answer to the measurements at its rate."""

    def __init__(self, name: str, source: Source, context: Context | None = None, *,
                 tc_lock_initial: bool = True, control_period_ns: int = 1_000_000) -> None:
        super().__init__(name, context=context)
        self.outputs = SourceOutputs(source, tc_lock_initial=tc_lock_initial)
        self.period_ns = period_ns(source.rate_hz, control_period_ns)
        self.pubs = {name: ros.create_publisher(self, topic) for name, topic in OUTPUT_TOPICS.items()}
        # Raw: a source due at 100 Hz parses the 1 kHz measurement only on the samples it answers.
        ros.create_subscription(self, "/empact/measurement", self._on_raw_measurement, raw=True)
        self.answered = 0
        self.finished = False

    def _on_raw_measurement(self, data: bytes) -> None:
        meas = ros.due_from_cdr(Measurement, data, self.period_ns)
        if meas is None:
            return
        for name, value in self.outputs.answer(meas).items():
            self.pubs[name].publish(ros.to_cdr(value))
        self.answered += 1
        self.finished = self.outputs.source.done(meas.stamp_ns)


def make_node(context: Context | None = None) -> SourceNode:
    """A source node built from ROS parameters ``scenario``, ``case`` and ``config`` (process mode)."""
    from rclpy.parameter import Parameter

    from empact_plant.params import load_params
    from empact_ws.batch import load_scenario
    from empact_ws.sources import make_source

    probe = Node("_source_params", context=context, automatically_declare_parameters_from_overrides=True)
    try:
        get = {p.name: p.value for p in probe.get_parameters(["scenario", "case", "config", "name"])
               if p.type_ != Parameter.Type.NOT_SET}
    finally:
        probe.destroy_node()
    if "scenario" not in get:
        raise ScenarioError("source node: parameter 'scenario' is required")
    scenario = load_scenario(str(get["scenario"]))
    cases = {c["name"]: c for c in scenario["cases"]}
    case = cases.get(str(get.get("case") or scenario["cases"][0]["name"]))
    if case is None:
        raise ScenarioError(f"source node: scenario {scenario['name']} has no case {get.get('case')!r}; "
                            f"cases: {sorted(cases)}")
    params = load_params(str(get.get("config") or scenario["config"]))
    source = make_source(params, case)
    tc = bool(case["initial"].get("tc_locked", True))
    return SourceNode(str(get.get("name") or "scenario"), source, context, tc_lock_initial=tc)


def main(args: list[str] | None = None) -> None:
    """Run a scenario's source as its own process."""
    from empact_msgs_py import ros as ros_mod

    ros_mod.run_node(make_node, args)


if __name__ == "__main__":
    main()
