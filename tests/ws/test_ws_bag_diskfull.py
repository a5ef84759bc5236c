"""A full disk while writing or recovering a bag: one :class:`BagError`, the file kept up to its last good chunk.

The disk fills up in-process by letting ``os.write`` on files under ``tmp_path`` fail with ENOSPC after a
byte budget, and in a subprocess through ``RLIMIT_FSIZE`` (EFBIG); neither needs root or a mount.
"""

from __future__ import annotations

import errno
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from mcap.exceptions import EndOfFile
from mcap.stream_reader import StreamReader
from test_ws_bag_samples import MS, measurement

from empact_ws.bag import BagWriter, mcap_path, read_bag, recover
from empact_ws.errors import BagError

TOPIC = "/empact/measurement"


class _Disk:
    """``os.write`` that fails with ENOSPC once ``budget`` bytes have gone to files under ``root``."""

    def __init__(self, root: Path, real: Callable[[int, bytes], int]) -> None:
        self.root = str(root)
        self.real = real
        self.budget: int | None = None
        self.used = 0

    def __call__(self, fd: int, data: bytes) -> int:
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            target = ""
        if self.budget is None or not target.startswith(self.root):
            return self.real(fd, data)
        room = self.budget - self.used
        if room <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = self.real(fd, bytes(memoryview(data)[:room]))
        self.used += n
        return n


@pytest.fixture
def disk(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> _Disk:
    fake = _Disk(tmp_path, os.write)
    monkeypatch.setattr(os, "write", fake)
    return fake


def _fill(bag: BagWriter) -> None:
    for k in range(100_000):
        bag.write_message(TOPIC, measurement(k))


def _fill_a_new_bag(path: Path) -> None:
    with BagWriter(path, chunk_bytes=4096) as bag:
        bag.add_topic(TOPIC)
        _fill(bag)


def _ends_on_a_record(file: Path) -> int:
    """Records of a file cut at a record boundary (the mcap library's reader, CRCs checked)."""
    n = 0
    with file.open("rb") as f:
        reader = StreamReader(f, emit_chunks=True, validate_crcs=True)
        try:
            for _record in reader.records:
                n += 1
        except EndOfFile:
            assert f.tell() == file.stat().st_size
    return n


def test_disk_full_while_writing_is_one_error_and_keeps_the_good_chunks(tmp_path: Path, disk: _Disk) -> None:
    disk.budget = 60_000
    bag = BagWriter(tmp_path / "bag", chunk_bytes=8 * 1024).open()
    bag.add_topic(TOPIC)
    with pytest.raises(BagError) as err:
        _fill(bag)
    text = str(err.value)
    assert text.startswith(f"bag {tmp_path / 'bag'}: ")
    assert "No space left on device" in text
    assert err.value.__cause__ is None
    assert err.value.__suppress_context__
    kept = bag.flushed_messages
    assert kept > 0
    with pytest.raises(BagError, match="No space left on device"):
        bag.write_message(TOPIC, measurement(0))  # refused, not half-written
    stats = bag.close()  # no second error
    assert bag.close() == stats
    assert stats.messages == {TOPIC: kept}
    file = mcap_path(tmp_path / "bag")
    assert stats.file_bytes == file.stat().st_size <= disk.budget
    assert _ends_on_a_record(file) > 2
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    disk.budget = None
    report = recover(tmp_path / "bag")
    assert report.messages == {TOPIC: kept}
    assert list(read_bag(tmp_path / "bag")[TOPIC]["stamp_ns"]) == [k * MS for k in range(kept)]


def test_disk_full_while_closing_is_one_error(tmp_path: Path, disk: _Disk) -> None:
    bag = BagWriter(tmp_path / "bag", chunk_bytes=8 * 1024).open()
    bag.add_topic(TOPIC)
    for k in range(500):
        bag.write_message(TOPIC, measurement(k))
    bag.flush()
    disk.budget = 100  # the summary and footer do not fit
    with pytest.raises(BagError, match=rf"bag {tmp_path / 'bag'}: .*No space left on device") as err:
        bag.close()
    assert err.value.__cause__ is None
    assert err.value.__suppress_context__
    stats = bag.close()
    assert stats.messages == {TOPIC: 500}
    disk.budget = None
    assert recover(tmp_path / "bag").messages == {TOPIC: 500}


def test_context_manager_on_a_full_disk_raises_once(tmp_path: Path, disk: _Disk) -> None:
    disk.budget = 30_000
    with pytest.raises(BagError, match="No space left on device") as err:
        _fill_a_new_bag(tmp_path / "bag")
    assert not isinstance(err.value.__context__, BagError)
    assert not (tmp_path / "bag" / "metadata.yaml").exists()


def test_recover_on_a_full_disk_leaves_everything_as_it_was(tmp_path: Path, disk: _Disk) -> None:
    with BagWriter(tmp_path / "bag", chunk_bytes=8 * 1024) as bag:
        bag.add_topic(TOPIC)
        for k in range(2000):
            bag.write_message(TOPIC, measurement(k))
    (tmp_path / "bag" / "metadata.yaml").unlink()
    file = mcap_path(tmp_path / "bag")
    file.write_bytes(file.read_bytes()[: file.stat().st_size // 2])
    before = file.read_bytes()
    disk.used = 0
    disk.budget = 10_000
    with pytest.raises(BagError) as err:
        recover(tmp_path / "bag")
    text = str(err.value)
    assert str(file) in text
    assert "No space left on device" in text
    assert "\n" not in text
    assert err.value.__cause__ is None
    assert err.value.__suppress_context__
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]  # no bag.recovering/
    assert sorted(p.name for p in (tmp_path / "bag").iterdir()) == ["bag.mcap"]
    assert file.read_bytes() == before
    disk.budget = None
    assert recover(tmp_path / "bag").total_messages > 0


_CHILD = """
import resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
sys.path.insert(0, {tests!r})
from test_ws_bag_samples import measurement
from empact_ws.bag import BagWriter
with BagWriter({path!r}, chunk_bytes=8192) as bag:
    bag.add_topic("/empact/measurement")
    for k in range(200_000):
        bag.write_message("/empact/measurement", measurement(k))
"""


def test_a_file_size_limit_gives_one_traceback_of_one_bag_error(tmp_path: Path) -> None:
    limit = 150_000
    code = _CHILD.format(limit=limit, tests=str(Path(__file__).parent), path=str(tmp_path / "bag"))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          check=False)
    assert proc.returncode == 1
    err = proc.stderr
    assert err.count("Traceback") == 1, err
    assert "During handling" not in err, err
    assert "direct cause" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"empact_ws.errors.BagError: bag {tmp_path / 'bag'}: "), last
    assert os.strerror(errno.EFBIG) in last, last
    file = mcap_path(tmp_path / "bag")
    assert file.stat().st_size <= limit
    assert recover(tmp_path / "bag").total_messages > 0


