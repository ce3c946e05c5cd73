"""Path pieces and X / C headland turns, checked in the canonical frame (Fig. 12)."""

import itertools
import math

import numpy as np
import pytest
from checkers import assert_arcs_at_least, assert_joined

from paddy.errors import PlanningError
from paddy.geometry.frames import to_frame, transform
from paddy.machine import ROTARY, default_machine
from paddy.planning.turns import (
    CTurn,
    Leg,
    XTurn,
    arc,
    legs_to_waypoints,
    straight,
    turn_legs,
)
from paddy.route import SegmentKind

R = 4.0


def _end(pieces):
    return pieces[-1][0][-1]


# --- arcs ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("angle", "reverse", "centre"),
    [
        (math.pi / 2, False, (0.0, R)),  # forward left: centre on the left
        (-math.pi / 2, False, (0.0, -R)),  # forward right
        (math.pi / 2, True, (0.0, -R)),  # reversing, heading turning CCW: centre on the right
        (-math.pi / 2, True, (0.0, R)),
    ],
)
def test_arc_keeps_its_radius_and_turns_the_heading(angle, reverse, centre):
    poses = arc(np.zeros(3), R, angle, reverse=reverse)
    distance = np.hypot(poses[:, 0] - centre[0], poses[:, 1] - centre[1])
    assert distance == pytest.approx(np.full(len(poses), R))
    assert poses[-1, 2] == pytest.approx(angle)
    steps = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    assert steps.max() <= 0.3 + 1e-9  # waypoints every <= 0.3 m on arcs
    moved = poses[1, :2] - poses[0, :2]
    assert math.copysign(1.0, moved[0]) == (-1.0 if reverse else 1.0)


def test_straight_reverse_moves_against_the_heading():
    assert straight(np.array([1.0, 2.0, math.pi / 2]), 3.0, reverse=True)[-1] == pytest.approx(
        [1.0, -1.0, math.pi / 2]
    )


def test_transform_and_to_frame_are_inverse():
    origin = np.array([3.0, -2.0, 0.7])
    poses = np.array([[1.0, 2.0, 0.1], [-4.0, 0.5, 2.0]])
    assert to_frame(transform(poses, origin), origin) == pytest.approx(poses)


# --- X turn ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("dx", "lateral"),
    [
        (0.0, 2.1),  # adjacent tracks, ends square to the track
        (1.5, 2.1),  # next track starts farther out (oblique border)
        (-1.5, 2.1),  # next track starts nearer
        (0.0, -2.1),  # turning right
        (0.7, 7.9),  # just under 2R
    ],
)
def test_x_turn_reaches_the_next_track_with_arcs_of_r_and_one_reverse(dx, lateral):
    pieces = XTurn(R).canonical(dx, lateral)
    assert_joined([p for p, _ in pieces])
    assert _end(pieces) == pytest.approx([dx, lateral, math.copysign(math.pi, lateral)])
    reversing = [p for p, rev in pieces if rev]
    assert len(reversing) == 1
    back = reversing[0]
    # reverse straight: 2R - |s|, e.g. 2 * 4 - 2.1 = 5.9 m
    assert np.hypot(*(back[-1, :2] - back[0, :2])) == pytest.approx(2 * R - abs(lateral))
    assert_arcs_at_least([p for p, _ in pieces], R)


def test_x_turn_refuses_tracks_2r_apart():
    with pytest.raises(PlanningError, match="X turn joins tracks"):
        XTurn(R).canonical(0.0, 8.0)


