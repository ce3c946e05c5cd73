"""The eps node and the emulated EPS board on one python-can `virtual` bus (both in this test
process: the virtual bus does not cross processes): commands turn the wheels at the rate limit,
stale commands give the configured safe state until `~/enable`, a silent board is reported, a
failed bus is reopened."""

from __future__ import annotations

import itertools
import math
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

import can
import pytest
import rclpy
from checkers import eventually
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from paddy_drivers.eps_node import JOINT, EpsNode
from paddy_msgs.msg import VehicleCommand
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from paddy.devices.emulators.eps_board import EpsBoard
from paddy.devices.eps.protocol import EpsState
from paddy.machine import default_machine

pytestmark = pytest.mark.ros

_channels = itertools.count()
COMMAND_PERIOD_S = 0.05




@dataclass
class EpsGraph:
    """The node, a client that commands it at 20 Hz while `angle_rad` is set, and the board."""

    node: EpsNode
    client: Node
    board: EpsBoard
    angle_rad: float | None = None
    """What the client commands (None: it has gone silent)."""
    angles: list[tuple[float, float]] = field(default_factory=list)
    """(receive time s, position rad) of each joint_states message."""
    statuses: list[DiagnosticStatus] = field(default_factory=list)
    faults: list[DiagnosticStatus] = field(default_factory=list)

    def status(self) -> DiagnosticStatus | None:
        return self.statuses[-1] if self.statuses else None

    def value(self, key: str) -> str | None:
        status = self.status()
        return None if status is None else {v.key: v.value for v in status.values}.get(key)

    def enable(self) -> Trigger.Response:
        client = self.client.create_client(Trigger, "/eps/enable")
        assert client.wait_for_service(timeout_sec=5.0)
        future = client.call_async(Trigger.Request())
        assert eventually(future.done)
        return future.result()


@pytest.fixture(params=["hold"])
def eps_graph(request, domain_id: int) -> Iterator[EpsGraph]:
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    channel = f"eps-node-test-{next(_channels)}"
    board_bus = can.Bus(interface="virtual", channel=channel)
    board = EpsBoard(board_bus, default_machine())
    board.start()
    node = EpsNode(context=context, parameter_overrides=[
        Parameter("can.interface", value="virtual"), Parameter("can.channel", value=channel),
        Parameter("can.retry_s", value=0.1), Parameter("eps.safe_state", value=request.param),
    ])
    client = rclpy.create_node("eps_test_client", context=context)
    graph = EpsGraph(node, client, board)
    client.create_subscription(
        JointState, "joint_states",
        lambda m: graph.angles.append((time.monotonic(), m.position[m.name.index(JOINT)])),
        qos_profile_sensor_data)
    client.create_subscription(
        DiagnosticArray, "/diagnostics",
        lambda m: graph.statuses.extend(s for s in m.status if s.name == "eps: EPS steering"),
        10)
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    client.create_subscription(DiagnosticStatus, "/eps/faults", graph.faults.append, latched)
    commands = client.create_publisher(VehicleCommand, "cmd_safe", 10)

    def command() -> None:
        if graph.angle_rad is not None:
            commands.publish(VehicleCommand(steering_angle=graph.angle_rad))

    client.create_timer(COMMAND_PERIOD_S, command)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(client)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    yield graph
    executor.shutdown(timeout_sec=1.0)
    node.destroy_node()
    client.destroy_node()
    rclpy.shutdown(context=context)
    spinner.join(timeout=2.0)
    board.stop()
    board_bus.shutdown()


def steered_to(graph: EpsGraph, angle_deg: float) -> bool:
    graph.angle_rad = math.radians(angle_deg)
    return eventually(lambda: bool(graph.angles)
                    and graph.angles[-1][1] == pytest.approx(math.radians(angle_deg), abs=1e-3))


