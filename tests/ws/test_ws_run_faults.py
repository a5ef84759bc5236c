"""Fault campaign on ``empact run --processes``: a node killed, terminated or stopped mid-run.

In every case the run stops with one line naming the node (exit code 2) or keeps going, no traceback, no
node process outlives the run, and the bag is closed and readable with everything recorded up to the
fault. Each case is one ``empact`` process on the test's isolated domain with ``TMPDIR`` in the test's
directory.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from empact_ws.bag import bag_info, read_bag

pytestmark = [pytest.mark.ros, pytest.mark.slow]

MODULES = {
    "plant": "empact_plant.nodes.plant_node",
    "ratio_controller": "empact_control.nodes.ratio_controller",
    "velocity_controller": "empact_control.nodes.velocity_controller",
    "slip_controller": "empact_control.nodes.slip_controller",
    "scenario": "empact_ws.nodes.source_node",
    "recorder": "empact_ws.nodes.recorder_node",
}


def _children(parent: int) -> dict[str, int]:
    """``{node: pid}`` of the node processes ``parent`` started."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid != parent:
            continue
        for node, module in MODULES.items():
            if f"-m {module} " in cmdline:
                found[node] = int(entry.name)
    return found


def _run_with_fault(tmp_path: Path, domain: int, node: str, signum: int, duration_s: float = 60.0
                    ) -> tuple[int, str, Path]:
    bag = tmp_path / "bag"
    work = tmp_path / "tmp"
    work.mkdir()
    env = {**os.environ, "TMPDIR": str(work), "ROS_DOMAIN_ID": str(domain)}
    cmd = [sys.executable, "-m", "empact_ws.cli", "run", "shift", "--processes", "--duration", str(duration_s),
           "--bag", str(bag), "--no-progress", "--domain", str(domain), "--lockstep-timeout", "15"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        mcap = bag / "bag.mcap"
        while _recorded_so_far(mcap) < 300:  # past the bring-up: samples flow and reach the file
            if proc.poll() is not None or time.monotonic() > deadline:
                proc.kill()
                pytest.fail(f"the run did not start recording: {proc.communicate()[1][-3000:]}")
            time.sleep(0.1)
        pids = _children(proc.pid)
        assert set(pids) == set(MODULES), pids
        os.kill(pids[node], signum)
        _out, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    deadline = time.monotonic() + 5
    while any(_alive(pid) for pid in pids.values()) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [n for n, pid in pids.items() if _alive(pid)], "node processes outlived the run"
    assert list(work.iterdir()) == [], "the run's temporary directory was left behind"
    assert "Traceback" not in err, err[-3000:]
    return proc.returncode, err, bag


def _recorded_so_far(mcap: Path) -> int:
    """Measurements in the complete chunks of a bag that is still being written."""
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    if not mcap.exists():
        return 0
    n = 0
    wanted: set[int] = set()
    with mcap.open("rb") as f:
        try:
            for rec in StreamReader(f, skip_magic=False).records:
                if isinstance(rec, Channel) and rec.topic == "/empact/measurement":
                    wanted.add(rec.id)
                n += isinstance(rec, Message) and rec.channel_id in wanted
        except Exception:  # the chunk being written: cut short
            pass
    return n


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _readable(bag: Path) -> int:
    """Measurements in the (closed) bag; ground truth recorded sample for sample with them."""
    info = bag_info(bag)
    log = read_bag(bag, topics=["/empact/measurement", "/empact/ground_truth"])
    m, g = log["/empact/measurement"]["stamp_ns"], log["/empact/ground_truth"]["stamp_ns"]
    np.testing.assert_array_equal(np.diff(m), 1_000_000)  # no sample missing up to the fault
    assert g.size >= m.size - 1
    return int(info.topics["/empact/measurement"][1])


@pytest.mark.parametrize("node", sorted(MODULES))
def test_a_killed_node_stops_the_run_with_one_line_and_a_readable_bag(node: str, tmp_path: Path,
                                                                     ros_domain: int) -> None:
    code, err, bag = _run_with_fault(tmp_path, ros_domain, node, signal.SIGKILL)
    assert code == 2, err[-3000:]
    last = err.strip().splitlines()[-1]
    assert last.startswith("empact run: "), last
    assert node in last, last
    assert "SIGKILL" in last, last
    if node == "recorder":
        assert "rebuilt it from its complete chunks" in err
    assert _readable(bag) > 100


ANSWERS = {"ratio_controller": "/empact/ratio_controller/command",
           "velocity_controller": "/empact/velocity_controller/command",
           "slip_controller": "/empact/slip_controller/command", "scenario": "/empact/motor_command"}
"""The answer the plant waits for from each node (the scenario's motor command stands for its three)."""


@pytest.mark.parametrize("node", ["plant", *ANSWERS])
def test_a_stopped_node_is_named_when_the_lockstep_times_out(node: str, tmp_path: Path, ros_domain: int) -> None:
    code, err, bag = _run_with_fault(tmp_path, ros_domain, node, signal.SIGSTOP)
    assert code == 2, err[-3000:]
    last = err.strip().splitlines()[-1]
    assert last.startswith("empact run: "), last
    # a node stopped: the plant's lockstep timeout names its topic; the plant stopped: the run's monitor names it
    assert (ANSWERS[node] in err) if node != "plant" else ("node plant" in last), err
    assert _readable(bag) > 100


def test_a_stopped_recorder_is_continued_and_closes_the_bag_with_what_it_missed_said(tmp_path: Path,
                                                                                       ros_domain: int) -> None:
    code, err, bag = _run_with_fault(tmp_path, ros_domain, "recorder", signal.SIGSTOP, duration_s=8.0)
    assert code == 0, err[-3000:]
    n = bag_info(bag).topics["/empact/measurement"][1]
    assert n > 100
    if n < 8000:  # what DDS could not hold for a stopped reader is said, not left for the analysis to find
        assert f"lacks {8000 - n} of the 8000 measurements" in err, err[-3000:]


@pytest.mark.parametrize("node", sorted(MODULES))
def test_a_terminated_node_stops_the_run_with_one_line(node: str, tmp_path: Path, ros_domain: int) -> None:
    code, err, bag = _run_with_fault(tmp_path, ros_domain, node, signal.SIGTERM)
    assert code == 2, err[-3000:]
    last = err.strip().splitlines()[-1]
    assert node in last, last
    assert _readable(bag) > 100
