"""The geometry kernel (`paddy.geometry`): properties that hold for any pose, levee or arc."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPoint, Polygon
from shapely.geometry.polygon import orient

from paddy.geometry.arcs import arc_radii, turn_excess
from paddy.geometry.clearance import ConvexField, point_clearance, pose_clearance
from paddy.geometry.frames import (
    centre_from_rear_axle,
    place,
    rear_axle_from_centre,
    to_frame,
    transform,
)
from paddy.planning.diagnostics import TURN_TOL_RAD
from paddy.vehicle import Implement

untimed = settings(deadline=None)
"""Property tests without a per-example time limit: no wall-clock assertion."""

coordinate = st.floats(-500.0, 500.0, allow_nan=False)
heading = st.floats(-4.0 * math.pi, 4.0 * math.pi, allow_nan=False)
pose = st.tuples(coordinate, coordinate, heading)
points = st.lists(st.tuples(coordinate, coordinate), min_size=1, max_size=12).map(np.array)
offset = st.floats(0.0, 5.0, allow_nan=False)


def _pairwise(p: np.ndarray) -> np.ndarray:
    return np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))


@untimed
@given(points, pose)
def test_placement_is_a_rigid_motion(body, at):
    placed = place(body, at)
    assert placed.shape == body.shape
    np.testing.assert_allclose(_pairwise(placed), _pairwise(body), atol=1e-9)
    # the body frame's origin lands on the pose, its x axis along the heading
    np.testing.assert_allclose(place([[0.0, 0.0], [1.0, 0.0]], at),
                               [at[:2], [at[0] + math.cos(at[2]), at[1] + math.sin(at[2])]],
                               atol=1e-9)


@untimed
@given(points, st.lists(pose, min_size=1, max_size=5))
def test_placing_at_many_poses_places_at_each(body, poses):
    placed = place(body, poses)
    assert placed.shape == (len(poses), *body.shape)
    for k, at in enumerate(poses):
        np.testing.assert_array_equal(placed[k], place(body, at))


@untimed
@given(points, pose)
def test_to_frame_undoes_transform(body, at):
    poses = np.column_stack([body, np.zeros(len(body))])
    np.testing.assert_allclose(to_frame(transform(poses, np.array(at)), np.array(at)), poses,
                               atol=1e-8)
    np.testing.assert_array_equal(transform(poses, np.array(at))[:, :2], place(body, at))


@untimed
@given(points, st.lists(heading, min_size=1, max_size=12), offset)
def test_axle_to_centre_and_back_is_the_identity_at_offset_behind(xy, yaws, offset_m):
    n = min(len(xy), len(yaws))
    xy, yaws = xy[:n], np.array(yaws[:n])
    axle = rear_axle_from_centre(xy, yaws, offset_m)
    np.testing.assert_allclose(centre_from_rear_axle(axle, yaws, offset_m), xy, atol=1e-9)
    np.testing.assert_allclose(np.hypot(*(axle - xy).T), offset_m, atol=1e-9)
    # the implement centre is the body-frame point (-offset, 0) of the rear-axle pose
    for k in range(n):
        np.testing.assert_allclose(place([[-offset_m, 0.0]], (*axle[k], yaws[k]))[0], xy[k],
                                   atol=1e-9)


@untimed
@given(pose, offset)
def test_the_implement_converts_a_scalar_pose_as_the_arrays_do(at, offset_m):
    implement = Implement(offset_m=offset_m)
    x, y, yaw = at
    axle = implement.rear_axle_from_centre(x, y, yaw)
    assert all(type(v) is float for v in axle)
    assert axle == tuple(rear_axle_from_centre(np.array([[x, y]]), np.array([yaw]), offset_m)[0])
    assert implement.centre_from_rear_axle(*axle, yaw) == tuple(
        centre_from_rear_axle(np.array([axle]), np.array([yaw]), offset_m)[0]
    )


@st.composite
def convex_levees(draw) -> Polygon:
    corners = draw(st.lists(st.tuples(coordinate, coordinate), min_size=3, max_size=10))
    hull = MultiPoint(corners).convex_hull
    assume(isinstance(hull, Polygon) and hull.area > 100.0)
    return orient(hull, sign=1.0)


@untimed
@given(convex_levees(), st.lists(st.tuples(coordinate, coordinate), min_size=1, max_size=20))
def test_clearance_is_positive_inside_negative_outside_and_the_distance_inside(levee, probes):
    cf = ConvexField(np.asarray(levee.exterior.coords)[:-1])
    probes = np.array(probes)
    clearance = cf.clearance(probes)
    clear = np.abs(clearance) > 1e-6
    inside = shapely.contains_xy(levee, probes[:, 0], probes[:, 1])
    assert np.array_equal((clearance > 0)[clear], inside[clear])
    distance = shapely.distance(levee.exterior, shapely.points(probes))
    np.testing.assert_allclose(clearance[inside], distance[inside], rtol=1e-9, atol=1e-6)


@untimed
@given(convex_levees(), points, st.lists(pose, min_size=1, max_size=5))
def test_the_clearance_of_a_body_is_that_of_its_placed_points(levee, body, poses):
    cf = ConvexField(np.asarray(levee.exterior.coords)[:-1])
    per_point = point_clearance(cf, poses, body)
    np.testing.assert_array_equal(per_point, cf.clearance(place(body, poses)))
    np.testing.assert_array_equal(pose_clearance(cf, poses, body), per_point.min(axis=1))


def test_a_shared_convex_field_cannot_be_changed():
    cf = ConvexField([(0, 0), (60, 0), (60, 40), (0, 40)])
    assert cf.clearance(np.array([[10.0, 3.0], [30.0, 20.0], [-1.0, 5.0]])) == pytest.approx(
        [3.0, 20.0, -1.0]
    )
    with pytest.raises(ValueError, match="read-only"):
        cf.normals[0, 0] = 1.0


@untimed
@given(
    st.floats(0.5, 200.0), st.tuples(coordinate, coordinate), heading,
    st.floats(0.01, 1.0), st.integers(3, 40),
)
def test_points_on_a_circle_have_its_radius_and_the_turn_excess_of_their_chords(
    radius_m, centre, start, step_rad, count
):
    angles = start + step_rad * np.arange(count)
    assume(step_rad * (count - 1) < 2.0 * math.pi - 0.01)
    xy = np.asarray(centre) + radius_m * np.column_stack([np.cos(angles), np.sin(angles)])
    np.testing.assert_allclose(arc_radii(xy), radius_m, rtol=1e-6)
    # three chords of 2 r sin(step / 2) turn 2 steps over 2 chords, midpoint to midpoint
    chord = 2.0 * radius_m * math.sin(0.5 * step_rad)
    for turn_radius_m in (0.5 * radius_m, radius_m, 2.0 * radius_m):
        np.testing.assert_allclose(
            turn_excess(xy, turn_radius_m), 2.0 * step_rad - 2.0 * chord / turn_radius_m,
            atol=1e-9,
        )


def test_an_arc_of_r_is_no_sharp_turn_and_a_corner_is():
    radius = 4.0
    h = np.linspace(0.0, math.pi / 2, 16)
    on_arc = np.column_stack([radius * np.sin(h), radius * (1 - np.cos(h))])
    assert turn_excess(on_arc, radius).max() <= TURN_TOL_RAD
    corner = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 2.0]])
    # 90 deg over 2 m of path (midpoint to midpoint) needs radius 2 / (pi / 2) = 1.27 m
    assert turn_excess(corner, radius).max() == pytest.approx(math.pi / 2 - 2.0 / radius)


@untimed
@given(st.lists(st.integers(-1000, 1000), min_size=3, max_size=20))
def test_points_on_a_line_have_no_radius(xs):
    line = np.column_stack([xs, np.multiply(xs, 2) + 3]).astype(float)  # exact: y = 2x + 3
    assert np.all(np.isinf(arc_radii(line)))
