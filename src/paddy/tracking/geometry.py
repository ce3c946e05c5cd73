"""Errors of a point against the route polyline, and points along or ahead of it.

The route is the polyline of implement-centre waypoints in the `map` frame (ENU, metres).
Segment i runs from waypoint i-1 to waypoint i (i = 1..n-1), as in `paddy.route`; its
direction is the direction of travel of the implement along the route, whether the tractor
drives it forwards or in reverse.

Waypoints also carry the body yaw the tractor has there: the planners plan a feasible
rear-axle path and place the implement a rigid `offset` behind it, so (x, y, heading) of all
waypoints is the pose sequence of one rigid body. A body point D ahead of the implement along
the direction of travel (the look-ahead point) must then run on the route shifted by D along
each waypoint's travel direction: `errors_ahead` measures it against that shifted route, and
the path curvature the steering needs is the rate of change of the body yaw along the
rear-axle path (`curvature`). On straight segments both equal the plain route.

Error signs follow eqs. 3.9-3.10: positive to the right of the direction of travel, negative
to the left. The functions take numpy arrays or floats alike, so the tracker (one point) and
the metrics (a whole trajectory) share them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paddy.geometry.frames import rear_axle_from_centre, wrap_angle
from paddy.route import Route


def travel_yaw(heading: np.ndarray | float, reverse: np.ndarray | bool) -> np.ndarray | float:
    """Direction of travel (rad, ENU) of a body with yaw `heading`: opposite it when reversing."""
    return wrap_angle(np.asarray(heading) + np.where(reverse, math.pi, 0.0))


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
    lateral, heading = np.broadcast_arrays(-left, heading)
    return lateral, heading


@dataclass(frozen=True, eq=False)
class RouteGeometry:
    """The route's polyline and poses, precomputed once for fast queries (arrays (n, ...))."""

    xy: np.ndarray
    """Waypoints (n, 2), metres in `map`."""
    arc_m: np.ndarray
    """Arc length (n,) of each waypoint from waypoint 0 along the polyline."""
    reverse: np.ndarray
    """(n,) bool: the segment ending at waypoint i is driven in reverse (element 0 = 1's)."""
    block_end: np.ndarray
    """(n,) int: for segment i, the last waypoint of its run of equal driving direction."""
    heading: np.ndarray
    """(n,) body yaw at each waypoint, rad, unwrapped along the route."""
    error_segment: np.ndarray
    """(n,) int: segment to measure errors against while heading for waypoint i: i itself,
    or for a zero-length segment (a repeated waypoint) the nearest earlier one with length."""
    curvature: np.ndarray
    """(n,) 1/m, positive left: d(body yaw)/d(rear-axle distance) at each waypoint, from its
    two neighbours; 0 at both ends and at cusps (block ends)."""

    @classmethod
    def of(cls, route: Route, *, offset_m: float = 0.0) -> RouteGeometry:
        """Geometry of `route` for an implement `offset_m` behind the rear axle."""
        xy = route.xy
        steps = np.hypot(*np.diff(xy, axis=0).T)
        reverse = route.column("reverse").astype(bool)
        reverse[0] = reverse[1]
        block_end = _run_ends(reverse)
        heading = np.unwrap(route.headings)
        rear = np.column_stack(rear_axle_from_centre(*xy.T, heading, offset_m))
        rear_steps = np.hypot(*np.diff(rear, axis=0).T)
        span = rear_steps[:-1] + rear_steps[1:]
        curvature = np.zeros(len(xy))
        curvature[1:-1] = np.divide(
            heading[2:] - heading[:-2], span, out=np.zeros_like(span), where=span > 1e-9
        )
        curvature[block_end] = 0.0
        arc = np.concatenate([[0.0], np.cumsum(steps)])
        has_length = np.concatenate([[False], steps > 1e-9])
        has_length[1] |= not has_length[1:].any()
        error_segment = np.maximum.accumulate(np.where(has_length, np.arange(len(xy)), 0))
        first_with_length = int(np.argmax(has_length))
        error_segment = np.where(error_segment == 0, first_with_length, error_segment)
        return cls(xy, arc, reverse, block_end, heading, error_segment, curvature)

    @property
    def count(self) -> int:
        return len(self.xy)

    def segment_ends(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Start and end waypoints of segment i (1..n-1)."""
        return self.xy[i - 1], self.xy[i]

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

    def curvature_along(self, arc_m: float, first: int, last: int) -> float:
        """Path curvature (1/m) at arc length `arc_m`, interpolated over waypoints first-1..last."""
        return float(
            np.interp(arc_m, self.arc_m[first - 1 : last + 1], self.curvature[first - 1 : last + 1])
        )

    def window(self, i: int, reach_m: float) -> tuple[int, int]:
        """Segments [first, last] around segment i that a point up to `reach_m` of arc past
        waypoint i-1 may lie on: from i-1 (same block) to the block end at most."""
        first = i - 1 if i > 1 and self.reverse[i - 1] == self.reverse[i] else i
        j = int(np.searchsorted(self.arc_m, self.arc_m[i - 1] + reach_m, side="left"))
        return first, max(i, min(int(self.block_end[i]), j))

    def errors_ahead(
        self,
        x: np.ndarray | float,
        y: np.ndarray | float,
        yaw: float,
        distance_m: np.ndarray | float,
        first: int,
        last: int,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Errors of points `distance_m` ahead of the implement against the shifted route.

        Segments first..last of the route, each end shifted by `distance_m` along the
        segment's direction of travel at that waypoint's body yaw, are searched for the
        nearest (the last one extended past its end). Returns (lateral_m, heading_rad,
        segment, t) per point: the lateral error against that shifted segment, the heading
        error of `yaw` (direction of travel) against the travel yaw interpolated between its
        waypoints at the projection parameter t; signs as in `segment_errors`.
        """
        x, y, distance = np.atleast_1d(x), np.atleast_1d(y), np.atleast_1d(distance_m)
        seg = np.arange(first, last + 1)
        flip = np.where(self.reverse[seg], math.pi, 0.0)
        yaw0, yaw1 = self.heading[seg - 1] + flip, self.heading[seg] + flip
        d = distance[:, None]
        ax = self.xy[seg - 1, 0] + d * np.cos(yaw0)
        ay = self.xy[seg - 1, 1] + d * np.sin(yaw0)
        bx = self.xy[seg, 0] + d * np.cos(yaw1)
        by = self.xy[seg, 1] + d * np.sin(yaw1)
        dx, dy = bx - ax, by - ay
        length_sq = np.maximum(dx * dx + dy * dy, 1e-12)
        px, py = x[:, None], y[:, None]
        t = ((px - ax) * dx + (py - ay) * dy) / length_sq
        t = np.maximum(t, 0.0)
        t[:, :-1] = np.minimum(t[:, :-1], 1.0)
        gap = np.hypot(ax + t * dx - px, ay + t * dy - py)
        k = np.argmin(gap, axis=1)
        rows = np.arange(len(k))
        dx, dy, length = dx[rows, k], dy[rows, k], np.sqrt(length_sq[rows, k])
        left = (dx * (y - ay[rows, k]) - dy * (x - ax[rows, k])) / length
        tk = np.minimum(t[rows, k], 1.0)
        desired = yaw0[k] + tk * (yaw1[k] - yaw0[k])
        return -left, wrap_angle(desired - yaw), seg[k], tk


def _run_ends(keys: np.ndarray) -> np.ndarray:
    """For each segment i (1..n-1), the last waypoint of its run of equal `keys[i]`."""
    n = len(keys)
    ends = np.empty(n, dtype=int)
    ends[-1] = n - 1
    for i in range(n - 2, 0, -1):
        ends[i] = ends[i + 1] if keys[i + 1] == keys[i] else i
    ends[0] = ends[1] if n > 1 else 0
    return ends
