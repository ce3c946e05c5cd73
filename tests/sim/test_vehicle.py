"""The simulated tractor: kinematics, sideslip, actuators, speed."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from paddy.errors import ConfigError
from paddy.machine import default_machine
from paddy.signals import FORWARD, REVERSE, VehicleCommand
from paddy.sim.vehicle import (
    SOILS,
    Soil,
    SoilCondition,
    Vehicle,
    VehicleConfig,
    VehicleState,
    steady_sideslip,
)


def drive(command: VehicleCommand, seconds: float, *, soil: Soil = Soil.DRY, **config) -> Vehicle:
    vehicle = Vehicle(VehicleConfig(soil=SOILS[soil], **config), VehicleState(),
                      rng=np.random.default_rng(0))
    vehicle.apply(command)
    vehicle.advance(round(seconds / vehicle.config.step_s))
    return vehicle


def go(speed: float = 1.0, steer: float = 0.0, direction: int = FORWARD, **kw) -> VehicleCommand:
    return VehicleCommand(steering_rad=steer, speed_mps=speed, direction=direction,
                          safe_stop=False, **kw)


def test_straight_ahead_the_tractor_moves_at_the_ground_speed():
    v = drive(go(1.0), 20.0)
    grip = 1.0 - SOILS[Soil.DRY].longitudinal_slip
    assert v.state.speed == pytest.approx(grip, rel=1e-3)
    assert v.state.y == pytest.approx(0.0, abs=1e-9) and v.state.heading == pytest.approx(0.0)
    # first-order speed response: about tau of lost distance behind a jump to full speed
    assert v.state.x == pytest.approx(grip * (20.0 - 0.6), rel=0.05)


def test_reverse_moves_backwards():
    v = drive(go(0.5, direction=REVERSE), 10.0)
    assert v.state.speed < 0 and v.state.x < -3.0


def test_a_safe_stop_command_brings_the_tractor_to_rest():
    v = drive(go(1.0), 10.0)
    v.apply(VehicleCommand(steering_rad=0.0, speed_mps=1.0, direction=FORWARD, safe_stop=True))
    v.advance(1000)
    assert abs(v.state.speed) < 1e-3


def test_the_steering_actuator_is_rate_limited_lagged_and_stopped_at_35_deg():
    v = drive(go(0.0, steer=math.radians(80.0)), 0.1)
    assert v.state.steer <= math.radians(40.0) * 0.1 + 1e-9  # 40 deg/s
    v.advance(300)
    assert v.state.steer == pytest.approx(math.radians(35.0), abs=1e-4)


def test_a_slow_steady_turn_has_the_kinematic_radius():
    steer = math.radians(20.0)
    v = drive(go(0.3, steer=steer), 30.0)
    radius = 0.3 * 0.97 / v.state.yaw_rate
    assert radius == pytest.approx(2.2 / math.tan(steer), rel=0.02)


@pytest.mark.parametrize("soil", [Soil.DRY, Soil.WET, Soil.FLOODED])
def test_a_faster_turn_slides_by_the_cornering_stiffness(soil):
    steer = math.radians(20.0)
    v = drive(go(1.5, steer=steer), 30.0, soil=soil)
    s = v.state
    beta_f, beta_r = steady_sideslip(
        s.speed, s.yaw_rate, mass_kg=3421.0, wheelbase_m=2.2, rear_to_mass_m=0.9,
        cornering_front=6800.0 * SOILS[soil].stiffness_factor,
        cornering_rear=7500.0 * SOILS[soil].stiffness_factor,
    )
    # a left turn pushes both axles outwards: negative sideslip, larger on softer ground
    assert beta_f < 0 and beta_r < 0
    drift = SOILS[soil].drift_rad
    assert s.sideslip_rear == pytest.approx(beta_r + drift, abs=0.02)
    # eq. 5.1: with 60 % of the weight on the rear axle this tractor oversteers a little
    expected = s.speed * math.cos(s.sideslip_rear) * (
        math.tan(steer + s.sideslip_front) - math.tan(s.sideslip_rear)
    ) / 2.2
    assert s.yaw_rate == pytest.approx(expected, rel=1e-3)
    assert s.yaw_rate > s.speed * math.tan(steer) / 2.2


def test_hitch_and_wings_move_after_the_machines_delays():
    machine = dataclasses.replace(default_machine(), hitch_delay_s=1.0, wings_delay_s=3.0)
    v = drive(go(1.0, hitch=True, wings=True), 0.5, machine=machine)
    assert not v.state.hitch and not v.state.wings
    v.advance(60)
    assert v.state.hitch and not v.state.wings
    v.advance(200)
    assert v.state.hitch and v.state.wings


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"stiffness_factor": 0.0, "longitudinal_slip": 0.1}, "stiffness_factor must lie"),
        ({"stiffness_factor": 1.0, "longitudinal_slip": 1.0}, "longitudinal_slip must lie"),
        ({"stiffness_factor": 1.0, "longitudinal_slip": 0.1, "slip_noise_rad": -1.0}, "slip noise"),
    ],
)
def test_impossible_soils_are_refused(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        SoilCondition(name="x", **kwargs)


def test_impossible_vehicle_configs_are_refused():
    with pytest.raises(ConfigError, match=r"rear_to_mass_centre_m 3\.0 must lie inside"):
        VehicleConfig(rear_to_mass_centre_m=3.0)
    with pytest.raises(ConfigError, match="too coarse"):
        VehicleConfig(step_s=0.1)
