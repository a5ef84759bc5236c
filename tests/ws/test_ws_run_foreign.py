"""A second graph on the same DDS domain: each run is tagged by its namespace, and the other run's messages
are detected, reported and kept out of the bag, which equals the batch runner's run bit for bit."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from empact_msgs_py.timing import TIMING_SUFFIX
from empact_plant.params import load_params
from empact_ws.bag import bag_info, read_bag
from empact_ws.run.batch import run_case
from empact_ws.run.graph import GraphOptions, run_graph
from empact_ws.scenario import load_scenario

pytestmark = [pytest.mark.ros, pytest.mark.slow]

TOPICS = ("/empact/measurement", "/empact/ground_truth", "/empact/references", "/empact/ratio_controller/command",
          "/empact/velocity_controller/command", "/empact/slip_controller/command")
DURATION_S = 3.0
"""This run's length [s sim]: long enough for DDS to match the other graph's publishers on a loaded machine
(a 1 s run, 0.6 s of wall time, sometimes ended before they matched)."""


@contextlib.contextmanager
def _other_graph(tmp_path: Path, ros_domain: int) -> Iterator[None]:
    """Another ``empact run`` on the same domain, recording already, for the length of the block."""
    other_bag = tmp_path / "other"
    env = {**os.environ, "ROS_DOMAIN_ID": str(ros_domain)}
    other = subprocess.Popen([sys.executable, "-m", "empact_ws.cli", "run", "shift", "--duration", "120", "--bag",
                              str(other_bag), "--no-progress", "--domain", str(ros_domain)],
                             env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        while not (other_bag / "other.mcap").exists() or (other_bag / "other.mcap").stat().st_size < 300_000:
            if other.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"the other graph did not start: {other.communicate()[1][-2000:]}")
            time.sleep(0.2)
        yield
    finally:
        other.send_signal(signal.SIGTERM)
        other.communicate(timeout=60)


def test_a_second_graph_on_the_domain_is_kept_out_of_the_bag(tmp_path: Path, ros_domain: int) -> None:
    """The lean executor names each message's publisher: the other run's messages are kept out."""
    bag = tmp_path / "mine"
    with _other_graph(tmp_path, ros_domain):
        result = run_graph(GraphOptions(scenario="shift", bag=bag, duration_s=DURATION_S, seed=5, progress=False,
                                        domain_id=ros_domain, run_id="mine", executor="lean"))
    assert result.kept_out, "the other graph's messages were not noticed"
    assert "/empact/measurement" in result.kept_out
    assert "/empact_run_" in result.kept_out
    assert "/empact_run_mine/" not in result.kept_out
    assert bag_info(bag).custom_data["empact.run_id"] == "mine"
    log = read_bag(bag)
    scenario = load_scenario("shift")
    case = dict(scenario["cases"][0], duration_s=DURATION_S)
    batch, _ = run_case(load_params(scenario["config"]), case, seed=5, progress=False)
    for topic in TOPICS:
        for name, values in batch[topic].items():
            np.testing.assert_array_equal(log[topic][name], values, err_msg=f"{topic}.{name}")


@pytest.mark.parametrize("processes", [False, True])
def test_the_input_policy_reaches_every_node(processes: bool, tmp_path: Path, ros_domain: int) -> None:
    """``--input-policy stop`` is every node's policy, in one process or one per node (their /diagnostics say)."""
    from empact_ws.cli import main

    bag = tmp_path / "bag"
    # 1.2 s: over DDS between processes a node's first status (t = 0) can go out before the recorder's
    # /diagnostics subscription has matched it; the one at 1 s cannot
    assert main(["run", "ftp72", "--duration", "1.2", "--bag", str(bag), "--no-progress", "--domain", str(ros_domain),
                 "--input-policy", "stop", *(["--processes"] if processes else [])]) == 0
    diag = read_bag(bag, topics=["/diagnostics"])["/diagnostics"]
    policy = {name: values.get("input_policy") for name, values in zip(diag["name"], diag["values"], strict=True)
              if not name.endswith(TIMING_SUFFIX)}  # a node's timing status carries its timing only
    assert set(policy) >= {"plant", "ratio_controller", "velocity_controller", "slip_controller", "driver", "strategy"}
    assert set(policy.values()) == {"stop"}, policy


def test_a_run_id_that_reads_as_a_number_reaches_the_node_processes_as_text(tmp_path: Path, ros_domain: int) -> None:
    """rcl's parameter parser takes a plain ``7810774e`` for the double 7810774.0 (the recorder then refused
    its run_id): every string goes to the node processes quoted."""
    bag = tmp_path / "bag"
    run_graph(GraphOptions(scenario="shift", bag=bag, duration_s=0.2, progress=False, domain_id=ros_domain,
                           processes=True, run_id="7810774e"))
    assert bag_info(bag).custom_data["empact.run_id"] == "7810774e"
