"""Fixtures for tests that start real node processes and talk to them over DDS.

Each test module gets its own ROS_DOMAIN_ID (so parallel runs cannot hear each other) and
its own rclpy Context with a client node; graphs are started from the installed
executables, exactly as `ros2 run` would find them.
"""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import can
import pytest
import rclpy
from paddy_bringup.launcher import Graph, LaunchDescription, NodeAction
from rclpy.context import Context
from rclpy.node import Node

pytestmark = pytest.mark.ros
MULTICAST = "224.0.0.0/4"
"""IPv4 multicast, which the emulated CAN bus between processes uses."""


def _multicast_works() -> bool:
    from paddy.sim.hil import HIL_CAN_GROUP

    try:
        bus = can.Bus(interface="udp_multicast", channel=HIL_CAN_GROUP, port=45999)
    except can.CanInitializationError:
        return False
    bus.shutdown()
    return True


@pytest.fixture(scope="session")
def can_between_processes() -> None:
    """The emulated CAN bus between processes (python-can's udp_multicast) needs a route for
    multicast; a machine without a default route has none, so the test adds one on loopback
    (as root, `ip route add 224.0.0.0/4 dev lo`)."""
    if not _multicast_works() and os.geteuid() == 0:
        subprocess.run(["ip", "route", "add", MULTICAST, "dev", "lo"], check=False,
                       capture_output=True)
    assert _multicast_works(), (f"no route for IPv4 multicast ({MULTICAST}): the emulated "
                                "CAN bus between processes cannot open")


@pytest.fixture(scope="module")
def domain_id() -> Iterator[int]:
    """A ROS domain of our own for this module's processes and client."""
    previous = os.environ.get("ROS_DOMAIN_ID")
    domain = 50 + (os.getpid() * 7 + int(time.time() * 1000)) % 50  # demo runs use 1..49
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    yield domain
    if previous is None:
        os.environ.pop("ROS_DOMAIN_ID", None)
    else:
        os.environ["ROS_DOMAIN_ID"] = previous


@pytest.fixture(scope="module")
def client(domain_id: int) -> Iterator[Node]:
    """A client node in its own Context, spun by `spin_until`."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node("test_client", context=context)
    yield node
    node.destroy_node()
    rclpy.shutdown(context=context)


@pytest.fixture
def start_graph(domain_id: int, tmp_path: Path) -> Iterator[Callable[..., Graph]]:
    """Start node processes (output in `graph.logs`); all are stopped at the end of the test."""
    graphs: list[Graph] = []

    def start(*nodes: NodeAction) -> Graph:
        graph = Graph(
            LaunchDescription(list(nodes)), env={"ROS_DOMAIN_ID": str(domain_id)},
            log_dir=tmp_path,
        )
        graphs.append(graph)
        return graph

    yield start
    for graph in graphs:
        graph.stop()
