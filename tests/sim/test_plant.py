"""The plant: one sensor period as sense() then act(command), the same for every caller."""

from __future__ import annotations

import math

import pytest

from paddy.errors import ConfigError
from paddy.signals import FORWARD, VehicleCommand
from paddy.sim.plant import Plant, period_steps
from paddy.sim.sensors import GnssInsConfig
from paddy.sim.vehicle import SOILS, Soil, VehicleConfig, VehicleState

GO = VehicleCommand(steering_rad=0.1, speed_mps=1.2, direction=FORWARD, safe_stop=False)
WET = VehicleConfig(soil=SOILS[Soil.WET])


def plant(seed: int = 3, **sensors) -> Plant:
    return Plant(WET, GnssInsConfig(**sensors), VehicleState(), seed=seed)


def drive(p: Plant, periods: int) -> list[tuple[float, ...]]:
    """(truth t, x, sample x) of each period under GO."""
    out = []
    for _ in range(periods):
        truth, sample = p.sense()
        p.act(GO)
        out.append((truth.t, truth.x, sample.x))
    return out


def test_a_period_measures_at_t_delivers_after_the_latency_and_ends_one_period_on():
    p = plant(latency_s=0.02)
    truth, sample = p.sense()
    assert truth.t == 0.0 and sample.stamp_s == 0.0
    assert p.now_s == pytest.approx(0.02)  # the sample arrives now; the answer acts from here
    p.act(GO)
    assert p.now_s == pytest.approx(0.05)  # 20 Hz
    truth, _ = p.sense()
    assert truth.t == pytest.approx(0.05)


def test_the_answer_acts_from_the_delivery_on_not_from_the_measurement():
    p = plant(latency_s=0.04)
    p.sense()
    p.act(GO)
    # 0.01 s of the period's 0.05 s under GO: the wheel speed has only begun to rise
    moved = p.state.wheel_speed
    p.sense()
    p.act(GO)
    assert 0.0 < moved < 0.25 * p.state.wheel_speed


def test_the_same_seed_gives_the_same_run_and_another_seed_another():
    assert drive(plant(seed=3), 40) == drive(plant(seed=3), 40)
    assert drive(plant(seed=3), 40) != drive(plant(seed=4), 40)


def test_placing_starts_afresh_as_a_new_plant_of_the_same_seed_would():
    used = plant(seed=3)
    drive(used, 25)
    used.place(VehicleState(t=used.now_s))
    fresh = plant(seed=3)
    # the same noise and motion, offset only in time
    again, new = drive(used, 30), drive(fresh, 30)
    assert [(x, s) for _, x, s in again] == [(x, s) for _, x, s in new]
    assert again[0][0] == pytest.approx(25 * 0.05)


def test_a_nan_steering_angle_holds_the_wheels_where_they_are():
    p = plant()
    for _ in range(20):
        p.sense()
        p.act(GO)
    p.sense()
    steer = p.state.steer  # where the wheels are when the command arrives
    p.act(VehicleCommand(steering_rad=math.nan, safe_stop=True))
    assert p.state.steer == pytest.approx(steer, abs=1e-12)


def test_sensor_faults_take_effect_from_now():
    p = plant()
    drive(p, 3)
    p.set_rtk_fixed(False)
    _, sample = p.sense()
    p.act()
    assert not sample.rtk_fixed
    p.set_dropout(True)
    assert p.sense().sample is None
    p.act()
    p.set_dropout(False)
    p.set_rtk_fixed(True)
    _, sample = p.sense()
    assert sample is not None and sample.rtk_fixed


def test_the_period_halves_come_in_order():
    p = plant()
    with pytest.raises(RuntimeError, match="before act"):
        p.sense()
        p.sense()
    with pytest.raises(RuntimeError, match="without a period"):
        plant().act()


@pytest.mark.parametrize(("rate_hz", "latency_s", "message"), [
    (30.0, 0.0, "whole number"),  # 33.3 ms is not a whole number of 10 ms steps
    (20.0, 0.05, "below its period"),
])
def test_a_sensor_period_that_does_not_fit_the_integration_is_refused(rate_hz, latency_s, message):
    with pytest.raises(ConfigError, match=message):
        period_steps(WET, GnssInsConfig(rate_hz=rate_hz, latency_s=latency_s))


def test_the_latency_is_a_whole_number_of_steps_within_the_period():
    assert period_steps(WET, GnssInsConfig(rate_hz=20.0, latency_s=0.02)) == (5, 2)
