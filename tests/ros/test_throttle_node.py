"""The throttle node as a process against the emulated MX-106R on a pty: a command moves
the servo to the machine's position for it; stale commands bring it to idle, latched until
`~/enable`; a vanished pty is reported and picked up again; bad commands are counted."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from paddy_msgs.msg import VehicleCommand
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from paddy.devices.dynamixel.control_table import RAD_PER_TICK
from paddy.devices.dynamixel.packet import Protocol
from paddy.devices.emulators.mx106 import Mx106, Mx106Emulator
from paddy.machine import default_machine

from .graph import call, node_action, spin_until

pytestmark = pytest.mark.ros

THROTTLE = default_machine().throttle
TOLERANCE_RAD = 2 * RAD_PER_TICK


@pytest.fixture
def servo(request, tmp_path: Path):
    protocol = getattr(request, "param", Protocol.ONE)
    emulator = Mx106Emulator(Mx106(protocol), link_path=tmp_path / "ttyDXL").start()
    yield emulator
    emulator.stop()


@pytest.fixture
def throttle(client, start_graph, servo):
    """The node on the emulated servo; (command publisher, joint states, diagnostics)."""
    start_graph(node_action("paddy_drivers", "throttle", params={
        "bus.port": servo.path, "bus.protocol": servo.servo.protocol.value,
        "bus.reply_timeout_ms": 50.0, "retry_s": 0.2, "watchdog.timeout_s": 0.3,
    }))
    joints: list[JointState] = []
    statuses: list[DiagnosticStatus] = []
    client.create_subscription(JointState, "joint_states", joints.append,
                               qos_profile_sensor_data)
    client.create_subscription(
        DiagnosticArray, "/diagnostics",
        lambda m: statuses.extend(s for s in m.status if s.name == "throttle: throttle servo"),
        10)
    commands = client.create_publisher(VehicleCommand, "cmd_safe", 10)
    assert spin_until(client, lambda: commands.get_subscription_count() > 0)
    return commands, joints, statuses


def at(servo: Mx106Emulator, position_rad: float) -> bool:
    with servo.lock:
        return abs(servo.servo.position_rad - position_rad) <= TOLERANCE_RAD


def value(status: DiagnosticStatus, key: str) -> str:
    return next(kv.value for kv in status.values if kv.key == key)


def drive(client, commands, throttle: float, condition, timeout_s: float = 10.0) -> bool:
    """Publish `throttle` every spin until `condition()` holds."""
    def sent_and_holds() -> bool:
        commands.publish(VehicleCommand(throttle=throttle))
        return condition()
    return spin_until(client, sent_and_holds, timeout_s)


@pytest.mark.parametrize("servo", [Protocol.ONE, Protocol.TWO], indirect=True, ids=["p1", "p2"])
def test_a_command_moves_the_servo_to_the_machines_position(client, servo, throttle):
    commands, joints, statuses = throttle
    # before any command: the servo is brought to idle, torque on
    assert spin_until(client, lambda: at(servo, THROTTLE.idle_rad) and servo.servo.torque_on)
    assert drive(client, commands, 0.5, lambda: at(servo, THROTTLE.position_rad(0.5)))
    assert drive(client, commands, 0.5, lambda: bool(joints) and abs(
        joints[-1].position[0] - THROTTLE.position_rad(0.5)) <= TOLERANCE_RAD)
    joint = joints[-1]
    assert joint.name == ["throttle_servo"]
    assert joint.effort[0] == pytest.approx(0.1 * 8.4, abs=0.05)  # holding load x stall torque
    assert drive(client, commands, 0.5, lambda: bool(statuses)
                 and statuses[-1].level == DiagnosticStatus.OK
                 and value(statuses[-1], "throttle") == "0.500")
    assert value(statuses[-1], "temperature_c") == "40"


def test_stale_commands_bring_idle_latched_until_enabled(client, servo, throttle):
    commands, _, statuses = throttle
    assert drive(client, commands, 0.8, lambda: at(servo, THROTTLE.position_rad(0.8)))
    # silence: within the timeout the goal is idle, and the servo gets there
    assert spin_until(client, lambda: at(servo, THROTTLE.idle_rad))
    # commands again: still idle, the latch holds
    assert not drive(client, commands, 0.8, lambda: not at(servo, THROTTLE.idle_rad),
                     timeout_s=1.0)
    assert drive(client, commands, 0.8, lambda: bool(statuses)
                 and statuses[-1].level == DiagnosticStatus.WARN, timeout_s=3.0)
    assert "latched until enabled" in statuses[-1].message
    assert at(servo, THROTTLE.idle_rad)
    enable = client.create_client(Trigger, "/throttle/enable")
    assert enable.wait_for_service(timeout_sec=5.0)
    drive(client, commands, 0.8, lambda: False, timeout_s=0.2)  # commands fresh again
    response = call(client, enable, Trigger.Request())
    assert response.success, response.message
    assert drive(client, commands, 0.8, lambda: at(servo, THROTTLE.position_rad(0.8)))


def test_a_vanished_pty_is_reported_and_picked_up_again(client, servo, throttle):
    commands, _, statuses = throttle
    assert drive(client, commands, 0.3, lambda: at(servo, THROTTLE.position_rad(0.3)))
    servo.unplug()
    assert spin_until(client, lambda: bool(statuses)
                      and statuses[-1].message.startswith("device down: "))
    assert statuses[-1].level == DiagnosticStatus.ERROR
    servo.plug()
    assert spin_until(client, lambda: statuses[-1].level != DiagnosticStatus.ERROR)
    assert value(statuses[-1], "connects") == "2" and value(statuses[-1], "losses") == "1"


def test_bad_throttle_values_are_counted_and_are_no_fresh_command(client, servo, throttle):
    commands, _, statuses = throttle
    assert drive(client, commands, 0.4, lambda: at(servo, THROTTLE.position_rad(0.4)))
    statuses.clear()
    # NaN throttles only: counted, never fed, so the commands go stale and idle follows
    assert drive(client, commands, math.nan, lambda: at(servo, THROTTLE.idle_rad)
                 and bool(statuses) and int(value(statuses[-1], "bad_commands")) > 0)
