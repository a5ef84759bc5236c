"""A writer killed with SIGKILL mid-run: the bag stays readable up to the last written chunk.

What is lost at most is the pending chunk: ``chunk_bytes`` of uncompressed records (the flush
also happens every ``flush_period_s`` of wall time while messages arrive; the recorder node adds a
1 Hz timer flush for stalls). Read back with the ``mcap`` library alone and after :func:`recover`.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader
from test_ws_bag_samples import MS, measurement

from empact_ws.bag import BagWriter, mcap_path, read_bag, recover, serialize
from empact_ws.errors import BagError

CHUNK = 16 * 1024

_CHILD = """
import sys, time
sys.path.insert(0, {tests!r})
from test_ws_bag_samples import measurement
from empact_ws.bag import BagWriter
stop_after = {stop_after}
bag = BagWriter({path!r}, chunk_bytes={chunk}, flush_period_s={period}).open()
bag.add_topic("/empact/measurement")
flushed = 0
k = 0
while stop_after < 0 or k < stop_after:
    bag.write_message("/empact/measurement", measurement(k))
    k += 1
    if bag.flushed_messages != flushed:
        flushed = bag.flushed_messages
        print("flushed", flushed, flush=True)
print("stalled", k, bag.flushed_messages, flush=True)
time.sleep(120)
"""


def _start(path: Path, *, stop_after: int, period: float) -> subprocess.Popen[str]:
    code = _CHILD.format(tests=str(Path(__file__).parent), stop_after=stop_after, path=str(path), chunk=CHUNK,
                         period=period)
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})


def _kill(proc: subprocess.Popen[str]) -> None:
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL


def _mcap_stamps(file: Path) -> list[int]:
    """Log times of every message the mcap library's streaming reader gets out of a damaged file."""
    stamps: list[int] = []
    with file.open("rb") as f:
        try:
            for _s, _c, message in NonSeekingReader(f).iter_messages(log_time_order=False):
                stamps.append(message.log_time)
        except (McapError, EOFError):
            pass
    return stamps


def _check_recovered(path: Path, at_least: int) -> int:
    with pytest.raises(BagError, match=r"no metadata\.yaml .*recover"):
        read_bag(path)
    raw = _mcap_stamps(mcap_path(path))
    assert len(raw) >= at_least
    assert raw == [k * MS for k in range(len(raw))]
    report = recover(path)
    assert report.messages["/empact/measurement"] == len(raw)
    log = read_bag(path, require=["/empact/measurement"])
    m = log["/empact/measurement"]
    assert list(m["stamp_ns"]) == raw
    assert m["theta_mp"][-1] == measurement(len(raw) - 1).theta_mp
    return len(raw)


def test_killed_while_stalled_loses_at_most_the_pending_chunk(tmp_path: Path) -> None:
    written = 2000
    proc = _start(tmp_path / "bag", stop_after=written, period=100.0)
    assert proc.stdout is not None
    last_flushed = 0
    for line in proc.stdout:
        kind, *numbers = line.split()
        if kind == "stalled":
            assert int(numbers[0]) == written
            last_flushed = int(numbers[1])
            break
    _kill(proc)
    kept = _check_recovered(tmp_path / "bag", last_flushed)
    record = len(serialize(measurement(0))) + 31  # MCAP message record: opcode, length, header
    assert kept == last_flushed
    assert written - kept <= CHUNK // record + 1, f"lost {written - kept} messages, more than one chunk"


def test_killed_mid_write_keeps_every_flushed_message_in_order(tmp_path: Path) -> None:
    proc = _start(tmp_path / "bag", stop_after=-1, period=0.05)
    assert proc.stdout is not None
    seen = 0
    flushes = 0
    deadline = time.monotonic() + 30
    for line in proc.stdout:
        kind, *numbers = line.split()
        if kind == "flushed":
            seen = int(numbers[0])
            flushes += 1
        if flushes >= 8 or time.monotonic() > deadline:
            break
    _kill(proc)
    assert flushes >= 8
    kept = _check_recovered(tmp_path / "bag", seen)
    assert kept >= seen


def test_recover_of_a_cut_closed_bag_keeps_complete_chunks(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag", chunk_bytes=CHUNK) as bag:
        bag.add_topic("/empact/measurement")
        for k in range(1000):
            bag.write_message("/empact/measurement", measurement(k))
    file = mcap_path(tmp_path / "bag")
    data = file.read_bytes()
    for fraction in (0.3, 0.6, 0.95):
        d = tmp_path / f"cut{fraction}"
        d.mkdir()
        (d / f"cut{fraction}.mcap").write_bytes(data[:int(len(data) * fraction)])
        report = recover(d)
        n = report.messages["/empact/measurement"]
        assert 0 < n < 1000 if fraction < 0.9 else n == 1000  # a cut in the summary section loses no message
        assert report.dropped_tail_bytes > 0
        assert list(read_bag(d)["/empact/measurement"]["stamp_ns"]) == [k * MS for k in range(n)]
        assert (d / f"cut{fraction}.mcap.damaged").exists()
    tiny = tmp_path / "tiny"
    tiny.mkdir()
    (tiny / "tiny.mcap").write_bytes(data[:100])
    with pytest.raises(BagError, match=r"tiny\.mcap: nothing recoverable"):
        recover(tiny)
