"""The client over dynamixel-sdk against the emulated MX-106 on a real pty, both protocols:
reads and writes, the error bits, and dropouts, corruption and a vanished port, each one
counted and reported in one line, never a crash, never a wrong value."""

from __future__ import annotations

import math

import pytest
from checkers import eventually

from paddy.devices.dynamixel.client import (
    BusConfig,
    PortLostError,
    ServoClient,
    ServoError,
)
from paddy.devices.dynamixel.control_table import RAD_PER_TICK
from paddy.devices.dynamixel.faults import HardwareError
from paddy.devices.dynamixel.packet import Protocol
from paddy.errors import ConfigError


def test_open_pings_and_checks_the_model(client, servo):
    assert client.ping() == {Protocol.ONE: 320, Protocol.TWO: 321}[servo.servo.protocol]


def test_a_goal_moves_the_servo_and_the_state_reads_it_back(client, servo):
    client.write("torque_enable", 1)
    client.write("goal_position", 3000)
    assert eventually(lambda: not client.read_state().moving)
    state = client.read_state()
    assert state.position_rad == pytest.approx(3000 * RAD_PER_TICK, abs=RAD_PER_TICK)
    assert state.goal_rad == pytest.approx(3000 * RAD_PER_TICK)
    assert state.torque_on and not state.hardware_errors
    assert state.voltage_v == pytest.approx(12.0) and state.temperature_c == 40.0
    assert state.load == pytest.approx(0.1, abs=0.002)  # the emulator's holding load
    assert client.read("goal_position") == {"goal_position": 3000}


def test_a_refused_write_is_a_one_line_servo_error(client, servo):
    with pytest.raises(ServoError) as refused:
        client.write("goal_position", 5000)  # beyond the 0..4095 limits
    assert refused.value.kind == "refused"
    assert "write goal_position=5000: refused: " in str(refused.value)
    assert "\n" not in str(refused.value)
    assert client.counts.refused == 1


def test_overload_turns_the_torque_off_and_is_reported(client, servo):
    client.write("torque_enable", 1)
    servo.servo.overload = True
    assert eventually(lambda: not client.read_state().torque_on)
    state = client.read_state()
    assert state.hardware_errors == HardwareError.OVERLOAD
    assert state.errors == "overload"


def test_overheating_above_the_temperature_limit_is_reported(client, servo):
    servo.servo.temperature_c = 85.0  # limit 80 deg C
    assert eventually(lambda: client.read_state().temperature_c == 85.0)
    assert client.read_state().hardware_errors == HardwareError.OVERHEATING


def test_p2_hardware_error_stays_latched_until_reboot(start_servo, bus_of):
    servo = start_servo(Protocol.TWO)
    client = ServoClient(bus_of(servo))
    client.open()
    client.write("torque_enable", 1)
    servo.servo.overload = True
    assert eventually(lambda: not client.read_state().torque_on)
    servo.servo.overload = False
    assert client.read_state().hardware_errors == HardwareError.OVERLOAD  # latched
    with pytest.raises(ServoError, match="refused: result fail"):
        client.write("torque_enable", 1)
    client.reboot()
    assert not client.read_state().hardware_errors
    client.write("torque_enable", 1)
    assert client.read_state().torque_on


def test_a_dropout_is_counted_as_a_timeout_and_the_next_exchange_works(client, servo):
    servo.drop_replies = 1
    with pytest.raises(ServoError) as dropped:
        client.read_state()
    assert dropped.value.kind == "timeout" and str(dropped.value).endswith("read state: no reply")
    assert client.counts.timeouts == 1
    assert client.read_state().position_rad == pytest.approx(math.pi)


def test_a_corrupt_reply_is_counted_and_no_value_comes_of_it(client, servo):
    servo.corrupt_replies = 1
    with pytest.raises(ServoError) as corrupt:
        client.read("present_position")
    assert corrupt.value.kind == "corrupt"
    assert client.counts.corrupt == 1
    assert client.read("present_position") == {"present_position": 2048}


def test_a_vanished_port_is_port_lost_not_a_crash(client, servo):
    servo.unplug()
    with pytest.raises(PortLostError, match=r"^servo 1 on .*ttyDXL: read state: "):
        client.read_state()
    assert client.counts.port_errors == 1


def test_opening_a_missing_port_is_port_lost(tmp_path):
    with pytest.raises(PortLostError, match="nothing-here"):
        ServoClient(BusConfig(port=str(tmp_path / "nothing-here"))).open()


def test_a_servo_speaking_the_other_protocol_does_not_answer(start_servo, bus_of):
    servo = start_servo(Protocol.TWO)
    with pytest.raises(ServoError, match="ping: no reply"):
        ServoClient(bus_of(servo, protocol=1)).open()


@pytest.mark.parametrize(("change", "message"), [
    ({"baud_bps": 4500000}, "baud_bps 4500000 is not one of"),
    ({"protocol": 3}, "protocol must be 1 or 2"),
    ({"servo_id": 253}, "servo_id must be 0..252"),
    ({"port": ""}, "port must name a serial device"),
])
def test_bus_config_refuses_what_the_sdk_or_the_servo_cannot_do(change, message):
    with pytest.raises(ConfigError, match=message):
        BusConfig(**change)
