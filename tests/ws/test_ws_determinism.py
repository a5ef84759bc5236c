"""Two lockstep runs of one scenario and seed give the same bag: every topic, ``/diagnostics`` included,
message for message (log time and bytes), as SPEC §3 promises for lockstep — except the nodes' timing
statuses on ``/diagnostics`` (``<node>/timing``, :meth:`empact_msgs_py.timing.TimingWindow.status`), which
carry wall-clock measurements of the machine running the graph: those messages are compared field by field
with the timing statuses left out."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import pytest

from empact_msgs_py.timing import TIMING_SUFFIX
from empact_ws.bag import TYPESTORE, mcap_path
from empact_ws.run.graph import GraphOptions, run_graph

pytestmark = pytest.mark.ros

DURATION_S = 2.5
"""Long enough for /diagnostics at 0, 1 and 2 s of sim time."""


def _messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """``{topic: [(log time, CDR bytes), ...]}`` in file order, read by the ``mcap`` library itself."""
    from mcap.reader import make_reader

    out: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    with mcap_path(bag).open("rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            out[channel.topic].append((message.log_time, bytes(message.data)))
    return dict(out)


def _array(data: bytes) -> Any:
    """A ``/diagnostics`` message (rosbags' DiagnosticArray)."""
    return TYPESTORE.deserialize_cdr(data, "diagnostic_msgs/msg/DiagnosticArray")


def _without_timing(data: bytes) -> tuple[object, ...]:
    """A ``/diagnostics`` message's content without its timing statuses: stamp, and per other status its
    level, name, message, hardware id and values in order."""
    msg = _array(data)
    return ((msg.header.stamp.sec, msg.header.stamp.nanosec),
            *((int(st.level), st.name, st.message, st.hardware_id,
               tuple((kv.key, kv.value) for kv in st.values)) for st in msg.status
              if not st.name.endswith(TIMING_SUFFIX)))


@pytest.mark.parametrize("scenario", ["disturbance", "ftp72"])
def test_two_lockstep_runs_give_identical_bags_on_every_topic(scenario: str, tmp_path: Path, ros_domain: int) -> None:
    bags = []
    for name in ("a", "b"):
        bag = tmp_path / name
        run_graph(GraphOptions(scenario=scenario, bag=bag, duration_s=DURATION_S, seed=7, progress=False,
                               domain_id=ros_domain))
        bags.append(_messages(bag))
    a, b = bags
    assert sorted(a) == sorted(b)
    assert len(a["/diagnostics"]) >= 3 * 4, "every node reports at 0, 1 and 2 s of sim time"
    statuses = [(t, st) for t, data in a["/diagnostics"] for st in _array(data).status]
    timed = {st.name for t, st in statuses if t == 1_000_000_000 and "exec_mean_us" in {kv.key for kv in st.values}}
    assert len(timed) >= 4, f"the periodic statuses carry the timing values: {sorted(timed)}"
    for topic in a:
        assert len(a[topic]) == len(b[topic]), topic
        content = _without_timing if topic == "/diagnostics" else bytes
        for i, (x, y) in enumerate(zip(a[topic], b[topic], strict=True)):
            assert (x[0], content(x[1])) == (y[0], content(y[1])), \
                f"{topic}: message #{i} differs (log time {x[0]} vs {y[0]})"
        times = [t for t, _ in a[topic]]
        assert times == sorted(times), f"{topic}: log time goes back"
