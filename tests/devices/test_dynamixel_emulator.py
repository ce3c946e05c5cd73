"""The emulated MX-106 stepped by simulated time (as the simulator drives it for HIL): its
speed, moving speed limits, bus watchdog and instruction refusals."""

from __future__ import annotations

import math

import pytest

from paddy.devices.dynamixel.control_table import RAD_PER_TICK
from paddy.devices.dynamixel.faults import ALERT, P1PacketError, P2PacketError
from paddy.devices.dynamixel.packet import Command, Instruction, Protocol
from paddy.devices.emulators.mx106 import Mx106


def write(servo: Mx106, name: str, value: int):
    register = servo.table[name]
    width = 1 if servo.protocol is Protocol.ONE else 2
    params = register.address.to_bytes(width, "little") + register.encode(value)
    return servo.handle(Command(1, Instruction.WRITE, params))


@pytest.mark.parametrize("protocol", [Protocol.ONE, Protocol.TWO])
def test_position_moves_toward_the_goal_at_the_no_load_speed(protocol):
    servo = Mx106(protocol, position_rad=1.0, no_load_speed_rpm=45.0)
    write(servo, "torque_enable", 1)
    write(servo, "goal_position", 3000)
    servo.advance(0.1)
    # 45 rpm = 4.712 rad/s, so 0.4712 rad in 0.1 s
    assert servo.position_rad == pytest.approx(1.0 + 45 / 60 * 2 * math.pi * 0.1, abs=1e-9)
    servo.advance(1.0)
    assert servo.position_rad == pytest.approx(3000 * RAD_PER_TICK)
    assert servo.get("moving") == 0


def test_p1_moving_speed_limits_the_speed():
    servo = Mx106(Protocol.ONE, position_rad=0.5)
    write(servo, "torque_enable", 1)
    write(servo, "moving_speed", 100)  # 100 x 0.114 rpm = 11.4 rpm
    write(servo, "goal_position", 4000)
    servo.advance(0.5)
    assert servo.position_rad == pytest.approx(0.5 + 11.4 / 60 * 2 * math.pi * 0.5)


def test_without_torque_the_servo_does_not_move():
    servo = Mx106(Protocol.ONE, position_rad=1.0)
    write(servo, "goal_position", 3000)
    servo.advance(1.0)
    assert servo.position_rad == 1.0


def test_p2_bus_watchdog_stops_the_servo_and_locks_the_goal_until_cleared():
    servo = Mx106(Protocol.TWO, position_rad=0.5)
    write(servo, "torque_enable", 1)
    write(servo, "bus_watchdog", 5)  # 5 x 20 ms = 100 ms
    write(servo, "goal_position", 4000)
    servo.advance(0.05)
    assert servo.get("bus_watchdog") == 5
    servo.advance(0.06)  # 110 ms after the last instruction
    assert servo.get("bus_watchdog") == -1
    stopped = servo.position_rad
    servo.advance(0.5)
    assert servo.position_rad == pytest.approx(stopped, abs=RAD_PER_TICK)
    assert write(servo, "goal_position", 4000).error == P2PacketError.DATA_RANGE
    assert write(servo, "bus_watchdog", 0).error == 0
    assert write(servo, "goal_position", 4000).error == 0


def test_p1_ping_and_unknown_instruction():
    servo = Mx106(Protocol.ONE)
    assert servo.handle(Command(1, Instruction.PING)).error == 0
    assert servo.handle(Command(1, 0x42)).error == P1PacketError.INSTRUCTION
    assert servo.handle(Command(2, Instruction.PING)) is None  # another servo's
    assert servo.handle(Command(0xFE, Instruction.PING)) is None  # broadcast: no reply


def test_p2_eeprom_writes_need_torque_off_and_reads_beyond_the_table_are_refused():
    servo = Mx106(Protocol.TWO)
    write(servo, "torque_enable", 1)
    assert write(servo, "max_position_limit", 3000).error == P2PacketError.ACCESS
    assert servo.handle(Command(1, Instruction.READ, bytes([200, 0, 4, 0]))).error == (
        P2PacketError.ACCESS)


def test_p2_alert_bit_while_a_fault_is_latched():
    servo = Mx106(Protocol.TWO)
    servo.temperature_c = 90.0
    servo.advance(0.01)
    assert servo.handle(Command(1, Instruction.PING)).error == ALERT
