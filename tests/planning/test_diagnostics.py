"""Shared route checks (sec. 3.2 diagnostics plus the outline check)."""

import math

import numpy as np
import pytest
from builders import rectangle, route_through
from checkers import assert_route_drivable

from paddy.machine import HARROW, ROTARY, default_machine
from paddy.planning.diagnostics import check_route
from paddy.rig import densified_poses
from paddy.route import Route, SegmentKind, Waypoint

FIELD = rectangle(60.0, 40.0)
IMPLEMENT, TRACTOR = default_machine().implement(ROTARY), default_machine().tractor


def test_a_straight_track_well_inside_passes():
    route = route_through([(5.0, 20.0), (15.0, 20.0), (25.0, 20.0)], hitch=True)
    assert_route_drivable(FIELD, route, TRACTOR, IMPLEMENT)


@pytest.mark.parametrize(
    ("points", "check"),
    [
        ([(5.0, 1.0), (15.0, 1.0)], "inside_operating_limit"),  # 1.0 < 0.5 w = 1.1 from y = 0
        ([(50.0, 20.0), (57.0, 20.0)], "tractor_outline"),  # front 4.5 m ahead: x 61.5 > 60
        ([(5.0, 20.0), (40.0, 20.0)], "continuity"),  # 35 m without a waypoint
        # a right angle over 2 m of rear-axle path: R = 4 m allows 0.5 rad of it
        ([(10.0, 20.0), (11.0, 20.0), (12.0, 20.0), (12.0, 21.0), (12.0, 22.0)], "sharp_turn"),
    ],
)
def test_failures_are_reported_by_check_and_waypoint(points, check):
    problems = check_route(FIELD, route_through(points, hitch=True), TRACTOR, IMPLEMENT)
    assert check in {p.check for p in problems}
    assert all(0 <= p.index < len(points) for p in problems)


def test_unfolded_wings_are_checked_with_their_width():
    harrow = default_machine().implement(HARROW)
    # 2.82 m half-width at 2 m
    route = route_through([(10.0, 2.0), (20.0, 2.0)], hitch=True, wings=True)
    checks = {p.check for p in check_route(FIELD, route, TRACTOR, harrow)}
    assert {"inside_operating_limit", "implement_outline"} <= checks


def test_a_towed_implement_is_checked_with_its_own_outline_and_wings():
    rotary, harrow = IMPLEMENT, default_machine().implement(HARROW)
    # the rotary 0.05 m from the levee at y = 0; the folded harrow, 0.1 m wider each side,
    # reaches over it
    along = route_through([(10.0, 1.15), (20.0, 1.15)], hitch=True)
    assert check_route(FIELD, along, TRACTOR, rotary) == []
    problems = check_route(FIELD, along, TRACTOR, rotary, towed=harrow)
    assert {p.check for p in problems} == {"implement_outline"}
    # with the wings out the waypoints keep half the harrow's span (diagnostic 1)
    unfolded = route_through([(10.0, 2.9), (20.0, 2.9)], hitch=True, wings=True)
    assert check_route(FIELD, unfolded, TRACTOR, rotary, towed=harrow) == []
    unfolded = route_through([(10.0, 2.8), (20.0, 2.8)], hitch=True, wings=True)
    assert "inside_operating_limit" in {
        p.check for p in check_route(FIELD, unfolded, TRACTOR, rotary, towed=harrow)
    }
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
    assert_route_drivable(FIELD, route, TRACTOR, IMPLEMENT)
