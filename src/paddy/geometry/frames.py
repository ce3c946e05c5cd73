"""Poses and frames (ENU, metres, radians; SPEC "The machine").

A pose (x, y, heading) places a body frame in `map`: x forward along the heading, y to the
left. The tractor's body frame has its origin at the rear-axle centre; the implement centre
is the rigid body-frame point (-offset_m, 0), so an implement-centre pose and the rear-axle
pose of the same body share their heading and differ by offset_m along it. Every function
takes scalars or arrays alike (numpy broadcasting).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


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


def rear_axle_from_centre(xy: ArrayLike, heading: ArrayLike, offset_m: float) -> np.ndarray:
    """Rear-axle centres (..., 2) of implement centres xy (..., 2) at body yaw `heading` (...)."""
    return np.asarray(xy, dtype=float) + offset_m * _forward(heading)


def centre_from_rear_axle(xy: ArrayLike, heading: ArrayLike, offset_m: float) -> np.ndarray:
    """Implement centres (..., 2) of rear-axle centres xy (..., 2) at body yaw `heading` (...)."""
    return np.asarray(xy, dtype=float) - offset_m * _forward(heading)


def _forward(heading: ArrayLike) -> np.ndarray:
    """Unit vectors (..., 2) along headings (...)."""
    heading = np.asarray(heading, dtype=float)
    return np.stack([np.cos(heading), np.sin(heading)], axis=-1)
