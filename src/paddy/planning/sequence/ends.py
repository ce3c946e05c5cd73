"""The tracks as the track order sees them: their ends on the inner border and the angles
phi at which they meet it (eq. 4.1)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from paddy.errors import PlanningError
from paddy.planning.tracks import InnerTrack


@dataclass(frozen=True, eq=False)
class TrackEnds:
    """Ends of n parallel inner tracks (map frame, metres), numbered across the field: what
    the order needs of a `paddy.planning.tracks.TrackLayout`.

    `start_angle_rad` / `end_angle_rad` are phi of eq. 4.1: the acute angle (0, pi/2] between
    the track and the inner border where the track meets it at its start / end end.
    """

    start_xy: np.ndarray
    """(n, 2) start end of each track on the inner border."""
    end_xy: np.ndarray
    """(n, 2) end end of each track on the inner border."""
    start_angle_rad: np.ndarray
    """(n,) phi at the start ends, radians."""
    end_angle_rad: np.ndarray
    """(n,) phi at the end ends, radians."""

    def __post_init__(self) -> None:
        for name in ("start_xy", "end_xy", "start_angle_rad", "end_angle_rad"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        n = len(self.start_xy)
        if n < 1 or self.start_xy.shape != (n, 2) or self.end_xy.shape != (n, 2):
            raise PlanningError(
                f"track ends must be two (n, 2) arrays with n >= 1, got {self.start_xy.shape} "
                f"and {self.end_xy.shape}"
            )
        for name in ("start_angle_rad", "end_angle_rad"):
            angles = getattr(self, name)
            inside = (angles > 0.0) & (angles <= 0.5 * math.pi + 1e-9)
            if angles.shape != (n,) or not np.all(inside):
                raise PlanningError(f"{name} must be n angles in (0, pi/2], got {angles!r}")
        lengths = np.hypot(*(self.end_xy - self.start_xy).T)
        if np.any(lengths <= 0.0):
            raise PlanningError(f"track {int(np.argmin(lengths)) + 1} has zero length")
        steps = np.diff(self.lateral_m)
        if n > 1 and not (np.all(steps > 0) or np.all(steps < 0)):
            raise PlanningError(
                f"tracks must be numbered across the field, lateral offsets {self.lateral_m!r}"
            )

    @classmethod
    def parallel(
        cls,
        lateral_m: Sequence[float] | np.ndarray,
        *,
        start_along_m: Sequence[float] | np.ndarray | float = 0.0,
        end_along_m: Sequence[float] | np.ndarray | float = 50.0,
        heading_rad: float = 0.0,
        start_angle_rad: Sequence[float] | np.ndarray | float = 0.5 * math.pi,
        end_angle_rad: Sequence[float] | np.ndarray | float = 0.5 * math.pi,
    ) -> TrackEnds:
        """Tracks at `lateral_m` left of a line through the origin heading `heading_rad`,
        running from `start_along_m` to `end_along_m` along it (metres)."""
        lateral = np.asarray(lateral_m, dtype=float)
        n = len(lateral)
        u = np.array([math.cos(heading_rad), math.sin(heading_rad)])
        v = np.array([-u[1], u[0]])
        start = np.broadcast_to(np.asarray(start_along_m, dtype=float), (n,))
        end = np.broadcast_to(np.asarray(end_along_m, dtype=float), (n,))
        return cls(
            start_xy=start[:, None] * u + lateral[:, None] * v,
            end_xy=end[:, None] * u + lateral[:, None] * v,
            start_angle_rad=np.broadcast_to(np.asarray(start_angle_rad, dtype=float), (n,)).copy(),
            end_angle_rad=np.broadcast_to(np.asarray(end_angle_rad, dtype=float), (n,)).copy(),
        )

    def __len__(self) -> int:
        return len(self.start_xy)

    @property
    def direction(self) -> np.ndarray:
        """Unit vector of the forward driving direction (track 1's), map frame."""
        d = self.end_xy[0] - self.start_xy[0]
        return d / np.hypot(*d)

    @property
    def lateral_m(self) -> np.ndarray:
        """(n,) offset of each track to the left of the forward direction, metres."""
        u = self.direction
        return self.start_xy @ np.array([-u[1], u[0]])

    def along_m(self, at_end: bool) -> np.ndarray:
        """(n,) position of the start (False) or end (True) ends along the forward direction."""
        return (self.end_xy if at_end else self.start_xy) @ self.direction


def layout_of_tracks(
    tracks: Sequence[InnerTrack], *, implement_width_m: float, inner_area: Polygon | None = None
) -> TrackEnds:
    """The `TrackEnds` of `paddy.planning.tracks` inner tracks (ordered across the field).

    Their ends already include the over-covered lengths. Given the `inner_area`, the ends
    move back to where each centre line crosses the inner border and phi is recovered from
    the extension h = 0.5 w cot(phi), so eq. 4.1's term gives back exactly the tracks' own
    extension; without it the ends are taken as they are, perpendicular (phi = pi/2).
    """
    start = np.array([t.start for t in tracks], dtype=float).reshape(-1, 2)
    end = np.array([t.end for t in tracks], dtype=float).reshape(-1, 2)
    start_h, end_h = np.zeros(len(start)), np.zeros(len(start))
    if inner_area is not None and not inner_area.is_empty:
        for k, (a, b) in enumerate(zip(start, end, strict=True)):
            u = (b - a) / np.hypot(*(b - a))
            crossing = LineString([a - u, b + u]).intersection(inner_area)
            if crossing.is_empty:
                continue
            along = np.asarray(shapely.get_coordinates(crossing)) @ u
            start_h[k] = max(0.0, float(along.min() - a @ u))
            end_h[k] = max(0.0, float(b @ u - along.max()))
    u = (end - start) / np.hypot(*(end - start).T)[:, None]
    half = 0.5 * implement_width_m
    return TrackEnds(
        start_xy=start + start_h[:, None] * u,
        end_xy=end - end_h[:, None] * u,
        start_angle_rad=np.arctan2(half, start_h),
        end_angle_rad=np.arctan2(half, end_h),
    )
