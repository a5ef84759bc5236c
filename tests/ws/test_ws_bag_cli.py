"""``empact analyze BAG --json | head``: a reader that stops early ends the command quietly, without a traceback."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from test_ws_bag_samples import measurement

from empact_ws.bag import BagWriter


def test_a_closed_stdout_pipe_ends_analyze_quietly_with_the_sigpipe_code(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("/empact/measurement")
        for k in range(300):
            bag.write_message("/empact/measurement", measurement(k))
    read, write = os.pipe()
    os.close(read)  # the reader is gone before anything is written, as after `head` has had its lines
    try:
        proc = subprocess.run([sys.executable, "-m", "empact_ws.cli", "analyze", str(tmp_path / "bag"), "--json"],
                              stdout=write, stderr=subprocess.PIPE, text=True, timeout=120, check=False)
    finally:
        os.close(write)
    assert "Traceback" not in proc.stderr, proc.stderr
    assert "BrokenPipeError" not in proc.stderr, proc.stderr
    assert proc.stderr == ""
    assert proc.returncode == 141  # 128 + SIGPIPE, what a shell reports for a tool stopped by a closed pipe