# --- C turn ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("dx", "lateral", "straight_m"),
    [
        (0.0, 10.0, 2.0),  # square ends: tangent = s - 2R = 10 - 8
        (0.0, 8.0, 0.0),  # exactly 2R: two quarter circles
        (3.0, 12.0, 5.0),  # oblique: hypot(3, 12 - 8) = 5
        (-3.0, -12.0, 5.0),  # right turn, mirrored
    ],
)
def test_c_turn_is_two_arcs_of_r_and_their_tangent(dx, lateral, straight_m):
    pieces = CTurn(R).canonical(dx, lateral)
    assert_joined([p for p, _ in pieces])
    assert _end(pieces) == pytest.approx([dx, lateral, math.copysign(math.pi, lateral)], abs=1e-9)
    assert not any(rev for _, rev in pieces)
    tangent = pieces[1][0]
    assert np.hypot(*(tangent[-1, :2] - tangent[0, :2])) == pytest.approx(straight_m)
    turned = sum(abs(p[-1, 2] - p[0, 2]) for p, _ in pieces)
    assert turned == pytest.approx(math.pi)
    assert_arcs_at_least([p for p, _ in pieces], R)


def test_c_turn_refuses_tracks_closer_than_2r():
    with pytest.raises(PlanningError, match="at least 8 m apart"):
        CTurn(R).canonical(0.0, 6.3)


# --- placing and waypoints -------------------------------------------------------------


def test_turn_legs_place_the_canonical_turn_between_map_poses():
    exit_pose = np.array([10.0, 5.0, math.radians(30.0)])
    entry = transform(np.array([[0.0, 12.0, math.pi]]), exit_pose)[0]
    legs = turn_legs(CTurn(R), exit_pose, entry, SegmentKind.HEADLAND_TURN)
    assert legs[0].poses[0] == pytest.approx(exit_pose)
    assert legs[-1].end[:2] == pytest.approx(entry[:2])
    assert math.cos(legs[-1].end[2] - entry[2]) == pytest.approx(1.0)


def test_waypoints_are_the_implement_centre_behind_the_rear_axle():
    implement = default_machine().implement(ROTARY)
    legs = [
        Leg(SegmentKind.INNER_TRACK, np.array([[0.0, 0.0, 0.0], [25.0, 0.0, 0.0]]), hitch=True),
        Leg(SegmentKind.HEADLAND_TURN, arc(np.array([25.0, 0.0, 0.0]), R, math.pi / 2)),
    ]
    waypoints = legs_to_waypoints(legs, implement, work_speed_mps=1.1, turn_speed_mps=0.55,
                                  lbo_m=0.1)
    first, last = waypoints[0], waypoints[-1]
    assert (first.x, first.y) == pytest.approx((-1.6, 0.0))
    assert (last.x, last.y) == pytest.approx((25.0 + R, R - 1.6))  # heading north
    worked = [w for w in waypoints if w.kind is SegmentKind.INNER_TRACK]
    assert all(w.hitch and w.speed_mps == 1.1 for w in worked)
    assert max(np.hypot(b.x - a.x, b.y - a.y) for a, b in itertools.pairwise(worked)) <= 10.0
    turning = [w for w in waypoints if w.kind is SegmentKind.HEADLAND_TURN]
    assert all(not w.hitch and w.speed_mps == 0.55 for w in turning)
    # on the arc the implement centre runs on a circle of radius sqrt(R^2 + offset^2)
    xy = np.array([(w.x, w.y) for w in turning])
    assert np.hypot(xy[:, 0] - 25.0, xy[:, 1] - R) == pytest.approx(
        np.full(len(xy), math.hypot(R, 1.6))
    )


@pytest.mark.parametrize(
    ("turn", "dx", "lateral"),
    [(XTurn(4.0), 0.0, 2.2), (XTurn(4.0), -3.1, -4.2), (XTurn(4.0), 2.5, 6.0),
     (CTurn(4.0), 0.0, 8.4), (CTurn(4.0), 3.0, -12.6), (CTurn(4.0), -2.0, 20.0)],
)
def test_closed_form_turn_length_is_the_length_of_its_pieces(turn, dx, lateral):
    pieces = turn.canonical(dx, lateral)
    driven = sum(float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) for p, _ in pieces)
    # arcs are sampled every 0.3 m: their chords fall short of the arc by < 1e-3 m each
    assert turn.length_m(dx, lateral) == pytest.approx(driven, abs=5e-3)
