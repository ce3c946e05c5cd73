"""The emulated EPS board: follows the commanded angle at the EPS rate limit, reports at its
rate, times out without commands, rejects bad frames, and takes injected faults."""

from __future__ import annotations

import math

import can
import pytest
from eps_rig import eps_rig, virtual_bus_pair

from paddy.devices.emulators.eps_board import EpsBoard
from paddy.devices.eps.protocol import EpsCommand, EpsFault, EpsProtocol, EpsState, Reject
from paddy.devices.eps.steering import SteeringRequest
from paddy.machine import default_machine

LEFT_10 = SteeringRequest(angle_rad=math.radians(10.0))


@pytest.fixture
def rig():
    yield from eps_rig()


def test_it_follows_the_command_at_the_eps_rate_limit(rig):
    rate = rig.machine.eps.steer_rate_rad_s  # 40 deg/s
    rig.run(LEFT_10, 0.1)  # the sequences start, the host sees the board, enables it
    assert rig.board.state is EpsState.ACTIVE
    start = rig.board.angle_rad
    rig.run(LEFT_10, 0.1)
    assert rig.board.angle_rad - start == pytest.approx(rate * 0.1)  # 4 deg in 0.1 s
    rig.run(LEFT_10, 0.5)
    assert rig.board.angle_rad == pytest.approx(math.radians(10.0))


def test_a_slower_commanded_rate_is_obeyed():
    machine = default_machine()
    host_bus, board_bus = virtual_bus_pair()
    host, board = EpsProtocol(), EpsBoard(board_bus, machine)
    slow = EpsCommand(enable=True, angle_rad=0.5, max_rate_rad_s=math.radians(10.0))
    for _ in range(11):
        host_bus.send(host.encode_command(slow))
        board.advance(0.01)
    assert board.angle_rad == pytest.approx(math.radians(10.0) * 0.1)  # steering from the 2nd
    host_bus.shutdown()
    board_bus.shutdown()


def test_the_target_is_clamped_to_the_steering_limit(rig):
    rig.run(SteeringRequest(angle_rad=1.2), 2.0)
    assert rig.board.angle_rad == pytest.approx(rig.machine.tractor.max_steer_rad)


def test_it_reports_at_its_status_rate(rig):
    rig.run(LEFT_10, 1.0)
    assert rig.board.sent == 50


def test_it_reports_the_sensor_voltage_of_its_angle(rig):
    rig.run(LEFT_10, 1.0)
    assert rig.steering.status.sensor_volts == pytest.approx(
        rig.machine.wheel_angle_sensor.volts_at(rig.board.angle_rad), abs=0.00125)


def test_without_commands_it_drops_to_disabled_with_a_command_timeout(rig):
    rig.run(LEFT_10, 0.2)  # the last command came at 0.18 s
    for _ in range(11):  # to 0.42 s: 240 ms without commands, within the 250 ms timeout
        rig.board.advance(0.02)
    assert rig.board.state is EpsState.ACTIVE
    rig.board.advance(0.02)
    assert rig.board.state is EpsState.DISABLED
    assert EpsFault.COMMAND_TIMEOUT in rig.board.faults
    held = rig.board.angle_rad
    rig.board.advance(0.5)
    assert rig.board.angle_rad == held


def test_it_comes_back_when_commands_resume(rig):
    rig.run(LEFT_10, 0.2)
    rig.board.advance(0.5)
    rig.run(LEFT_10, 0.04)
    assert rig.board.state is EpsState.ACTIVE
    assert EpsFault.COMMAND_TIMEOUT not in rig.board.faults


def test_disabled_commands_leave_it_ready_and_still(rig):
    rig.run(None, 0.5)  # the host's safe state before any target: enable 0
    assert rig.board.state is EpsState.READY
    assert rig.board.angle_rad == 0.0


def test_bad_command_frames_are_rejected_counted_and_flagged(rig):
    rig.run(LEFT_10, 0.1)
    bad = rig.steering.command_frame(SteeringRequest(angle_rad=-0.5), rig.now_s)
    bad.data[2] ^= 0x40
    rig.host_bus.send(bad)
    rig.listen()
    assert rig.board.rejected[Reject.CHECKSUM] == 1
    assert EpsFault.BAD_COMMAND in rig.steering.status.faults
    assert rig.board.target_rad == pytest.approx(math.radians(10.0))


@pytest.mark.parametrize(("inject", "fault"), [
    ({"sensor_volts": 4.95}, EpsFault.SENSOR_RANGE),
    ({"sensor_volts": 0.02}, EpsFault.SENSOR_RANGE),
    ({"faults": EpsFault.OVER_CURRENT}, EpsFault.OVER_CURRENT),
    ({"faults": EpsFault.OVER_TEMPERATURE}, EpsFault.OVER_TEMPERATURE),
])
def test_an_injected_fault_frees_the_motor_and_is_reported(rig, inject, fault):
    rig.run(LEFT_10, 0.1)
    rig.board.inject(**inject)
    held = rig.board.angle_rad
    rig.run(LEFT_10, 0.1)
    assert rig.steering.status.state is EpsState.FAULT
    assert fault in rig.steering.status.faults
    assert rig.board.angle_rad == held
    rig.board.inject()
    rig.run(LEFT_10, 0.1)
    assert rig.steering.status.state is EpsState.ACTIVE


def test_silence_stops_its_status_and_deafens_it(rig):
    rig.run(LEFT_10, 0.1)
    sent = rig.board.sent
    rig.board.inject(silent=True)
    rig.run(LEFT_10, 0.5)
    assert rig.board.sent == sent
    assert rig.board.state is EpsState.DISABLED  # it heard no command either


def test_the_plant_sets_the_measured_angle(rig):
    rig.run(LEFT_10, 0.1)
    rig.board.set_angle(math.radians(-3.0))
    rig.run(LEFT_10, 0.02)
    assert math.degrees(rig.steering.wheel_angle_rad(rig.now_s)) == pytest.approx(
        -3.0 + 40.0 * 0.02, abs=0.06)


def test_in_real_time_it_answers_on_its_own_thread():
    machine = default_machine()
    host_bus, board_bus = virtual_bus_pair()
    host, board = EpsProtocol(), EpsBoard(board_bus, machine)
    board.start()
    try:
        status = host_bus.recv(1.0)
        assert isinstance(status, can.Message)
        assert status.arbitration_id == host.status.frame_id
    finally:
        board.stop()
        host_bus.shutdown()
        board_bus.shutdown()
