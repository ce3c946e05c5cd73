"""Waypoint progression: LBO, the passed-perpendicular fallback, cusps."""

from __future__ import annotations

import pytest

from paddy.route import Route, SegmentKind, Waypoint
from paddy.tracking.geometry import RouteGeometry
from paddy.tracking.waypoints import advance, reached


def route_of(*points: tuple[float, float, bool]) -> Route:
    return Route(tuple(
        Waypoint(x=x, y=y, heading=0.0, kind=SegmentKind.INNER_TRACK, reverse=rev, lbo_m=0.1)
        for x, y, rev in points
    ))


LINE = RouteGeometry.of(route_of((0, 0, False), (1, 0, False), (2, 0, False), (3, 0, False)))
LBO = [0.1] * 4


@pytest.mark.parametrize(
    ("x", "y", "expected"),
    [
        (0.5, 0.0, False),  # half way
        (0.91, 0.0, True),  # within the LBO
        (0.95, 0.3, False),  # beside it, not yet across its perpendicular, outside the LBO
        (1.02, 0.3, True),  # wide of the LBO but past the perpendicular (fallback)
    ],
)
def test_a_waypoint_is_reached_within_its_lbo_or_past_its_perpendicular(x, y, expected):
    assert reached(LINE, 1, x, y, 0.1) is expected


def test_advance_skips_every_waypoint_already_passed():
    assert advance(LINE, LBO, 1, 2.5, 0.05) == (3, False)


def test_advance_stops_at_a_cusp_and_says_so():
    g = RouteGeometry.of(route_of((0, 0, False), (1, 0, False), (2, 0, False), (1, 0, True)))
    assert advance(g, LBO, 1, 2.05, 0.0) == (2, True)


def test_advance_reports_the_route_end():
    assert advance(LINE, LBO, 3, 3.2, 0.0) == (3, True)
