"""/diagnostics run on sim time in lockstep: every node reports at the first sample and at each whole
second of sim time, stamped with it, so two runs of the same scenario give the same statuses."""

from __future__ import annotations

from typing import Any

import pytest
from _graph_harness import graph

from empact_msgs_py.types import DiagnosticLevel

pytestmark = pytest.mark.ros

MS = 1_000_000
DURATION_S = 2.1
NODES = {"disturbance": ("plant", "ratio_controller", "velocity_controller", "slip_controller", "scenario"),
         "ftp72": ("plant", "ratio_controller", "velocity_controller", "slip_controller", "driver", "strategy")}


def _run(context: Any, scenario: str) -> list[tuple[int, str, int, str, tuple[tuple[str, str], ...]]]:
    with graph(context, scenario, DURATION_S) as g:
        g.spin()
        return sorted((stamp, s.name, int(s.level), s.message, tuple(sorted(s.values.items())))
                      for stamp, s in g.monitor.statuses)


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

