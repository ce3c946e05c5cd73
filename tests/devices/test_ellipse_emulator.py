"""The emulated Ellipse-D over a real pseudo-terminal, read as the driver reads it."""

from __future__ import annotations

import math
import time

import pytest
import serial
from sbgecom_samples import FIELD_FRAME, LEVER_ARM_M

from paddy.devices.emulators.ellipse import (
    UTC_STATUS_VALID,
    Arc,
    EllipseConfig,
    EllipseEmulator,
    PtyEllipse,
    utc_time,
)
from paddy.devices.sbgecom.commands import CMD_0, Ack, OutputConf, OutputPort, OutputRate
from paddy.devices.sbgecom.logs import LOG_ECOM_0, EkfNav, ImuShort, LogId, UtcTime
from paddy.devices.sbgecom.navigation import NavigationSolution, Navigator, RtkState
from paddy.devices.sbgecom.stream import SbgStream

ARC = Arc(x=12.0, y=-4.0, yaw=0.7, speed=1.1, yaw_rate=0.08)
PERIOD_S = 0.005  # the Ellipse's 200 Hz main loop


def _drive(emulator: EllipseEmulator, seconds: float, trajectory=ARC, start_s: float = 0.0):
    """The emulator's bytes over `seconds` of the trajectory, stepped at 200 Hz."""
    out = b""
    for k in range(round(seconds / PERIOD_S)):
        pose, yaw_rate = trajectory(start_s + k * PERIOD_S)
        out += emulator.output(pose, yaw_rate=yaw_rate)
    return out


def _solutions(data: bytes, stream: SbgStream | None = None) -> list[NavigationSolution]:
    navigator = Navigator(LEVER_ARM_M, georef=FIELD_FRAME)
    stream = stream or SbgStream()
    out = [navigator.update(log) for log in stream.feed(data)]
    return [s for s in out if isinstance(s, NavigationSolution)]


def test_navigation_comes_at_20_hz_and_places_the_rear_axle_on_the_trajectory():
    emulator = EllipseEmulator(FIELD_FRAME, LEVER_ARM_M)
    solutions = _solutions(_drive(emulator, 2.0))
    assert len(solutions) == 40  # 2 s at 20 Hz
    for solution in solutions:
        truth, yaw_rate = ARC(solution.time_us * 1e-6)
        assert (solution.pose.x, solution.pose.y) == pytest.approx((truth.x, truth.y), abs=1e-3)
        assert math.remainder(solution.yaw - truth.yaw, math.tau) == pytest.approx(0, abs=1e-5)
        assert solution.velocity_body_mps[0] == pytest.approx(ARC.speed, abs=1e-4)
        assert solution.angular_velocity[2] == pytest.approx(yaw_rate, abs=1e-6)
        assert solution.valid and solution.rtk is RtkState.FIXED


@pytest.mark.parametrize("state", list(RtkState))
def test_the_rtk_state_set_on_the_emulator_reaches_the_solution(state):
    emulator = EllipseEmulator(FIELD_FRAME, LEVER_ARM_M)
    emulator.rtk = state
    assert {s.rtk for s in _solutions(_drive(emulator, 0.5))} == {state}


def test_a_pose_without_rtk_fixed_is_sent_as_rtk_float():
    emulator = EllipseEmulator(FIELD_FRAME, LEVER_ARM_M)
    lost = Arc(speed=1.0, rtk_fixed=False)
    assert {s.rtk for s in _solutions(_drive(emulator, 0.5, lost))} == {RtkState.FLOAT}


def test_a_dropout_sends_nothing():
    emulator = EllipseEmulator(FIELD_FRAME, LEVER_ARM_M)
    emulator.dropout = True
    assert _drive(emulator, 1.0) == b""


def test_corrupt_frames_are_rejected_and_no_solution_from_them_is_wrong():
    config = EllipseConfig(corrupt_probability=0.2, garbage_probability=0.2, seed=3)
    emulator = EllipseEmulator(FIELD_FRAME, LEVER_ARM_M, config)
    stream = SbgStream()
    solutions = _solutions(_drive(emulator, 5.0), stream)
    assert emulator.corrupted > 10 and emulator.garbage_bytes > 0
    counts = stream.counts()
    assert counts["bad_crc"] >= emulator.corrupted - counts["bad_etx"] - counts["oversize"]
    assert counts["logs_ok"] <= emulator.frames_out - emulator.corrupted
    assert 0 < len(solutions) < 100
    for solution in solutions:
        truth, _ = ARC(solution.time_us * 1e-6)
        assert (solution.pose.x, solution.pose.y) == pytest.approx((truth.x, truth.y), abs=1e-3)


