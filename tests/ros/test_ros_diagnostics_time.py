"""/diagnostics run on sim time in lockstep: every node reports at the first sample and at each whole
second of sim time, stamped with it, so two runs of the same scenario give the same statuses — but for
the timing statuses (``<node>/timing``: wall-clock measurements beside every node's periodic status, with
their own verdict), which are compared here only for being there."""

from __future__ import annotations

from typing import Any

import pytest
from _graph_harness import graph

from empact_msgs_py.timing import TIMING_SUFFIX
from empact_msgs_py.types import DiagnosticLevel

pytestmark = pytest.mark.ros

MS = 1_000_000
DURATION_S = 2.1
NODES = {"disturbance": ("plant", "ratio_controller", "velocity_controller", "slip_controller", "scenario"),
         "ftp72": ("plant", "ratio_controller", "velocity_controller", "slip_controller", "driver", "strategy")}


def _run(context: Any, scenario: str) -> list[tuple[int, str, int, str, tuple[tuple[str, str], ...]]]:
    with graph(context, scenario, DURATION_S) as g:
        g.spin()
        statuses = list(g.monitor.statuses)
    for name in NODES[scenario]:  # the periodic statuses carry the timing; the first has nothing measured yet
        timed = [(stamp, s.values) for stamp, s in statuses if s.name == name + TIMING_SUFFIX]
        assert [stamp for stamp, _ in timed] == [0, 1000 * MS, 2000 * MS], name
        assert timed[0][1]["exec_count"] == "0", name
        assert all(int(v["exec_count"]) > 0 and float(v["exec_max_us"]) > 0 for _, v in timed[1:]), (name, timed)
        assert "period_mean_us" not in timed[1][1], name  # lockstep: no wall period to judge
    return sorted((stamp, s.name, int(s.level), s.message, tuple(sorted(s.values.items())))
                  for stamp, s in statuses if not s.name.endswith(TIMING_SUFFIX))


@pytest.mark.parametrize("scenario", list(NODES))
def test_two_lockstep_runs_give_the_same_diagnostics_on_sim_time(ros_context: Any, scenario: str) -> None:
    a = _run(ros_context, scenario)
    b = _run(ros_context, scenario)
    assert a == b  # stamps, levels, messages and values: nothing depends on how fast the run went
    for name in NODES[scenario]:
        stamps = [stamp for stamp, n, *_ in a if n == name]
        assert stamps == [0, 1000 * MS, 2000 * MS], name  # the first sample and each whole second
    sources = [(stamp, name, level) for stamp, name, level, *_ in a if name in ("scenario", "driver", "strategy")]
    assert all(level == DiagnosticLevel.OK for *_, level in sources), sources

