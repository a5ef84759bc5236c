"""``empact run`` stopped by a signal: every node stopped, the bag closed, nothing left behind, the exit code says so.

Each run is its own ``empact`` process on the test's isolated domain, with ``TMPDIR`` inside the test's
directory, so a node process or a temporary directory that outlives the run is found by its path.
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

from empact_ws.analysis.bag_summary import on_common_stamps
from empact_ws.bag import bag_info, read_bag

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def _start(tmp_path: Path, domain: int, *extra: str) -> tuple[subprocess.Popen[str], Path]:
    bag = tmp_path / "bag"
    work = tmp_path / "tmp"
    work.mkdir()
    env = {**os.environ, "TMPDIR": str(work), "ROS_DOMAIN_ID": str(domain)}
    cmd = [sys.executable, "-m", "empact_ws.cli", "run", "shift", "--duration", "60", "--bag", str(bag),
           "--no-progress", "--domain", str(domain), *extra]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True), bag


def _wait_recording(proc: subprocess.Popen[str], bag: Path, min_bytes: int = 200_000, timeout_s: float = 90.0) -> None:
    """Until the bag's file has grown past ``min_bytes`` (the run is past its bring-up)."""
    deadline = time.monotonic() + timeout_s
    mcap = bag / "bag.mcap"
    while not (mcap.exists() and mcap.stat().st_size > min_bytes):
        if proc.poll() is not None:
            pytest.fail(f"the run ended before it was signalled: {proc.communicate()[1][-2000:]}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("the run recorded nothing in time")
        time.sleep(0.1)


def _survivors(tmp_path: Path) -> list[str]:
    """Command lines of processes that still run with a file of this test's directory."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if str(tmp_path) in cmdline:
            found.append(cmdline)
    return found


@pytest.mark.parametrize(("signum", "processes"), [(signal.SIGTERM, True), (signal.SIGTERM, False),
                                                   (signal.SIGINT, False)])
def test_a_signal_stops_the_run_closes_the_bag_and_exits_non_zero(signum: int, processes: bool, tmp_path: Path,
                                                                  ros_domain: int) -> None:
    proc, bag = _start(tmp_path, ros_domain, *(("--processes",) if processes else ()))
    try:
        _wait_recording(proc, bag)
        proc.send_signal(signum)
        _out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signum, err[-2000:]
    assert "interrupted" in err
    assert "Traceback" not in err, err[-2000:]
    deadline = time.monotonic() + 5
    while _survivors(tmp_path) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _survivors(tmp_path) == [], "node processes outlived the run"
    assert list((tmp_path / "tmp").iterdir()) == [], "the run's temporary directory was left behind"
    info = bag_info(bag)  # closed: metadata.yaml and the MCAP summary are there
    n = info.topics["/empact/measurement"][1]
    assert n > 100
    # the recorder stopped last: every sample the plant published was answered and recorded
    log = read_bag(bag, topics=["/empact/measurement", "/empact/ground_truth"])
    np.testing.assert_array_equal(log["/empact/ground_truth"]["stamp_ns"], log["/empact/measurement"]["stamp_ns"])


def test_common_stamps_pair_the_topics_of_a_bag_that_lacks_samples() -> None:
    """A free-run bag can lack a sample on one topic; the summary pairs the others sample by sample."""
    ms = 1_000_000
    log = {"/empact/measurement": {"stamp_ns": np.arange(10) * ms, "x": np.arange(10.0)},
           "/empact/ground_truth": {"stamp_ns": np.delete(np.arange(10), [3, 9]) * ms,
                                    "y": np.delete(np.arange(10.0), [3, 9])},
           "/empact/references": {"stamp_ns": np.arange(1, 10) * ms, "z": np.arange(1.0, 10.0)}}
    out, missing = on_common_stamps(log)
    expected = np.array([1, 2, 4, 5, 6, 7, 8]) * ms
    for topic in log:
        np.testing.assert_array_equal(out[topic]["stamp_ns"], expected)
    np.testing.assert_array_equal(out["/empact/measurement"]["x"], [1, 2, 4, 5, 6, 7, 8])
    assert missing == {"/empact/ground_truth": 2, "/empact/references": 1}


def test_a_full_disk_stops_the_run_with_one_line_and_leaves_a_recoverable_bag(tmp_path: Path, ros_domain: int) -> None:
    """The bag cannot grow past 3 MB (RLIMIT_FSIZE, as a full disk): the recorder stops, the run ends with one
    line naming the bag and the cause, and the file ends on its last complete chunk, which recover() keeps."""
    import resource

    from empact_ws.bag import recover

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (3_000_000, 3_000_000))

    bag = tmp_path / "bag"
    env = {**os.environ, "ROS_DOMAIN_ID": str(ros_domain)}
    cmd = [sys.executable, "-m", "empact_ws.cli", "run", "shift", "--duration", "30", "--bag", str(bag),
           "--no-progress", "--domain", str(ros_domain)]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600, preexec_fn=limit, check=False)
    assert proc.returncode == 2, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith(f"empact run: bag {bag}: cannot write bag.mcap: File too large"), last
    report = recover(bag)
    assert report.messages["/empact/measurement"] > 1000
    assert bag_info(bag).custom_data["empact.scenario"] == "shift"
