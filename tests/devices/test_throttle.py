"""The throttle on its servo: the machine's travel (never a copy of it), the servo's limits
set to that travel, idle as the safe state, and the driver's connection that comes back by
itself after the adapter vanishes or the servo stops answering."""

from __future__ import annotations

import math
import time

import pytest

from paddy.devices.dynamixel.control_table import RAD_PER_TICK
from paddy.devices.dynamixel.packet import Protocol
from paddy.devices.emulators.mx106 import ARRIVED_TICKS
from paddy.devices.throttle import ThrottleConfig, ThrottleDriver
from paddy.errors import ConfigError
from paddy.machine import default_machine

THROTTLE = default_machine().throttle  # idle 90 deg, full 210 deg in the shipped machine.yaml
ARRIVED_RAD = (ARRIVED_TICKS + 1.0) * RAD_PER_TICK
"""How far from the commanded position a servo that says it stopped may be: within its
moving threshold of the goal register, the goal and the present position each rounded to a
tick."""


def run_until(driver: ThrottleDriver, throttle, condition, timeout_s: float = 5.0):
    """Step the driver (as the node's timer does) until `condition(reading)` holds."""
    deadline = time.monotonic() + timeout_s
    reading = None
    while time.monotonic() < deadline:
        reading = driver.step(throttle)
        if reading is not None and condition(reading):
            return reading
        time.sleep(0.01)
    raise AssertionError(f"not reached; last {reading}, error {driver.error!r}")


@pytest.fixture
def driver(servo, bus_of):
    driver = ThrottleDriver(ThrottleConfig(bus=bus_of(servo), retry_s=0.05), THROTTLE)
    yield driver
    driver.close()


def test_a_throttle_drives_the_servo_to_the_machines_position(driver, servo):
    reading = run_until(driver, 0.5, lambda r: not r.servo.moving and r.servo.torque_on)
    assert reading.servo.position_rad == pytest.approx(THROTTLE.position_rad(0.5),
                                                       abs=ARRIVED_RAD)
    assert reading.throttle == pytest.approx(0.5, abs=0.01)
    assert reading.effort_nm == pytest.approx(0.1 * 8.4, abs=0.02)


@pytest.mark.parametrize("throttle", [None, math.nan, -0.3])
def test_no_command_or_a_bad_one_holds_idle(driver, servo, throttle):
    reading = run_until(driver, throttle, lambda r: not r.servo.moving and r.servo.torque_on)
    assert reading.servo.position_rad == pytest.approx(THROTTLE.idle_rad, abs=ARRIVED_RAD)
    assert reading.throttle == pytest.approx(0.0, abs=1e-3)  # within a tick of idle


def test_more_than_full_throttle_stops_at_full(driver, servo):
    reading = run_until(driver, 7.0, lambda r: not r.servo.moving and r.servo.torque_on)
    assert reading.servo.position_rad == pytest.approx(THROTTLE.full_rad, abs=ARRIVED_RAD)


def test_the_servos_limits_are_set_to_the_throttle_travel(driver, servo):
    run_until(driver, 0.0, lambda r: r.servo.torque_on)
    low, high = {Protocol.ONE: ("cw_angle_limit", "ccw_angle_limit"),
                 Protocol.TWO: ("min_position_limit", "max_position_limit")}[
        servo.servo.protocol]
    # 90 deg / 0.0879 deg = 1024 ticks, 210 deg = 2389.3 -> 2390 (rounded outward)
    assert (servo.servo.get(low), servo.servo.get(high)) == (1024, 2390)


def test_p2_arms_the_bus_watchdog(start_servo, bus_of):
    servo = start_servo(Protocol.TWO)
    driver = ThrottleDriver(ThrottleConfig(bus=bus_of(servo), bus_watchdog_ms=200), THROTTLE)
    run_until(driver, 0.0, lambda r: r.servo.torque_on)
    assert servo.servo.get("bus_watchdog") == 10  # 200 ms / 20 ms
    driver.close()


def test_a_vanished_adapter_is_reported_and_picked_up_again(driver, servo):
    run_until(driver, 0.2, lambda r: r.servo.torque_on)
    servo.unplug()
    assert driver.step(0.2) is None
    assert not driver.link.connected and driver.link.losses == 1
    assert "read state" in driver.link.reason or "write goal_position" in driver.link.reason
    servo.plug()  # a new pty behind the same symlink
    reading = run_until(driver, 0.2, lambda r: True)
    assert driver.link.connects == 2
    assert reading.servo.torque_on


def test_a_silent_servo_counts_as_lost_after_lost_after_failures(servo, bus_of):
    driver = ThrottleDriver(ThrottleConfig(bus=bus_of(servo), lost_after=3, retry_s=0.05),
                            THROTTLE)
    run_until(driver, 0.0, lambda r: True)
    servo.drop_replies = 1000
    for _ in range(2):
        assert driver.step(0.0) is None
    assert driver.link.connected and driver.error.endswith("no reply")
    assert driver.step(0.0) is None
    assert not driver.link.connected and driver.counts.timeouts == 3
    servo.drop_replies = 0
    run_until(driver, 0.0, lambda r: True)
    assert driver.link.connects == 2
    driver.close()


@pytest.mark.parametrize(("change", "message"), [
    ({"bus_watchdog_ms": 30}, "multiple of 20"),
    ({"retry_s": 0.0}, "retry_s must be > 0"),
])
def test_throttle_config_refuses_impossible_values(change, message):
    with pytest.raises(ConfigError, match=message):
        ThrottleConfig(**change)


def test_a_simulator_steps_the_servo_and_reads_the_throttle_it_set(start_servo, bus_of):
    # hardware-in-the-loop: the servo moves only when the simulator advances it
    servo = start_servo(Protocol.ONE, realtime=False, position_rad=THROTTLE.idle_rad)
    driver = ThrottleDriver(ThrottleConfig(bus=bus_of(servo)), THROTTLE)
    assert driver.step(1.0) is not None  # goal written at full throttle
    assert servo.position_rad == THROTTLE.idle_rad  # no simulated time yet
    servo.advance(0.2)
    # 45 rpm no-load = 4.712 rad/s: 0.942 rad of the 2.094 rad travel in 0.2 s
    moved = 45.0 / 60.0 * 2.0 * math.pi * 0.2
    assert servo.position_rad == pytest.approx(THROTTLE.idle_rad + moved, abs=RAD_PER_TICK)
    throttle = THROTTLE.throttle_at(servo.position_rad)
    assert throttle * THROTTLE.full_speed_mps == pytest.approx(
        moved / (THROTTLE.full_rad - THROTTLE.idle_rad) * THROTTLE.full_speed_mps, abs=0.01)
    assert driver.step(1.0).throttle == pytest.approx(throttle, abs=0.001)  # whole ticks
    driver.close()
