"""The whole graph in one process: recorded, deterministic, identical to the batch runner."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from empact_plant.params import load_params
from empact_ws.bag import read_bag
from empact_ws.batch import load_scenario, run_case
from empact_ws.graph import GraphOptions, run_graph

pytestmark = pytest.mark.ros

DURATION_S = 0.4
TOPICS = ("/empact/measurement", "/empact/ground_truth", "/empact/references", "/empact/motor_command",
          "/empact/tc_command", "/empact/disturbance", "/empact/ratio_controller/command",
          "/empact/velocity_controller/command", "/empact/slip_controller/command")


def _run(tmp_path: Path, name: str, scenario: str = "disturbance", **kw: object) -> tuple[Path, object]:
    bag = tmp_path / name
    result = run_graph(GraphOptions(scenario=scenario, bag=bag, duration_s=DURATION_S, progress=False,
                                    **kw))  # type: ignore[arg-type]
    return bag, result


def _same(a: dict, b: dict, topics: tuple[str, ...] = TOPICS) -> None:
    for topic in topics:
        assert set(a[topic]) == set(b[topic]), topic
        for field, values in a[topic].items():
            np.testing.assert_array_equal(values, b[topic][field], err_msg=f"{topic}.{field}")


def test_graph_run_records_every_sample_and_matches_the_batch_runner(tmp_path: Path) -> None:
    bag, result = _run(tmp_path, "a")
    log = read_bag(bag)
    samples = round(DURATION_S * 1000)
    assert len(log["/empact/measurement"]["stamp_ns"]) == samples  # one measurement per 1 ms of sim time
    np.testing.assert_array_equal(log["/empact/measurement"]["stamp_ns"], np.arange(samples) * 1_000_000)
    for topic in TOPICS:
        assert len(log[topic]["stamp_ns"]) == samples, topic  # the rig script answers every sample
    assert result.recorded["/empact/measurement"] == samples  # type: ignore[attr-defined]

    scenario = load_scenario("disturbance")
    case = dict(scenario["cases"][0], duration_s=DURATION_S)
    batch, _ = run_case(load_params(scenario["config"]), case, seed=int(scenario.get("seed") or 0), progress=False)
    _same(batch, log)


def test_two_lockstep_runs_with_the_same_seed_give_identical_bags(tmp_path: Path) -> None:
    a, _ = _run(tmp_path, "a", seed=3)
    b, _ = _run(tmp_path, "b", seed=3)
    _same(read_bag(a), read_bag(b))


def test_stock_executor_gives_the_same_run(tmp_path: Path) -> None:
    a, _ = _run(tmp_path, "lean", executor="lean")
    b, _ = _run(tmp_path, "single", executor="single")
    _same(read_bag(a), read_bag(b))


def test_drive_cycle_graph_answers_at_the_strategy_rate(tmp_path: Path) -> None:
    bag, _ = _run(tmp_path, "ftp", scenario="ftp72")
    log = read_bag(bag)
    n = round(DURATION_S * 1000)
    assert len(log["/empact/measurement"]["stamp_ns"]) == n
    refs = log["/empact/references"]["stamp_ns"]
    np.testing.assert_array_equal(refs, np.arange(0, n, 10) * 1_000_000)  # 100 Hz, stamped like the samples
    assert len(log["/empact/driver"]["stamp_ns"]) == len(refs)
    assert len(log["/empact/slip_controller/command"]["stamp_ns"]) == n


@pytest.mark.slow
def test_nodes_in_separate_processes_give_the_same_run(tmp_path: Path) -> None:
    a, _ = _run(tmp_path, "inproc")
    b, _ = _run(tmp_path, "procs", processes=True)
    _same(read_bag(a), read_bag(b))
