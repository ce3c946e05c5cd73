"""The rig as one rigid body (`paddy.rig`): its outline, reach and poses along a route."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from paddy.geometry.frames import place
from paddy.machine import HARROW, ROTARY, default_machine
from paddy.rig import DENSIFY_STEP_M, body_points, densified_poses, rear_axle_xy, rig_reach_m
from paddy.route import Route, SegmentKind, Waypoint

untimed = settings(deadline=None)
"""Property tests without a per-example time limit: no wall-clock assertion."""

MACHINE = default_machine()
TRACTOR = MACHINE.tractor
ROTARY_IMPLEMENT, HARROW_IMPLEMENT = MACHINE.implement(ROTARY), MACHINE.implement(HARROW)


@pytest.mark.parametrize("implement", [ROTARY_IMPLEMENT, HARROW_IMPLEMENT], ids=lambda i: i.name)
def test_the_outline_is_the_tractor_and_the_implement_placed_behind_it(implement):
    body = body_points(TRACTOR, implement)
    pose = (12.0, -3.0, 0.7)
    x, y = implement.centre_from_rear_axle(*pose)
    np.testing.assert_allclose(place(body, pose), np.vstack([
        TRACTOR.outline(*pose), implement.outline(x, y, pose[2])
    ]), atol=1e-12)
    # the rig reaches from the implement's rear edge to the tractor's front
    assert rig_reach_m(TRACTOR, implement) == pytest.approx(np.ptp(body[:, 0]))


waypoint = st.tuples(st.floats(-100.0, 100.0), st.floats(-100.0, 100.0),
                     st.floats(-math.pi, math.pi))


@untimed
@given(st.lists(waypoint, min_size=2, max_size=8), st.booleans())
def test_densified_poses_run_from_waypoint_to_waypoint_in_short_steps(points, whole):
    route = Route(tuple(Waypoint(x=x, y=y, heading=h, kind=SegmentKind.INNER_TRACK)
                        for x, y, h in points))
    poses, owner = densified_poses(route, whole_straights=whole)
    assert owner[0] == 0 and np.all(np.diff(owner) >= 0) and owner[-1] == len(route) - 1
    ends = np.r_[np.flatnonzero(np.diff(owner)), len(owner) - 1]
    np.testing.assert_allclose(poses[ends, :2], route.xy[owner[ends]], atol=1e-9)
    turning = np.abs(np.diff(np.unwrap(route.headings)))[owner[1:] - 1] >= 1e-9
    steps = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    assert np.all(steps[turning | (not whole)] <= DENSIFY_STEP_M + 1e-9)


def test_the_rear_axle_path_is_offset_ahead_of_the_implement():
    route = Route(tuple(Waypoint(x=float(k), y=0.0, heading=math.pi / 2,
                                 kind=SegmentKind.INNER_TRACK) for k in range(3)))
    np.testing.assert_allclose(rear_axle_xy(route, ROTARY_IMPLEMENT),
                               [[k, ROTARY_IMPLEMENT.offset_m] for k in range(3)], atol=1e-12)
