"""Shared route checks (sec. 3.2 diagnostics plus the outline check)."""

import math

import numpy as np
import pytest

from paddy.field import Field
from paddy.planning.diagnostics import (
    TURN_TOL_RAD,
    ConvexField,
    arc_radii,
    check_route,
    densified_poses,
    turn_excess,
)
from paddy.route import Route, SegmentKind, Waypoint
from paddy.vehicle import Implement, Tractor

FIELD = Field.from_vertices([(0, 0), (60, 0), (60, 40), (0, 40)])
IMPLEMENT, TRACTOR = Implement(width_m=2.2, offset_m=1.6), Tractor()


def _route(points, heading=0.0, **flags):
    return Route(tuple(
        Waypoint(x=x, y=y, heading=heading, kind=SegmentKind.INNER_TRACK, hitch=True, **flags)
        for x, y in points
    ))


def test_convex_field_clearance_is_the_distance_to_the_nearest_edge():
    cf = ConvexField(FIELD.vertices)
    assert cf.clearance(np.array([[10.0, 3.0], [30.0, 20.0], [-1.0, 5.0]])) == pytest.approx(
        [3.0, 20.0, -1.0]
    )


def test_a_straight_track_well_inside_passes():
    route = _route([(5.0, 20.0), (15.0, 20.0), (25.0, 20.0)])
    assert check_route(FIELD, route, TRACTOR, IMPLEMENT) == []


@pytest.mark.parametrize(
    ("points", "check"),
    [
        ([(5.0, 1.0), (15.0, 1.0)], "inside_operating_limit"),  # 1.0 < 0.5 w = 1.1 from y = 0
        ([(50.0, 20.0), (57.0, 20.0)], "tractor_outline"),  # front 4.5 m ahead: x 61.5 > 60
        ([(5.0, 20.0), (40.0, 20.0)], "continuity"),  # 35 m without a waypoint
    ],
)
def test_failures_are_reported_by_check_and_waypoint(points, check):
    problems = check_route(FIELD, _route(points), TRACTOR, IMPLEMENT)
    assert check in {p.check for p in problems}
    assert all(0 <= p.index < len(points) for p in problems)


def test_unfolded_wings_are_checked_with_their_width():
    harrow = Implement(width_m=2.4, wings_width_m=5.64, offset_m=1.7)
    route = _route([(10.0, 2.0), (20.0, 2.0)], wings=True)  # 2.82 m half-width at 2 m
    checks = {p.check for p in check_route(FIELD, route, TRACTOR, harrow)}
    assert {"inside_operating_limit", "implement_outline"} <= checks


def test_a_towed_implement_is_checked_with_its_own_outline_and_wings():
    rotary = Implement(width_m=2.2, offset_m=1.6)
    harrow = Implement(width_m=2.4, wings_width_m=5.64, offset_m=1.7)
    # the rotary 0.05 m from the levee at y = 0; the folded harrow, 0.1 m wider each side,
    # reaches over it
    along = _route([(10.0, 1.15), (20.0, 1.15)])
    assert check_route(FIELD, along, TRACTOR, rotary) == []
    problems = check_route(FIELD, along, TRACTOR, rotary, towed=harrow)
    assert {p.check for p in problems} == {"implement_outline"}
    # with the wings out the waypoints keep half the harrow's span (diagnostic 1)
    unfolded = _route([(10.0, 2.9), (20.0, 2.9)], wings=True)
    assert check_route(FIELD, unfolded, TRACTOR, rotary, towed=harrow) == []
    unfolded = _route([(10.0, 2.8), (20.0, 2.8)], wings=True)
    assert "inside_operating_limit" in {
        p.check for p in check_route(FIELD, unfolded, TRACTOR, rotary, towed=harrow)
    }


def test_sharp_turn_is_flagged_and_an_arc_of_r_is_not():
    radius = 4.0
    h = np.linspace(0.0, math.pi / 2, 16)
    on_arc = np.column_stack([radius * np.sin(h), radius * (1 - np.cos(h))])
    assert turn_excess(on_arc, radius).max() <= TURN_TOL_RAD
    assert arc_radii(on_arc).min() == pytest.approx(radius)
    corner = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 2.0]])
    # 90 deg over 2 m of path (midpoint to midpoint) needs radius 2 / (pi / 2) = 1.27 m
    assert turn_excess(corner, radius).max() == pytest.approx(math.pi / 2 - 2.0 / radius)


def test_outlines_are_checked_between_waypoints_only_where_the_heading_turns():
    # a 20 m straight and a quarter turn sampled at 3 waypoints
    straight = [Waypoint(x=10.0 + 10.0 * k, y=20.0, heading=0.0, kind=SegmentKind.INNER_TRACK)
                for k in range(3)]
    turn = [Waypoint(x=30.0 + 4.0 * math.sin(a), y=24.0 - 4.0 * math.cos(a), heading=a,
                     kind=SegmentKind.HEADLAND_TURN) for a in np.linspace(0.0, math.pi / 2, 4)[1:]]
    route = Route((*straight, *turn))
    every, owner = densified_poses(route)
    whole, whole_owner = densified_poses(route, whole_straights=True)
    # a straight's corners move on straight lines: inside at both ends is inside throughout
    assert np.count_nonzero(whole_owner <= 2) == 3 < np.count_nonzero(owner <= 2)
    assert np.array_equal(whole[whole_owner > 2], every[owner > 2])
    assert check_route(FIELD, route, TRACTOR, IMPLEMENT) == []