def test_disk_full_closes_the_bag_in_place_with_the_reserve_given_back(tmp_path: Path, disk: _Disk,
                                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """The writer holds RESERVE_BYTES while it writes; given back after the failed write, they take the
    summary, footer and metadata.yaml of the chunks on disk, so the bag is closed without recover()."""
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    from empact_ws.bag import RESERVE_BYTES, bag_info, verify

    real_unlink = os.unlink

    def unlink(path: object, *args: object, **kwargs: object) -> None:
        real_unlink(path, *args, **kwargs)  # type: ignore[arg-type]
        if str(path).endswith(".reserve") and disk.budget is not None:
            disk.budget += RESERVE_BYTES  # the blocks the reserve held are free again

    monkeypatch.setattr(os, "unlink", unlink)
    bag = BagWriter(tmp_path / "bag", chunk_bytes=8 * 1024, custom_data={"empact.scenario": "shift"}).open()
    assert (tmp_path / "bag" / ".reserve").stat().st_size == RESERVE_BYTES
    bag.add_topic(TOPIC)
    disk.budget = 60_000
    with pytest.raises(BagError, match="the bag is closed with its") as err:
        _fill(bag)
    assert "recover" not in str(err.value)
    kept = bag.flushed_messages
    assert bag.close().messages == {TOPIC: kept}
    disk.budget = None
    assert sorted(p.name for p in (tmp_path / "bag").iterdir()) == ["bag.mcap", "metadata.yaml"]
    info = bag_info(tmp_path / "bag")  # closed: no recover needed
    assert info.topics[TOPIC][1] == kept
    assert info.custom_data["empact.scenario"] == "shift"
    verify(tmp_path / "bag")  # chunk, data-section and summary CRCs hold
    assert list(read_bag(tmp_path / "bag")[TOPIC]["stamp_ns"]) == [k * MS for k in range(kept)]
    with mcap_path(tmp_path / "bag").open("rb") as f:
        assert sum(1 for _ in make_reader(f, validate_crcs=True).iter_messages()) == kept
    with AnyReader([tmp_path / "bag"]) as reader:
        assert sum(1 for _ in reader.messages()) == kept
