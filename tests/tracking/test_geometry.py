"""Errors of a point against the route, and against the route shifted to the look-ahead."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paddy.geometry.frames import wrap_angle
from paddy.route import Route, SegmentKind, Waypoint
from paddy.sim.scenario import c_turn_route, straight_route
from paddy.tracking.geometry import RouteGeometry, segment_errors, travel_yaw

EAST = (np.array([0.0, 0.0]), np.array([10.0, 0.0]))


@pytest.mark.parametrize(
    ("x", "y", "yaw", "lateral", "heading"),
    [
        # on the line, along it
        (5.0, 0.0, 0.0, 0.0, 0.0),
        # right of travel (south of an eastward line) is positive (eq. 3.9)
        (5.0, -0.3, 0.0, 0.3, 0.0),
        (5.0, 0.3, 0.0, -0.3, 0.0),
        # pointing right of the line (clockwise) is a positive heading error (eq. 3.10)
        (5.0, 0.0, -0.1, 0.0, 0.1),
        (5.0, 0.0, 0.1, 0.0, -0.1),
        # beyond the segment's end the line continues
        (12.0, 1.0, 0.0, -1.0, 0.0),
    ],
)
def test_segment_errors_are_positive_to_the_right_of_travel(x, y, yaw, lateral, heading):
    got = segment_errors(*EAST, x, y, yaw)
    assert got == (pytest.approx(lateral), pytest.approx(heading))


def test_segment_errors_take_arrays_of_points():
    lateral, heading = segment_errors(*EAST, np.array([1.0, 2.0]), np.array([-1.0, 2.0]), 0.0)
    assert lateral == pytest.approx([1.0, -2.0])
    assert heading == pytest.approx([0.0, 0.0])


def test_wrap_angle_and_travel_yaw_turn_round_when_reversing():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert travel_yaw(0.25, True) == pytest.approx(0.25 - math.pi)
    assert travel_yaw(0.25, False) == pytest.approx(0.25)


def test_straight_route_has_no_curvature_and_one_block():
    g = RouteGeometry.of(straight_route(10.0), offset_m=1.6)
    assert g.curvature == pytest.approx(np.zeros(g.count))
    assert set(g.block_end[1:]) == {g.count - 1}
    assert g.arc_m[-1] == pytest.approx(10.0)


def test_c_turn_curvature_is_the_rear_axle_radius():
    route = c_turn_route(radius_m=4.0, turn_spacing_m=0.25)
    g = RouteGeometry.of(route, offset_m=1.6)
    kinds = route.column("kind")
    on_arc = np.flatnonzero(kinds == SegmentKind.HEADLAND_TURN)[2:-2]
    arcs = np.abs(g.curvature[on_arc])
    # the straight between the two quarter circles has curvature 0, the arcs 1/R
    assert np.sort(arcs)[-5:] == pytest.approx(0.25, rel=0.01)


@pytest.mark.parametrize("distance", [0.0, 1.0, 3.0, 7.5])
def test_a_rigid_tractor_posed_on_the_route_has_no_look_ahead_error(distance):
    # The C-turn waypoints are the poses of a rigid tractor; a body point D ahead of the
    # implement then lies exactly on the route shifted by D (invariant of errors_ahead).
    route = c_turn_route(radius_m=4.0)
    g = RouteGeometry.of(route, offset_m=1.6)
    for k in range(5, g.count - 5, 3):
        yaw = float(g.heading[k])
        x = g.xy[k, 0] + distance * math.cos(yaw)
        y = g.xy[k, 1] + distance * math.sin(yaw)
        first, last = g.window(k, 2.0 + distance)
        lateral, heading, _, _ = g.errors_ahead(x, y, yaw, distance, first, last)
        assert float(lateral[0]) == pytest.approx(0.0, abs=2e-3)
        assert float(heading[0]) == pytest.approx(0.0, abs=1e-6)


def test_errors_ahead_on_a_straight_equal_the_plain_errors():
    g = RouteGeometry.of(straight_route(20.0), offset_m=1.6)
    lateral, heading, segment, _ = g.errors_ahead(8.3, -0.2, 0.05, 3.0, 1, g.count - 1)
    assert float(lateral[0]) == pytest.approx(0.2)
    assert float(heading[0]) == pytest.approx(-0.05)
    # the point 3 m ahead at x = 8.3 belongs to the pose of segment 6 (x 5..6) shifted by 3 m
    assert int(segment[0]) == 6


def test_repeated_waypoints_measure_errors_against_the_segment_before():
    w = [Waypoint(x=float(x), y=0.0, heading=0.0, kind=SegmentKind.INNER_TRACK)
         for x in (0, 1, 2, 2)]
    g = RouteGeometry.of(Route(tuple(w)))
    assert list(g.error_segment[1:]) == [1, 2, 2]


def test_blocks_end_where_the_driving_direction_changes():
    w = [
        Waypoint(x=float(x), y=0.0, heading=0.0, kind=SegmentKind.CORNER_TURN, reverse=rev)
        for x, rev in ((0, False), (1, False), (2, False), (1, True), (0, True))
    ]
    g = RouteGeometry.of(Route(tuple(w)))
    assert list(g.block_end[1:]) == [2, 2, 4, 4]
    assert g.window(1, 10.0) == (1, 2)
    assert g.window(3, 10.0) == (3, 4)
