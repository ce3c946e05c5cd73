"""Hardware in the loop: the plant's devices emulated and driven in their own bytes by the
drivers' own code (Ellipse frames read off a pty, EPS frames on a CAN bus, servo packets on
a pty)."""

from __future__ import annotations

import itertools
import math
import time

import pytest
import serial
from sbgecom_samples import FIELD_FRAME

from paddy.devices.can_bus import CanBusConfig, open_bus
from paddy.devices.dynamixel.client import BusConfig
from paddy.devices.eps.steering import EpsConfig, EpsSteering, SteeringRequest
from paddy.devices.sbgecom.navigation import NavigationSolution, Navigator
from paddy.devices.sbgecom.stream import SbgStream
from paddy.devices.throttle import ThrottleConfig, ThrottleDriver
from paddy.machine import default_machine
from paddy.signals import PoseSample, VehicleCommand
from paddy.sim.hil import HilConfig, HilDevices
from paddy.sim.vehicle import VehicleState

PERIOD_S = 0.05
_channels = itertools.count()


@pytest.fixture
def rig(tmp_path):
    """The emulated devices and, on the drivers' side, an Ellipse reader, the host's EPS
    steering on the same (virtual) bus and the throttle driver."""
    machine = default_machine()
    channel = f"hil-test-{next(_channels)}"
    config = HilConfig(ellipse_port=str(tmp_path / "ellipse"),
                       servo_port=str(tmp_path / "throttle"),
                       can=CanBusConfig(interface="virtual", channel=channel),
                       crs=FIELD_FRAME.crs, origin_easting=FIELD_FRAME.origin_e,
                       origin_northing=FIELD_FRAME.origin_n)
    with HilDevices(machine, config, VehicleState(steer=0.1)) as devices:
        eps = EpsSteering(EpsConfig(), machine)
        host = open_bus(CanBusConfig(interface="virtual", channel=channel),
                        bitrate_bps=500_000, can_filters=eps.protocol.status.can_filters)
        throttle = ThrottleDriver(ThrottleConfig(bus=BusConfig(
            port=config.servo_port, reply_timeout_ms=100.0)), machine.throttle)
        ins = serial.Serial(config.ellipse_port, timeout=0.0)
        yield machine, devices, eps, host, throttle, ins
        ins.close()
        throttle.close()
        host.shutdown()


def _hear(eps: EpsSteering, host, now_s: float) -> None:
    """The host takes in the board's status frames."""
    time.sleep(0.01)
    while (frame := host.recv(0.0)) is not None:
        eps.receive(frame, now_s)


def _period(devices: HilDevices, k: int) -> VehicleState:
    truth = VehicleState(x=1.0 + 0.05 * k, y=2.0, heading=0.3, speed=1.0, steer=0.1, t=k * 0.05)
    sample = PoseSample(x=truth.x, y=truth.y, yaw=truth.heading, speed=truth.speed,
                        stamp_s=truth.t)
    devices.sense(truth, sample, PERIOD_S)
    return truth


def test_the_drivers_writes_answer_a_period_and_become_the_plants_command(rig):
    machine, devices, eps, host, throttle, _ = rig
    throttle.step(0.0)  # opened and at idle
    host.send(eps.command_frame(SteeringRequest(angle_rad=0.0), 0.0))  # starts the counter
    _period(devices, 0)
    _hear(eps, host, 0.0)
    assert eps.status is not None and not devices.answered()
    host.send(eps.command_frame(SteeringRequest(angle_rad=0.2), 0.0))
    assert not devices.answered()  # the servo not yet written
    throttle.step(0.5)
    deadline = time.monotonic() + 2.0
    while not devices.answered() and time.monotonic() < deadline:
        time.sleep(0.001)
    assert devices.answered()
    received = VehicleCommand(steering_rad=0.0, speed_mps=9.0, throttle=0.9, direction=1,
                              hitch=True, safe_stop=False)
    command = devices.command(received)
    assert command.steering_rad == pytest.approx(0.2, abs=1e-4)  # 0.01 deg steps on the bus
    assert command.throttle == pytest.approx(0.5, abs=1e-3)  # one encoder tick
    assert command.speed_mps == pytest.approx(0.5 * machine.throttle.full_speed_mps, abs=2e-3)
    assert (command.direction, command.hitch, command.safe_stop) == (1, True, False)
    _period(devices, 1)
    assert not devices.answered()  # a new period waits for new writes


def test_a_board_that_is_not_steering_leaves_the_wheels_held(rig):
    _, devices, eps, host, _, _ = rig
    _period(devices, 0)
    host.send(eps.command_frame(None, 0.0))  # no board status yet: not enabled
    command = devices.command(VehicleCommand(steering_rad=0.3))
    assert math.isnan(command.steering_rad)  # no valid command yet: the board is disabled


def test_the_ellipse_sends_each_sample_as_the_driver_reads_it(rig):
    machine, devices, _, _, _, ins = rig
    navigator = Navigator(machine.ins.lever_arm_m, georef=FIELD_FRAME)
    stream = SbgStream()
    truths = [_period(devices, k) for k in range(10)]
    time.sleep(0.05)
    solutions = [s for s in (navigator.update(log) for log in stream.feed(ins.read(1 << 16)))
                 if isinstance(s, NavigationSolution)]
    assert len(solutions) >= 9  # the first epoch may lack its IMU sample
    for solution in solutions:
        truth = truths[round(solution.time_us * 1e-6 / PERIOD_S)]
        assert (solution.pose.x, solution.pose.y) == pytest.approx((truth.x, truth.y), abs=1e-3)
        assert solution.yaw == pytest.approx(truth.heading, abs=1e-5)