def test_output_conf_is_acknowledged_and_changes_the_rate():
    emulator = EllipseEmulator(FIELD_FRAME, LEVER_ARM_M)
    command = OutputConf(OutputPort.A, LOG_ECOM_0, LogId.EKF_NAV, OutputRate.HZ_5)
    answer = SbgStream().feed(emulator.receive(command.frame().encode()))
    assert answer == [Ack(30, CMD_0, 0)]
    logs = SbgStream().feed(_drive(emulator, 2.0))
    assert sum(isinstance(log, EkfNav) for log in logs) == 10  # 2 s at 5 Hz
    assert sum(isinstance(log, ImuShort) for log in logs) == 40  # still 20 Hz
    unknown = OutputConf(OutputPort.A, LOG_ECOM_0, 99, OutputRate.HZ_5).frame().encode()
    assert not SbgStream().feed(emulator.receive(unknown))[0].ok


def test_the_emulator_over_a_pty_is_read_with_pyserial(tmp_path):
    device = PtyEllipse(EllipseEmulator(FIELD_FRAME, LEVER_ARM_M), tmp_path / "ellipse")
    port = serial.Serial(str(device.path), 115200, timeout=0.2)
    try:
        port.write(OutputConf(OutputPort.A, LOG_ECOM_0, LogId.EKF_NAV,
                              OutputRate.HZ_20).frame().encode())
        port.flush()
        stream, received = SbgStream(), []
        deadline = time.monotonic() + 2.0
        for k in range(200):  # 1 s of the trajectory, stepped by the test as a simulator would
            pose, yaw_rate = ARC(k * PERIOD_S)
            device.step(pose, yaw_rate=yaw_rate)
            received += stream.feed(port.read(port.in_waiting))
        while time.monotonic() < deadline and sum(isinstance(r, EkfNav) for r in received) < 20:
            received += stream.feed(port.read(max(1, port.in_waiting)))
        assert Ack(30, CMD_0, 0) in received
        assert sum(isinstance(r, EkfNav) for r in received) == 20
        assert stream.rejected == 0
    finally:
        port.close()
        device.unplug()


def test_a_vanished_pty_fails_the_reader_and_returns_at_the_same_path(tmp_path):
    device = PtyEllipse(EllipseEmulator(FIELD_FRAME, LEVER_ARM_M), tmp_path / "ellipse")
    port = serial.Serial(str(device.path), 115200, timeout=0.2)
    device.unplug()
    assert not device.path.exists()
    assert device.step(ARC(0.0)[0]) == 0
    with pytest.raises(serial.SerialException):
        for _ in range(3):
            port.read(1)
    port.close()
    device.plug()
    port = serial.Serial(str(device.path), 115200, timeout=0.5)
    try:
        device.step(ARC(10.0)[0])
        assert SbgStream().feed(port.read(4096))
    finally:
        port.close()
        device.unplug()


@pytest.mark.parametrize("utc_zero_s", [0.0, 1_797_000_000.25])
def test_the_epochs_utc_comes_from_the_utc_time_log(utc_zero_s):
    emulator = EllipseEmulator(FIELD_FRAME, LEVER_ARM_M, EllipseConfig(utc_zero_s=utc_zero_s))
    navigator = Navigator(LEVER_ARM_M, georef=FIELD_FRAME)
    epochs = [s for s in (navigator.update(log) for log in SbgStream().feed(_drive(emulator, 3.0)))
              if isinstance(s, NavigationSolution)]
    assert len(epochs) == 60
    for solution in epochs:
        assert navigator.unix_time_s(solution.time_us) == pytest.approx(
            utc_zero_s + solution.time_us * 1e-6, abs=1e-6)


def test_no_utc_is_known_before_a_valid_utc_time():
    navigator = Navigator(LEVER_ARM_M, georef=FIELD_FRAME)
    assert navigator.unix_time_s(1_000) is None
    navigator.update(UtcTime(1_000, 0, 2026, 1, 1, 0, 0, 0, 0, 0))  # clock not valid
    assert navigator.unix_time_s(1_000) is None
    navigator.update(UtcTime(1_000, UTC_STATUS_VALID, 2026, 13, 1, 0, 0, 0, 0, 0))
    assert navigator.unix_time_s(1_000) is None  # no date: ignored, never a crash
    navigator.update(utc_time(1_000, 10.0, 0))
    assert navigator.unix_time_s(2_001_000) == pytest.approx(12.0)
    assert navigator.unix_time_s(500) == pytest.approx(10.0 - 500e-6)  # just before it
