"""Clearance to a convex levee: signed distances to its edge lines (m, positive inside).

For a convex polygon a point is inside exactly when its clearance, the smallest signed
distance to the edge lines, is >= 0. This is the planners' fast inner check (convex fields
only); frames: `map` (ENU, metres), body-frame points placed by `frames.place`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from paddy.geometry.frames import place


class ConvexField:
    """A convex levee as inward half-planes: signed clearance of points, vectorised.

    Built once per field (`paddy.field.Field.half_planes`) and shared: its arrays are read-only.
    """

    def __init__(self, vertices: ArrayLike) -> None:
        v = np.array(vertices, dtype=float)
        edges = np.roll(v, -1, axis=0) - v
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        self.normals = np.column_stack([-edges[:, 1], edges[:, 0]]) / lengths[:, None]
        """Inward unit normals (n, 2) of a counter-clockwise polygon."""
        self.offsets = np.einsum("ij,ij->i", self.normals, v)
        """n_e . v_e of each edge e: a point p is on edge line e where n_e . p = offsets[e]."""
        self.vertices = v
        """Vertices (n, 2), counter-clockwise."""
        for array in (self.normals, self.offsets, self.vertices):
            array.setflags(write=False)

    def distances(self, points: ArrayLike) -> np.ndarray:
        """Signed distances (..., n_edges) of points (..., 2) to each edge line."""
        return np.asarray(points) @ self.normals.T - self.offsets

    def clearance(self, points: ArrayLike) -> np.ndarray:
        """Smallest signed distance to the levee, per point (...)."""
        return self.distances(points).min(axis=-1)


def point_clearance(field: ConvexField, poses: ArrayLike, points: ArrayLike) -> np.ndarray:
    """Clearance (N, P) of each body-frame point (P, 2) at each rear-axle pose (N, 3)."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    return field.clearance(place(points, poses))


def pose_clearance(field: ConvexField, poses: ArrayLike, body: ArrayLike) -> np.ndarray:
    """Clearance (N,) of the body outline (P, 2) for rear-axle poses (N, 3)."""
    return point_clearance(field, poses, body).min(axis=-1)
