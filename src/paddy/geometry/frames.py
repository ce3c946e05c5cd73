"""Poses and frames (ENU, metres, radians; SPEC "The machine").

A pose (x, y, heading) places a body frame in `map`: x forward along the heading, y to the
left. The tractor's body frame has its origin at the rear-axle centre; the implement centre
is the rigid body-frame point (-offset_m, 0), so an implement-centre pose and the rear-axle
pose of the same body share their heading and differ by offset_m along it. `place` puts
body-frame points at poses, `transform` / `to_frame` move poses between a frame and its
parent, `point_ahead` and the conversions take scalars or arrays alike (numpy broadcasting).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def wrap_angle(angle: ArrayLike) -> np.ndarray:
    """Angle wrapped to [-pi, pi), radians."""
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def quaternion_yaw(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rad, about z) of the unit quaternion (x, y, z, w), roll and pitch ignored."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def place(points: ArrayLike, poses: ArrayLike) -> np.ndarray:
    """Body-frame points (P, 2) at poses (..., 3) = (x, y, heading): map points (..., P, 2)."""
    points, poses = np.asarray(points, dtype=float), np.asarray(poses, dtype=float)
    c, s = np.cos(poses[..., 2:3]), np.sin(poses[..., 2:3])
    px = poses[..., 0:1] + c * points[:, 0] - s * points[:, 1]
    py = poses[..., 1:2] + s * points[:, 0] + c * points[:, 1]
    return np.stack([px, py], axis=-1)


def transform(poses: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Poses (n, 3) given in the frame of pose `origin` (x, y, heading) -> the parent frame."""
    return np.column_stack([place(poses[:, :2], origin), poses[:, 2] + origin[2]])


def to_frame(poses: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Inverse of `transform`: parent-frame poses expressed in the frame of `origin`."""
    ox, oy, oh = origin
    c, s = math.cos(oh), math.sin(oh)
    dx, dy = poses[:, 0] - ox, poses[:, 1] - oy
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy, poses[:, 2] - oh])


def point_ahead(
    x: ArrayLike, y: ArrayLike, heading: ArrayLike, distance_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """The point `distance_m` ahead of (x, y) along `heading`, behind where negative (e.g. the
    tracker's look-ahead point, Fig. 64)."""
    return x + distance_m * np.cos(heading), y + distance_m * np.sin(heading)


def rear_axle_from_centre(
    x: ArrayLike, y: ArrayLike, heading: ArrayLike, offset_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Rear-axle centre (x, y) of the implement centre (x, y) at body yaw `heading`."""
    return point_ahead(x, y, heading, offset_m)


def centre_from_rear_axle(
    x: ArrayLike, y: ArrayLike, heading: ArrayLike, offset_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Implement centre (x, y) of the rear-axle centre (x, y) at body yaw `heading`."""
    return point_ahead(x, y, heading, -offset_m)
