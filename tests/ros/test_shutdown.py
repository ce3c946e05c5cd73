"""Every node starts, logs that it is ready, and exits 0 on SIGINT (as Ctrl-C would send)."""

from __future__ import annotations

import time

import pytest

from .graph import node_action

pytestmark = pytest.mark.ros

NODES = [
    ("paddy_planner", "planner", "planner ready"),
    ("paddy_tracker", "tracker", "tracker ready"),
    ("paddy_sim", "simulator", "simulating"),
    ("paddy_drivers", "cmd_watchdog", "watching"),
]


@pytest.mark.parametrize(("pkg", "exe", "ready"), NODES, ids=[n[1] for n in NODES])
def test_node_logs_that_it_is_ready_and_exits_0_on_sigint(start_graph, pkg, exe, ready):
    graph = start_graph(node_action(pkg, exe))
    deadline = time.monotonic() + 20.0
    while ready not in graph.logs[exe].read_text() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert ready in graph.logs[exe].read_text()
    time.sleep(0.5)  # running, callbacks firing
    assert graph.stop() == {exe: 0}
    assert "shutting down" in graph.logs[exe].read_text()
