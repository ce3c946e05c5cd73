"""Inner area and inner tracks with the adaptive overlap (dissertation sec. 3.2, Figs. 8, 9, 11).

Frames: `map` (ENU, metres). A track frame has u along the driving angle and v to its
left; tracks are ordered by increasing v. Track end points are implement-centre positions.

- Inner area (eq. 3.1): the levee moved inward by d_HL = n_h (w - w_o-init) + w_o-init, plus
  the levee clearance the headland passes keep (see `headland.headland_offsets`).
- Tracks fill the inner area's bounding box in the driving direction (its width w_m across
  the driving direction) with parallel swaths at spacing w - w_o (Fig. 9).
- Over-covered lengths (eq. 3.2, Fig. 11): a track runs on until the whole implement width
  has reached the inner border. As printed eq. 3.2 takes the arctan of an angle; for a swath
  of half-width 0.5 w meeting a border at angle phi the extension is 0.5 w |cot phi|
  (`over_covered_length_m`). We compute the exact extension for any border shape, a vertex
  inside the swath included (eq. 3.2's w' cases), as the extreme u of the swath strip
  clipped to the inner area.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Polygon

from paddy.errors import ConfigError
from paddy.field import Field


@dataclass(frozen=True)
class InnerTrack:
    """One inner-work track, implement centre from `start` to `end` along `direction`."""

    index: int
    """Position across the field, 0 at the smallest v (right of the driving direction)."""
    start: tuple[float, float]
    """Implement centre where the track begins (map metres)."""
    end: tuple[float, float]
    """Implement centre where the track ends, over-covered length included."""
    direction: float
    """Heading start -> end (rad, ENU): the driving angle."""

    @property
    def length_m(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])


@dataclass(frozen=True)
class TrackLayout:
    """The inner tracks of one plan and the numbers Table 12 reports about them."""

    tracks: tuple[InnerTrack, ...]
    overlap_m: float
    """Adaptive overlap w_o between neighbouring tracks (m); 0 with a single track."""
    inner_area: Polygon
    spacing_m: float
    """Distance between neighbouring track centre lines, w - w_o."""


def inner_border_distance_m(
    n_h: int, width_m: float, overlap_init_m: float, clearance_m: float = 0.0
) -> float:
    """d_HL (eq. 3.1), metres inward from the levee: n_h (w - w_o-init) + w_o-init (+ clearance)."""
    return n_h * (width_m - overlap_init_m) + overlap_init_m + clearance_m


def adaptive_overlap(
    span_m: float, width_m: float, overlap_init_m: float, overlap_min_m: float
) -> tuple[int, float]:
    """Number of tracks n_i and overlap w_o to cover a width w_m (Fig. 9 (a)).

    With n tracks at the initial overlap, the remaining width w_r = n w - (n-1) w_o - w_m is
    spare. If one track fewer still overlaps by at least the lower limit, drop it (Fig. 9
    (c)); otherwise spread w_r over the n - 1 overlaps (Fig. 9 (b)).
    """
    if span_m <= width_m:
        return 1, 0.0
    n = math.ceil((span_m - overlap_init_m) / (width_m - overlap_init_m) - 1e-9)
    if n - 1 >= 2:
        fewer = ((n - 1) * width_m - span_m) / (n - 2)
        if fewer >= overlap_min_m:
            return n - 1, fewer
    return n, (n * width_m - span_m) / (n - 1)


def over_covered_length_m(width_m: float, crossing_angle_rad: float) -> float:
    """Eq. 3.2, single border segment, corrected: 0.5 w |cot phi| past the centre-line crossing."""
    return 0.5 * width_m * abs(1.0 / math.tan(crossing_angle_rad))


def inner_tracks(
    field: Field,
    *,
    width_m: float,
    inner_border_m: float,
    overlap_init_m: float,
    overlap_min_m: float,
    angle_rad: float | None = None,
) -> TrackLayout:
    """Inner area (levee moved in by `inner_border_m`, eq. 3.1) and its tracks along `angle_rad`.

    `angle_rad` defaults to `Field.longest_edge_angle()`. An empty inner area gives no tracks.
    """
    if not 0.0 <= overlap_min_m <= overlap_init_m < width_m:
        raise ConfigError(
            f"overlaps must satisfy 0 <= min {overlap_min_m} <= init {overlap_init_m} "
            f"< width {width_m}"
        )
    angle = field.longest_edge_angle() if angle_rad is None else float(angle_rad)
    inner = field.inset(inner_border_m)
    if inner.is_empty or inner.area < 1e-6:
        return TrackLayout((), 0.0, Polygon(), width_m - overlap_init_m)
    c, s = math.cos(angle), math.sin(angle)
    # track frame: u = x c + y s, v = -x s + y c
    local = affinity.affine_transform(inner, [c, s, -s, c, 0.0, 0.0])
    u_min, v_min, u_max, v_max = local.bounds
    span = v_max - v_min
    n, overlap = adaptive_overlap(span, width_m, overlap_init_m, overlap_min_m)
    spacing = width_m - overlap
    if n == 1:
        centres = np.array([0.5 * (v_min + v_max)])
    else:
        centres = v_min + 0.5 * width_m + spacing * np.arange(n)
    tracks = []
    for v in centres:
        strip = shapely.clip_by_rect(
            local, u_min - 1.0, v - 0.5 * width_m, u_max + 1.0, v + 0.5 * width_m
        )
        if strip.is_empty or strip.area < 1e-9:
            continue
        a, _, b, _ = strip.bounds
        start = (a * c - v * s, a * s + v * c)
        end = (b * c - v * s, b * s + v * c)
        tracks.append(InnerTrack(len(tracks), start, end, angle))
    return TrackLayout(tuple(tracks), overlap, inner, spacing)
