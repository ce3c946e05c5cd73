"""The sideslip observer of eqs. 5.3-5.5, alone and against the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paddy.route import KMH, Route, SegmentKind, Waypoint
from paddy.sim.scenario import SimConfig, simulate
from paddy.sim.sensors import GnssInsConfig
from paddy.sim.vehicle import SOILS, Soil, VehicleConfig
from paddy.tracking.sideslip import (
    SideslipObserver,
    model_rates,
    sideslip_estimate,
    sideslip_jacobian,
)

KW = {"steer": 0.3, "speed": 0.9, "wheelbase_m": 2.2}


def test_the_jacobian_is_the_derivative_of_the_model_in_the_sideslip():
    h = 1e-7
    base = model_rates(0.1, 0.05, **KW)
    numeric = np.column_stack([
        (model_rates(0.1, 0.05, **KW, sideslip_front=h) - base) / h,
        (model_rates(0.1, 0.05, **KW, sideslip_rear=h) - base) / h,
    ])
    assert sideslip_jacobian(0.05, **KW) == pytest.approx(numeric, rel=1e-5)


@pytest.mark.parametrize(("beta_f", "beta_r"), [(0.0, 0.0), (-0.02, -0.03), (0.01, -0.015)])
def test_eq_5_5_recovers_the_sideslip_from_exact_rates(beta_f, beta_r):
    state = np.array([0.1, 0.05])
    rate = model_rates(*state, **KW, sideslip_front=beta_f, sideslip_rear=beta_r)
    got = sideslip_estimate(state, state, rate, **KW, hurwitz=-np.eye(2))
    # eq. 5.3 linearises around zero: exact to first order in the sideslip
    assert got == pytest.approx([beta_f, beta_r], abs=5e-4)


def circle(radius_m: float, speed_kmh: float, offset_m: float = 1.6) -> Route:
    """Three laps of a left circle of the rear axle, implement waypoints."""
    step = 0.5
    n = int(6 * math.pi * radius_m / step)
    return Route(tuple(
        Waypoint(
            x=radius_m * math.sin(a) - offset_m * math.cos(a),
            y=radius_m * (1 - math.cos(a)) - offset_m * math.sin(a),
            heading=math.remainder(a, 2 * math.pi), kind=SegmentKind.HEADLAND_TURN,
            speed_mps=speed_kmh * KMH,
        )
        for a in (k * step / radius_m for k in range(n + 1))
    ))


@pytest.mark.parametrize("soil", [Soil.DRY, Soil.WET])
def test_the_observer_converges_to_the_simulated_sideslip_on_a_steady_turn(soil):
    config = SimConfig(vehicle=VehicleConfig(soil=SOILS[soil]), sensors=GnssInsConfig().noiseless())
    result = simulate(circle(6.0, 3.0), sim_config=config, seed=1)
    steady = result.t > 100.0  # the observer output is filtered with 10 s
    true_f, true_r = result.sideslip_front[steady].mean(), result.sideslip_rear[steady].mean()
    # a left turn makes both axles slide outwards (right): negative angles of a degree or so
    assert true_f < -0.01 and true_r < -0.01
    assert result.est_sideslip_front[steady].mean() == pytest.approx(true_f, abs=2e-3)
    assert result.est_sideslip_rear[steady].mean() == pytest.approx(true_r, abs=2e-3)
    # compensated, the implement stays on its circle
    assert abs(result.lateral_error[steady].mean()) < 0.01


def test_below_its_minimum_speed_the_observer_holds_its_estimate_until_reset():
    observer = SideslipObserver(wheelbase_m=2.2, hurwitz=-np.eye(2), filter_s=0.5,
                                max_sideslip_rad=0.2, min_speed_mps=0.3)
    # the rear axle drifting left at 1 deg while the body stays on the line
    drift = math.radians(1.0)
    for k in range(40):
        held = observer.update(1.0 * math.sin(drift) * 0.05 * k, 0.0, 0.05 * k,
                               steer=0.0, speed=1.0).copy()
    assert held[1] == pytest.approx(drift, rel=0.05)
    slow = observer.update(0.1, 0.0, 2.05, steer=0.0, speed=0.1)
    assert slow == pytest.approx(held)
    observer.reset()
    assert observer.sideslip == pytest.approx(np.zeros(2))