def test_a_command_turns_the_wheels_at_the_eps_rate_limit(eps_graph):
    assert steered_to(eps_graph, 0.0)
    eps_graph.angles.clear()
    assert steered_to(eps_graph, 12.0)
    moving = [(t, a) for t, a in eps_graph.angles if math.radians(2) < a < math.radians(10)]
    (t0, a0), (t1, a1) = moving[0], moving[-1]
    rate = default_machine().eps.steer_rate_rad_s  # 40 deg/s
    assert (a1 - a0) / (t1 - t0) == pytest.approx(rate, rel=0.25)
    assert eps_graph.board.state is EpsState.ACTIVE
    assert eventually(lambda: eps_graph.status() is not None
                    and eps_graph.status().level == DiagnosticStatus.OK)


def test_stale_commands_hold_the_last_angle_latched_until_enabled(eps_graph):
    assert steered_to(eps_graph, 8.0)
    eps_graph.angle_rad = None  # the commands stop
    assert eventually(lambda: eps_graph.value("latched") == "true")
    time.sleep(0.5)  # twice the board's own command timeout: the node keeps it steering
    assert eps_graph.board.state is EpsState.ACTIVE
    assert eps_graph.board.target_rad == pytest.approx(math.radians(8.0), abs=1e-3)

    eps_graph.angle_rad = math.radians(-5.0)  # fresh again: still latched, still holding
    time.sleep(0.3)
    assert eps_graph.board.target_rad == pytest.approx(math.radians(8.0), abs=1e-3)
    assert eps_graph.enable().success
    assert steered_to(eps_graph, -5.0)


@pytest.mark.parametrize("eps_graph", ["release"], indirect=True)
def test_stale_commands_release_the_steering_latched_until_enabled(eps_graph):
    assert steered_to(eps_graph, 8.0)
    eps_graph.angle_rad = None
    assert eventually(lambda: eps_graph.board.state is EpsState.READY)  # motor free
    eps_graph.angle_rad = math.radians(3.0)
    time.sleep(0.3)
    assert eps_graph.board.state is EpsState.READY
    assert eps_graph.enable().success
    assert steered_to(eps_graph, 3.0)


def test_enable_is_refused_while_commands_are_stale(eps_graph):
    assert steered_to(eps_graph, 1.0)
    eps_graph.angle_rad = None
    assert eventually(lambda: eps_graph.value("latched") == "true")
    response = eps_graph.enable()
    assert not response.success and "no fresh command" in response.message


def test_a_silent_board_is_reported_and_latches_the_safe_state(eps_graph):
    assert steered_to(eps_graph, 4.0)
    eps_graph.board.inject(silent=True)
    assert eventually(lambda: eps_graph.status() is not None
                    and eps_graph.status().level == DiagnosticStatus.ERROR
                    and "board status stale" in eps_graph.status().message)
    assert eventually(lambda: bool(eps_graph.faults)
                    and "board status stale" in eps_graph.faults[-1].message)
    angles, faults = len(eps_graph.angles), len(eps_graph.faults)
    time.sleep(0.3)
    assert len(eps_graph.angles) == angles  # no angle published without a status
    assert len(eps_graph.faults) == faults  # the faults published once, on their change
    eps_graph.board.inject()  # it speaks again: reported OK, motion latched until enabled
    assert eventually(lambda: eps_graph.faults[-1].level == DiagnosticStatus.OK)
    assert eps_graph.value("latched") == "true"
    assert eps_graph.enable().success


def test_a_failed_bus_is_reopened_by_itself(eps_graph):
    assert steered_to(eps_graph, 2.0)
    bus = eps_graph.node._link.port()  # the node's own bus: make its next read fail

    def fail(timeout: float | None = None) -> can.Message:
        raise can.CanOperationError("Network is down [Error Code 100]")

    bus.recv = fail
    assert eventually(lambda: eps_graph.value("connects") == "2"
                    and eps_graph.value("losses") == "1")
    eps_graph.angles.clear()
    assert eventually(lambda: len(eps_graph.angles) > 5)  # the angle flows again
