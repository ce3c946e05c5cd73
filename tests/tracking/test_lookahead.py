"""Look-ahead policies and the RL driving-status vector (Fig. 67)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paddy.errors import ConfigError
from paddy.sim.scenario import c_turn_route, straight_route
from paddy.tracking.geometry import RouteGeometry
from paddy.tracking.lookahead import (
    STATUS_POINTS,
    FixedLookahead,
    LookaheadInput,
    driving_status,
)


def state_on(route, segment: int, *, dy: float = 0.0, dyaw: float = 0.0) -> LookaheadInput:
    g = RouteGeometry.of(route, offset_m=1.6)
    x, y = g.xy[segment - 1]
    yaw = float(g.heading[segment - 1]) + dyaw
    return LookaheadInput(geometry=g, segment=segment, x=float(x), y=float(y) + dy, yaw=yaw,
                          speed_mps=1.0, lateral_m=-dy, heading_rad=-dyaw)


def test_fixed_lookahead_is_constant_and_positive():
    assert FixedLookahead(1.3).lookahead_m(state_on(straight_route(), 3)) == 1.3
    with pytest.raises(ConfigError, match=r"must be positive, got 0\.0"):
        FixedLookahead(0.0)


def test_fixed_lookahead_takes_its_reverse_distance_on_reversed_segments():
    policy = FixedLookahead(5.0, 3.0)
    assert policy.lookahead_m(state_on(straight_route(), 3)) == 5.0
    assert policy.lookahead_m(state_on(straight_route(reverse=True), 3)) == 3.0
    assert FixedLookahead(5.0).lookahead_m(state_on(straight_route(reverse=True), 3)) == 5.0
    with pytest.raises(ConfigError, match=r"must be positive, got -1\.0"):
        FixedLookahead(5.0, -1.0)


def test_driving_status_is_two_arrays_of_151_normalised_errors():
    status = driving_status(state_on(straight_route(30.0), 3, dy=0.3))
    assert status.shape == (2 * STATUS_POINTS,)
    # 0.3 m left of the line everywhere ahead: lateral -0.3 m / 3 m; aligned: heading 0
    assert status[:STATUS_POINTS] == pytest.approx(np.full(STATUS_POINTS, -0.1))
    assert status[STATUS_POINTS:] == pytest.approx(np.zeros(STATUS_POINTS), abs=1e-12)


def test_driving_status_of_a_heading_error_grows_ahead():
    raw = driving_status(state_on(straight_route(30.0), 3, dyaw=0.1), normalise=False)
    lateral, heading = raw[:STATUS_POINTS], raw[STATUS_POINTS:]
    # point k is 5 cm * k ahead along a yaw 0.1 rad left: lateral -sin(0.1) * 0.05 k
    assert lateral == pytest.approx(-np.arange(STATUS_POINTS) * 0.05 * math.sin(0.1), abs=1e-9)
    assert heading == pytest.approx(np.full(STATUS_POINTS, -0.1))


def test_driving_status_is_zero_for_a_tractor_on_a_turn():
    route = c_turn_route()
    turn = [i for i, w in enumerate(route.waypoints) if w.kind.value == "headland_turn"]
    status = driving_status(state_on(route, turn[3]), normalise=False)
    assert np.abs(status).max() < 5e-3
