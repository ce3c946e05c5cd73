"""Poses and frames (`paddy.geometry.frames`): placement is a rigid motion, conversions invert."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from paddy.geometry.frames import (
    centre_from_rear_axle,
    place,
    rear_axle_from_centre,
    to_frame,
    transform,
)
from paddy.machine import Implement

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
    x, y, yaws = xy[:n, 0], xy[:n, 1], np.array(yaws[:n])
    ax, ay = rear_axle_from_centre(x, y, yaws, offset_m)
    back = centre_from_rear_axle(ax, ay, yaws, offset_m)
    np.testing.assert_allclose(np.column_stack(back), xy[:n], atol=1e-9)
    np.testing.assert_allclose(np.hypot(ax - x, ay - y), offset_m, atol=1e-9)
    # the implement centre is the body-frame point (-offset, 0) of the rear-axle pose
    for k in range(n):
        np.testing.assert_allclose(place([[-offset_m, 0.0]], (ax[k], ay[k], yaws[k]))[0],
                                   xy[k], atol=1e-9)


@untimed
@given(st.lists(pose, min_size=1, max_size=8), offset)
def test_a_scalar_pose_converts_exactly_as_the_arrays_do(poses, offset_m):
    implement = Implement(name="probe", width_m=2.0, wings_width_m=None, offset_m=offset_m,
                          depth_m=0.9)
    x, y, yaw = np.array(poses).T
    ax, ay = rear_axle_from_centre(x, y, yaw, offset_m)
    cx, cy = centre_from_rear_axle(x, y, yaw, offset_m)
    for k, at in enumerate(poses):
        axle = implement.rear_axle_from_centre(*at)
        assert all(type(v) is float for v in axle)
        assert axle == (ax[k], ay[k])
        assert implement.centre_from_rear_axle(*at) == (cx[k], cy[k])
