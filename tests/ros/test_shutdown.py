"""Every node starts, logs that it is ready, and exits 0 on SIGINT (as Ctrl-C would send);
the demo, stopped by Ctrl-C or SIGTERM while it drives, stops its graph and exits quietly."""

from __future__ import annotations

import ast
import os
import signal
import subprocess
import sys
import time

import pytest

from .graph import node_action

pytestmark = pytest.mark.ros

NODES = [
    ("paddy_planner", "planner", "planner ready"),
    ("paddy_tracker", "tracker", "tracker ready"),
    ("paddy_sim", "simulator", "simulating"),
    ("paddy_drivers", "cmd_watchdog", "watching"),
    ("paddy_drivers", "ellipse", "Ellipse-D on"),  # its port absent: it waits, reports
    ("paddy_drivers", "throttle", "servo down"),  # no servo on /dev/ttyUSB0: still serving
    ("paddy_drivers", "eps", "EPS on"),  # no SocketCAN here: it retries, reports, serves
]


@pytest.mark.parametrize(("pkg", "exe", "ready"), NODES, ids=[n[1] for n in NODES])
def test_node_logs_that_it_is_ready_and_exits_0_on_sigint(start_graph, pkg, exe, ready):
    graph = start_graph(node_action(pkg, exe))
    deadline = time.monotonic() + 20.0
    while ready not in graph.logs[exe].read_text() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert ready in graph.logs[exe].read_text()
    time.sleep(0.5)  # running, callbacks firing
    assert graph.stop() == {exe: 0}, graph.logs[exe].read_text()
    assert "shutting down" in graph.logs[exe].read_text()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["sigint", "sigterm"])
def test_the_demo_stops_its_graph_and_exits_quietly_on_a_signal(domain_id, tmp_path, sig):
    log = tmp_path / "demo.log"
    with log.open("w") as out:
        demo = subprocess.Popen([sys.executable, "-m", "paddy_bringup.demo",
                                 "--out", str(tmp_path / "out")], stdout=out, stderr=out)
    try:
        deadline = time.monotonic() + 120.0
        while "driving:" not in log.read_text() and time.monotonic() < deadline:
            assert demo.poll() is None, log.read_text()
            time.sleep(0.2)
        assert "driving:" in log.read_text()
        demo.send_signal(sig)
        assert demo.wait(timeout=30.0) == 130, log.read_text()
    finally:
        if demo.poll() is None:
            demo.kill()
    text = log.read_text()
    assert "Traceback" not in text and "interrupted; the graph is stopped" in text
    codes = ast.literal_eval(text.split("graph stopped; exit codes ", 1)[1].splitlines()[0])
    assert set(codes) == {"planner", "lockstep", "recorder"}  # the lockstep loop composed
    assert set(codes.values()) == {0}


BLOCKED_NODE = """
import time
from rclpy.node import Node
from paddy_bridge.node import run_nodes

class Stuck(Node):
    def __init__(self):
        super().__init__("stuck")
        self.get_logger().info("stuck ready")

    def destroy_node(self):
        wait_for_a_device_that_never_answers()

def wait_for_a_device_that_never_answers():
    time.sleep(3600.0)

raise SystemExit(run_nodes([Stuck]))
"""


def test_a_node_whose_clean_up_blocks_still_ends_and_says_where_it_blocked(domain_id, tmp_path):
    log = tmp_path / "stuck.log"
    with log.open("w") as out:
        node = subprocess.Popen([sys.executable, "-c", BLOCKED_NODE], stdout=out, stderr=out,
                                env={**os.environ, "ROS_DOMAIN_ID": str(domain_id)})
    try:
        deadline = time.monotonic() + 20.0
        while "stuck ready" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.1)
        node.send_signal(signal.SIGINT)
        assert node.wait(timeout=30.0) == 0
    finally:
        if node.poll() is None:
            node.kill()
    text = log.read_text()
    assert "shutdown took over" in text and "wait_for_a_device_that_never_answers" in text
