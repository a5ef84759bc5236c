"""The whole graph in one process: recorded, deterministic, identical to the batch runner."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from empact_plant.params import load_params
from empact_ws.bag import bag_info, read_bag
from empact_ws.run.batch import run_case
from empact_ws.run.graph import GraphOptions, run_graph
from empact_ws.scenario import load_scenario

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


CYCLE_S = 3.0
CYCLE_TOPICS = (*TOPICS, "/empact/driver")


@pytest.fixture(scope="module")
def ftp72_graph(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """3 s of FTP72 through the whole in-process graph (the driver and strategy nodes answer at 100 Hz)."""
    bag = tmp_path_factory.mktemp("ftp72") / "bag"
    run_graph(GraphOptions(scenario="ftp72", bag=bag, duration_s=CYCLE_S, progress=False))
    return read_bag(bag)


def test_drive_cycle_graph_answers_at_the_strategy_rate(ftp72_graph: dict) -> None:
    log = ftp72_graph
    n = round(CYCLE_S * 1000)
    assert len(log["/empact/measurement"]["stamp_ns"]) == n
    due = np.arange(0, n, 10) * 1_000_000  # 100 Hz, stamped like the samples
    for topic in ("/empact/references", "/empact/tc_command", "/empact/motor_command", "/empact/disturbance",
                  "/empact/driver"):
        np.testing.assert_array_equal(log[topic]["stamp_ns"], due, err_msg=topic)
    assert len(log["/empact/slip_controller/command"]["stamp_ns"]) == n
    assert not np.any(log["/empact/disturbance"]["T_load"])  # a drive cycle injects no disturbance


def test_drive_cycle_graph_matches_the_batch_runner(ftp72_graph: dict) -> None:
    """The driver and strategy nodes give, bit for bit, what the batch runner's DriveCycleSource gives."""
    scenario = load_scenario("ftp72")
    case = dict(scenario["cases"][0], duration_s=CYCLE_S)
    batch, _ = run_case(load_params(scenario["config"]), case, seed=int(scenario.get("seed") or 0), progress=False)
    _same(batch, ftp72_graph, CYCLE_TOPICS)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["disturbance", "ftp72"])
def test_nodes_in_separate_processes_give_the_same_run(tmp_path: Path, scenario: str) -> None:
    a, _ = _run(tmp_path, "inproc", scenario=scenario)
    b, _ = _run(tmp_path, "procs", scenario=scenario, processes=True)
    la, lb = read_bag(a), read_bag(b)
    topics = CYCLE_TOPICS if scenario == "ftp72" else TOPICS
    assert all(len(lb[t]["stamp_ns"]) for t in topics)
    _same(la, lb, topics)
    # both bring-ups record the run's provenance the analysis and replay read back
    for bag in (a, b):
        custom = bag_info(bag).custom_data
        assert {k: custom.get(k) for k in ("empact.scenario", "empact.case", "empact.seed")} == {
            "empact.scenario": scenario, "empact.case": load_scenario(scenario)["cases"][0]["name"],
            "empact.seed": str(int(load_scenario(scenario).get("seed") or 0))}
