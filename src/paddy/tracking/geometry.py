"""Errors of a point against the route polyline, and points along or ahead of it.

The route is the polyline of implement-centre waypoints in the `map` frame (ENU, metres).
Segment i runs from waypoint i-1 to waypoint i (i = 1..n-1), as in `paddy.route`; its
direction is the direction of travel of the implement along the route, whether the tractor
drives it forwards or in reverse.

Error signs follow eqs. 3.9-3.10: positive to the right of the direction of travel, negative
to the left. The functions take numpy arrays or floats alike, so the tracker (one point) and
the metrics (a whole trajectory) share them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paddy.route import Route


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Angle wrapped to [-pi, pi), radians."""
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def travel_yaw(heading: np.ndarray | float, reverse: np.ndarray | bool) -> np.ndarray | float:
    """Direction of travel (rad, ENU) of a body with yaw `heading`: opposite it when reversing."""
    return wrap_angle(np.asarray(heading) + np.where(reverse, math.pi, 0.0))


def point_ahead(
    x: np.ndarray | float, y: np.ndarray | float, yaw: np.ndarray | float, distance_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """The point `distance_m` ahead of (x, y) along `yaw`: the look-ahead point (Fig. 64)."""
    return np.asarray(x) + distance_m * np.cos(yaw), np.asarray(y) + distance_m * np.sin(yaw)


def segment_errors(
    start: np.ndarray,
    end: np.ndarray,
    x: np.ndarray | float,
    y: np.ndarray | float,
    yaw: np.ndarray | float,
) -> tuple[np.ndarray, np.ndarray]:
    """Lateral (m) and heading (rad) error of a point moving along `yaw` against line start->end.

    Lateral error: signed distance from the line through the segment, positive to the right of
    the segment's direction (eq. 3.9). Heading error: segment yaw minus `yaw`, wrapped, positive
    when the point travels to the right of the segment's direction (eq. 3.10). `start`/`end`
    are (..., 2) arrays broadcast against the point.
    """
    d = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
    length = np.hypot(d[..., 0], d[..., 1])
    rel_x = np.asarray(x) - start[..., 0]
    rel_y = np.asarray(y) - start[..., 1]
    left = (d[..., 0] * rel_y - d[..., 1] * rel_x) / length
    heading = wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - yaw)
    return -left, heading


@dataclass(frozen=True, eq=False)
class RouteGeometry:
    """The route's polyline, precomputed once for fast queries.

    Arrays are indexed by segment number i = 1..n-1 minus one (index k = i - 1).
    """

    xy: np.ndarray
    """Waypoints (n, 2), metres in `map`."""
    arc_m: np.ndarray
    """Arc length (n,) of each waypoint from waypoint 0 along the polyline."""
    reverse: np.ndarray
    """(n,) bool: the segment ending at waypoint i is driven in reverse (element 0 unused)."""
    block_end: np.ndarray
    """(n,) int: for segment i, the last waypoint of its run of equal driving direction."""
    curvature: np.ndarray
    """(n,) 1/m, positive left: the turn at waypoint i over the mean length of its two
    segments; 0 at both ends and at cusps (block ends)."""

    @classmethod
    def of(cls, route: Route) -> RouteGeometry:
        xy = route.xy
        steps = np.hypot(*np.diff(xy, axis=0).T)
        reverse = route.column("reverse").astype(bool)
        block_end = np.empty(len(xy), dtype=int)
        block_end[-1] = len(xy) - 1
        for i in range(len(xy) - 2, 0, -1):
            block_end[i] = block_end[i + 1] if reverse[i + 1] == reverse[i] else i
        block_end[0] = block_end[1]
        yaw = np.arctan2(*np.diff(xy, axis=0).T[::-1])
        turn = wrap_angle(np.diff(yaw))
        mean_length = np.maximum(0.5 * (steps[:-1] + steps[1:]), 1e-9)
        curvature = np.zeros(len(xy))
        curvature[1:-1] = np.where(
            (steps[:-1] > 1e-9) & (steps[1:] > 1e-9), turn / mean_length, 0.0
        )
        curvature[block_end] = 0.0
        arc = np.concatenate([[0.0], np.cumsum(steps)])
        return cls(xy, arc, reverse, block_end, curvature)

    @property
    def count(self) -> int:
        return len(self.xy)

    def segment_ends(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Start and end waypoints of segment i (1..n-1)."""
        return self.xy[i - 1], self.xy[i]

    def segment_yaw(self, i: int) -> float:
        (x0, y0), (x1, y1) = self.xy[i - 1], self.xy[i]
        return math.atan2(y1 - y0, x1 - x0)

    def arc_of(self, i: int, x: float, y: float) -> float:
        """Arc length (m) of the projection of (x, y) on segment i, clamped to the segment."""
        (x0, y0), (x1, y1) = self.xy[i - 1], self.xy[i]
        length = self.arc_m[i] - self.arc_m[i - 1]
        if length <= 0.0:
            return float(self.arc_m[i])
        along = ((x - x0) * (x1 - x0) + (y - y0) * (y1 - y0)) / length
        return float(self.arc_m[i - 1] + min(max(along, 0.0), length))

    def segment_at(self, arc_m: float) -> int:
        """Segment number (1..n-1) containing arc length `arc_m` (clamped to the route)."""
        i = int(np.searchsorted(self.arc_m, arc_m, side="left"))
        return min(max(i, 1), self.count - 1)

    def curvature_at(self, i: int, x: float, y: float) -> float:
        """Path curvature (1/m, positive left) at the projection of (x, y) on segment i,
        interpolated between the curvatures of its two waypoints."""
        length = self.arc_m[i] - self.arc_m[i - 1]
        if length <= 0.0:
            return float(self.curvature[i])
        t = min(max((self.arc_of(i, x, y) - self.arc_m[i - 1]) / length, 0.0), 1.0)
        return float((1.0 - t) * self.curvature[i - 1] + t * self.curvature[i])

    def nearest_segment(self, x: float, y: float, first: int, last: int) -> int:
        """Segment number in [first, last] whose (clamped) closest point is nearest (x, y).

        Segment `last` is treated as a ray beyond its end (the point may run past the end of a
        driving block or of the route); ties go to the earlier segment.
        """
        a = self.xy[first - 1 : last]
        b = self.xy[first : last + 1]
        d = b - a
        length_sq = np.maximum(np.einsum("ij,ij->i", d, d), 1e-12)
        t = ((x - a[:, 0]) * d[:, 0] + (y - a[:, 1]) * d[:, 1]) / length_sq
        upper = np.ones_like(t)
        upper[-1] = np.inf
        t = np.clip(t, 0.0, upper)
        gap = np.hypot(a[:, 0] + t * d[:, 0] - x, a[:, 1] + t * d[:, 1] - y)
        return first + int(np.argmin(gap))

    def window_end(self, i: int, reach_m: float) -> int:
        """Last segment of segment i's driving block within `reach_m` of arc past waypoint i-1."""
        end = int(self.block_end[i])
        j = int(np.searchsorted(self.arc_m, self.arc_m[i - 1] + reach_m, side="left"))
        return max(i, min(end, j))

    def errors_near(
        self, x: float, y: float, yaw: float, first: int, last: int
    ) -> tuple[float, float, int]:
        """Lateral and heading error of a point against its nearest segment in [first, last].

        Returns (lateral_m, heading_rad, segment); signs as in `segment_errors`.
        """
        i = self.nearest_segment(x, y, first, last)
        lateral, heading = segment_errors(self.xy[i - 1], self.xy[i], x, y, yaw)
        return float(lateral), float(heading), i
