"""The field: a walled paddy (its levee as a polygon) and its single entrance.

Geometry is in the local `map` frame of a `Georeference` (ENU, metres). Constructors
normalise the boundary (counter-clockwise, no duplicate or closing vertex), condition a
surveyed levee (`condition_boundary`: near-collinear vertices merged, the result inside the
levee as surveyed) and refuse unusable input with a `FieldError` that names the problem and,
where there is one, the vertex.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import json
import logging
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.validation import explain_validity

from paddy.errors import FieldError
from paddy.geo import Georeference
from paddy.geometry.clearance import ConvexField

MIN_AREA_M2 = 50.0
"""Smallest field the planner accepts; anything smaller is a unit or input mistake."""
DUPLICATE_TOL_M = 1e-3
"""Consecutive vertices closer than this are one vertex."""
ENTRANCE_TOL_M = 0.5
"""An entrance must lie within this distance of the levee."""
SURVEY_TOLERANCE_M = 0.05
"""Default merge tolerance of `condition_boundary`, metres: a bend of the levee deeper than
5 cm is kept. An RTK rover's points scatter 1-2 cm (standard deviation) about the true line,
single points 6-8 cm; on a surveyed ring that scatter, estimated from the ring itself, is
added to the tolerance (`NOISE_ALLOWANCE_SIGMA`), so noise makes no corner."""
CONTAINMENT_TOL_M = 1e-9
"""How far (metres) a conditioned boundary may stand outside the raw levee: float rounding."""

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Entrance:
    """The gap in the levee the tractor enters and leaves by."""

    x: float
    """Entrance centre on the levee, metres east in `map`."""
    y: float
    """Entrance centre on the levee, metres north in `map`."""
    edge: int
    """Index k of the boundary edge (vertex k -> vertex k+1) the entrance lies on."""

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


@dataclass(frozen=True)
class BoundaryReport:
    """What `condition_boundary` did to a surveyed levee."""

    vertices_in: int
    """Distinct vertices of the surveyed ring (duplicate and closing points not counted)."""
    vertices_out: int
    """Vertices of the conditioned boundary."""
    max_shift_m: float
    """Largest distance, metres, between the surveyed and the conditioned ring: shapely's
    (discrete) `hausdorff_distance`, the farthest any vertex of either ring lies from the
    other ring. 0 when the ring came through unchanged."""

    def as_dict(self) -> dict[str, int | float]:
        """The report as summary.json holds it: `vertices_in`, `vertices_out`, `max_shift_m`."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Field:
    """A validated paddy field in the local `map` frame."""

    boundary: Polygon
    """The levee as planned on: a simple polygon, counter-clockwise, in `map` metres; built
    by `from_vertices` it is the conditioned levee (`condition_boundary`), inside the raw one."""
    entrance: Entrance | None = None
    georef: Georeference | None = None
    name: str = "field"
    raw_boundary: Polygon | None = None
    """The levee as surveyed (counter-clockwise, duplicate and closing points dropped, not
    conditioned), `map` metres; None for a field built directly from a polygon."""
    boundary_report: BoundaryReport | None = None
    """What conditioning did to the surveyed levee; None for a field built directly."""

    @classmethod
    def from_vertices(
        cls,
        vertices: Sequence[Sequence[float]] | np.ndarray,
        *,
        entrance: Sequence[float] | None = None,
        georef: Georeference | None = None,
        name: str = "field",
        tolerance_m: float = SURVEY_TOLERANCE_M,
    ) -> Field:
        """Build a field from boundary vertices given in the georeference's local frame.

        The boundary is conditioned (`condition_boundary` with `tolerance_m`, metres; 0 keeps
        every vertex). `entrance` is a point (x, y) in the same frame; it is snapped onto the
        nearest edge of the conditioned boundary.
        """
        points = _clean_vertices(vertices)
        _refuse_degrees(points, georef)
        raw = _raw_levee(points)
        if raw.area < MIN_AREA_M2:
            raise FieldError(
                f"field area {raw.area:.3g} m2 is below {MIN_AREA_M2:g} m2; "
                "are the coordinates in metres?"
            )
        polygon, report = _conditioned(raw, tolerance_m)
        field = cls(polygon, None, georef, name, raw, report)
        if entrance is not None:
            field = field.with_entrance(entrance)
        return field

    def with_entrance(self, point: Sequence[float]) -> Field:
        """This field with its entrance at `point` (map frame), snapped onto the levee."""
        x, y = (float(v) for v in point)
        if not (math.isfinite(x) and math.isfinite(y)):
            raise FieldError(f"entrance ({x}, {y}) is not a finite point")
        ring = self.boundary.exterior
        distance = ring.distance(Point(x, y))
        if distance > ENTRANCE_TOL_M:
            nearest = ring.interpolate(ring.project(Point(x, y)))
            raise FieldError(
                f"entrance {self.describe((x, y))} is {distance:.2f} m from the levee "
                f"(nearest levee point {self.describe((nearest.x, nearest.y))}); it must lie "
                f"on the boundary (within {ENTRANCE_TOL_M} m)"
            )
        snapped = ring.interpolate(ring.project(Point(x, y)))
        verts = self.vertices
        edge_distances = [
            LineString([verts[k], verts[(k + 1) % len(verts)]]).distance(snapped)
            for k in range(len(verts))
        ]
        edge = int(np.argmin(edge_distances))
        return dataclasses.replace(self, entrance=Entrance(snapped.x, snapped.y, edge))

    def describe(self, xy: Sequence[float]) -> str:
        """A `map` point in the coordinates the field was given in (`Georeference.describe`),
        for messages."""
        if self.georef is None:
            return f"({float(xy[0]):.2f}, {float(xy[1]):.2f})"
        return self.georef.describe(np.asarray(xy, dtype=float))

    @property
    def vertices(self) -> np.ndarray:
        """Boundary vertices (n, 2), counter-clockwise, without the closing vertex."""
        return np.asarray(self.boundary.exterior.coords)[:-1]

    @cached_property
    def half_planes(self) -> ConvexField:
        """The levee as inward half-planes (`ConvexField`), built once per field; exact for a
        convex field only."""
        return ConvexField(self.vertices)

    @property
    def area_m2(self) -> float:
        return float(self.boundary.area)

    def edge_vectors(self) -> np.ndarray:
        """Edge k as the vector vertex k -> vertex k+1, (n, 2)."""
        v = self.vertices
        return np.roll(v, -1, axis=0) - v

    def interior_angles(self) -> np.ndarray:
        """Interior angle theta_k at each vertex k, radians in (0, 2 pi)."""
        edges = self.edge_vectors()
        incoming = np.roll(edges, 1, axis=0)
        turn = np.arctan2(
            incoming[:, 0] * edges[:, 1] - incoming[:, 1] * edges[:, 0],
            np.einsum("ij,ij->i", incoming, edges),
        )
        return math.pi - turn

    def is_convex(self) -> bool:
        return bool(np.all(self.interior_angles() < math.pi + 1e-9))

    def longest_edge_angle(self) -> float:
        """Direction (radians, ENU) of the longest boundary edge: the default driving angle."""
        edges = self.edge_vectors()
        k = int(np.argmax(np.hypot(edges[:, 0], edges[:, 1])))
        return float(math.atan2(edges[k, 1], edges[k, 0]))

    def inset(self, distance_m: float) -> Polygon:
        """The boundary moved inward by `distance_m` (mitred corners); may be empty."""
        inner = self.boundary.buffer(-distance_m, join_style="mitre", mitre_limit=50.0)
        if isinstance(inner, Polygon):
            return inner
        if inner.is_empty:
            return Polygon()
        return max(inner.geoms, key=lambda g: g.area)


def _clean_vertices(vertices: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """Vertices (n, 2) checked to be finite pairs, without duplicate or closing points."""
    try:
        points = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError) as exc:
        raise FieldError(f"field vertices are not numbers: {exc}") from exc
    if points.ndim != 2 or points.shape[1] != 2:
        raise FieldError(
            f"field vertices must be (x, y) pairs, got an array of shape {points.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        k = int(bad[0])
        raise FieldError(f"vertex {k} {tuple(points[k].tolist())} is not finite")
    points = _without_duplicates(points)
    if len(points) < 3:
        raise FieldError(f"a field needs at least 3 distinct vertices, got {len(points)}")
    return points


def _raw_levee(points: np.ndarray) -> Polygon:
    """The polygon of cleaned vertices, checked to be simple, oriented counter-clockwise."""
    polygon = Polygon(points)
    if not polygon.is_valid:
        reason = explain_validity(polygon)
        raise FieldError(f"field boundary is not a simple polygon: {reason}")
    return shapely.geometry.polygon.orient(polygon, sign=1.0)


def _refuse_degrees(points: np.ndarray, georef: Georeference | None) -> None:
    """Refuse lat/lon pairs passed where metres are expected (a tiny field near 0..180)."""
    absolute = points if georef is None else georef.to_projected(points)
    span = np.ptp(absolute, axis=0)
    looks_like_degrees = (
        np.all(np.abs(absolute[:, 0]) <= 180.0) and np.all(np.abs(absolute[:, 1]) <= 180.0)
    )
    if looks_like_degrees and float(span.max()) < 1.0:
        raise FieldError(
            f"vertex 0 {tuple(absolute[0].tolist())} looks like degrees (lat/lon) but metres "
            "are expected; give the field as WGS84 GeoJSON or in projected (TM/UTM) metres"
        )


# --- boundary conditioning ---------------------------------------------------------------

NOISE_ALLOWANCE_SIGMA = 4.0
"""Survey scatter added to the merge tolerance of a round, in standard deviations of the
ring's estimated noise (`_survey_noise`): a point of a straight levee walked with noise
sigma lies up to 3-4 sigma from the chord between two other noisy points. On the bench
corpus's surveyed rings 3 to 8 condition alike; 2 leaves a noise corner now and then."""
NOISE_OFFSET_CAP_M = 0.2
"""A vertex farther than this (metres) from its neighbours' chord is a corner or a bend, not
noise: it does not enter the noise estimate."""
NOISE_MIN_RUNS = 8
"""Fewest runs of three consecutive noise-sized offsets from which a ring's noise is
estimated; a sparser ring (a clean polygon, a drawn outline) counts as noise-free."""
NOISE_FLOOR_M = 0.001
"""Estimated noise below this (metres) is the curvature of a smooth levee or float rounding,
not survey noise: the ring counts as noise-free and conditions as such."""


def condition_boundary(
    ring: Sequence[Sequence[float]] | np.ndarray, *, tolerance_m: float = SURVEY_TOLERANCE_M
) -> tuple[Polygon, BoundaryReport]:
    """A surveyed levee `ring` ((n, 2) metres, e.g. `map`) conditioned for planning.

    The ring may run either way round, repeat a point (consecutive points within
    DUPLICATE_TOL_M) and close on its first point. Vertices lying within `tolerance_m`
    (metres) of the chord that would replace them merge: survey noise along a straight
    levee, exactly collinear points and dents no deeper than the tolerance go, so a surveyed
    rectangle comes back as 4 corners; a bend deeper than the tolerance stays, so a really
    concave field stays concave. On a noisy ring the tolerance grows by the ring's own
    scatter, NOISE_ALLOWANCE_SIGMA times its noise as estimated from the ring
    (`_survey_noise`; 0 for a clean, sparse or smoothly drawn ring, which conditions as if
    the allowance did not exist): single points of an RTK walk lie farther off the line
    than 5 cm, and would otherwise stay as corners of 180-184 deg.

    The result is an inner approximation: it never lies outside the raw levee (by more than
    CONTAINMENT_TOL_M of float rounding). Douglas-Peucker (shapely `simplify`, topology
    preserving) picks the corners, and where it has kept two for one gentle bend, one
    surveyed point replaces them if every point lies within the tolerance of the two chords
    through it; on a noisy ring each corner then moves to the point where its neighbours'
    run splits best into two straight edges. Each edge is then the line fitted to the
    surveyed points it replaces, moved inward parallel to itself until every one of those
    points lies on or outside it, and consecutive lines meet at the new corners. An edge
    where that fails (its lines meet on the wrong side, it leaves the levee or crosses
    another edge) keeps the points it would have replaced, and its neighbours too if that
    is not enough; the rest of the ring is merged all the same. Such rounds repeat until no
    vertex lies within `tolerance_m` of its neighbours' chord, or until a round merges
    nothing more (the ring stays as the last round left it, with a warning).

    A ring with no vertex within `tolerance_m` of its neighbours' chord comes back as it is,
    only oriented counter-clockwise, so conditioning is idempotent; `tolerance_m` 0 only
    normalises. Returns the polygon (counter-clockwise) and its `BoundaryReport`.

    Raises FieldError for a ring that is not a simple polygon of at least 3 finite vertices.
    """
    return _conditioned(_raw_levee(_clean_vertices(ring)), tolerance_m)


def _conditioned(raw: Polygon, tolerance_m: float) -> tuple[Polygon, BoundaryReport]:
    """`raw` (simple, counter-clockwise) conditioned with `tolerance_m`, and the report."""
    if not (math.isfinite(tolerance_m) and tolerance_m >= 0.0):
        raise FieldError(f"boundary tolerance {tolerance_m} m must be a finite value >= 0")
    points = np.asarray(raw.exterior.coords)[:-1]
    vertices_in = len(points)
    conditioned = raw
    while tolerance_m > 0.0 and not _is_clean(points, tolerance_m):
        noise_m = _survey_noise(points)
        merge_m = tolerance_m + NOISE_ALLOWANCE_SIGMA * noise_m
        merged = _merge_step(points, merge_m, noisy=noise_m > 0.0)
        if merged is None or len(merged) >= len(points):
            _log.warning(
                "levee of %d vertices left with %d: merging within %.3g m would leave the "
                "levee or break the polygon", vertices_in, len(points), merge_m,
            )
            break
        points = merged
        conditioned = Polygon(points)
    shift = 0.0 if conditioned is raw else raw.exterior.hausdorff_distance(conditioned.exterior)
    return conditioned, BoundaryReport(vertices_in, len(points), float(shift))


def _is_clean(points: np.ndarray, tolerance_m: float) -> bool:
    """Whether every vertex lies farther than `tolerance_m` from its neighbours' chord."""
    chords = shapely.linestrings(
        np.stack([np.roll(points, 1, axis=0), np.roll(points, -1, axis=0)], axis=1)
    )
    return bool(np.all(shapely.distance(shapely.points(points), chords) > tolerance_m))


def _survey_noise(points: np.ndarray) -> float:
    """Standard deviation (metres) of the survey noise across the levee, estimated from the
    ring `points` itself; 0 for a noise-free ring.

    Each vertex k lies at a signed offset e_k from the chord of its neighbours; the offset
    less the mean of its neighbours' offsets, f_k = e_k - (e_k-1 + e_k+1) / 2, is 0 along a
    straight edge or an evenly drawn curve, and along a levee walked with noise of
    deviation sigma across it has deviation sqrt(4.375) sigma (f_k = 1.5 n_k - n_k-1 -
    n_k+1 + (n_k-2 + n_k+2) / 4 in the noise n). So sigma = 1.4826 median|f_k| /
    sqrt(4.375) (the median absolute deviation, blind to the few corners), over the
    vertices whose offset and both neighbours' lie within NOISE_OFFSET_CAP_M; 0 with fewer
    than NOISE_MIN_RUNS such vertices or below NOISE_FLOOR_M.
    """
    before, after = np.roll(points, 1, axis=0), np.roll(points, -1, axis=0)
    chord, rel = after - before, points - before
    length = np.hypot(chord[:, 0], chord[:, 1])
    cross = chord[:, 0] * rel[:, 1] - chord[:, 1] * rel[:, 0]
    offset = np.divide(cross, length, out=np.full(len(points), np.inf), where=length > 0.0)
    small = np.abs(offset) <= NOISE_OFFSET_CAP_M
    runs = small & np.roll(small, 1) & np.roll(small, -1)
    if np.count_nonzero(runs) < NOISE_MIN_RUNS:
        return 0.0
    detrended = offset - 0.5 * (np.roll(offset, 1) + np.roll(offset, -1))
    sigma = float(1.4826 * np.median(np.abs(detrended[runs])) / math.sqrt(4.375))
    return sigma if sigma >= NOISE_FLOOR_M else 0.0


def _merge_step(points: np.ndarray, merge_m: float, *, noisy: bool) -> np.ndarray | None:
    """One round of merging within `merge_m` (metres) on the ring `points` (counter-clockwise;
    `noisy`: its survey noise is estimated above 0): its corners (`_corner_indices`), each
    edge moved inward onto the points it replaces and re-intersected (`_fitted_ring`). An
    edge where that fails keeps the surveyed vertices it would replace, then its neighbours
    too, until the ring holds. None where fewer than 3 corners remain."""
    corners = _corner_indices(points, merge_m, placed=noisy)
    if len(corners) < 3:
        return None
    n = len(points)
    while True:
        merged, failed = _fitted_ring(points, corners)
        if not failed:
            return merged
        m = len(corners)
        kept = set(corners.tolist())
        for reach in (0, 1):  # the failed edges' own points, else their neighbours' too
            for edge in failed:
                for k in range(edge - reach, edge + reach + 1):
                    kept.update(_span(n, corners[k % m], corners[(k + 1) % m]).tolist())
            if len(kept) > m:
                break
        else:
            return None  # pragma: no cover - those edges are surveyed ones already
        corners = np.array(sorted(kept))


def _fitted_ring(points: np.ndarray, corners: np.ndarray) -> tuple[np.ndarray, set[int]]:
    """The ring of `points` (counter-clockwise) with edge k replacing the vertices from
    `corners[k]` to `corners[k + 1]` (`_inner_line`), consecutive edges intersected; and the
    edges k where that fails: their lines meet on the wrong side, they leave the levee or
    cross another edge. Where none fails, the ring without duplicate vertices."""
    n, m = len(points), len(corners)
    lines = [
        _inner_line(points, _span(n, a, b))
        for a, b in zip(corners, np.roll(corners, -1), strict=True)
    ]
    vertices, failed = [], set()
    for k, corner in enumerate(corners):
        (normal_in, offset_in, moved_in), (normal_out, offset_out, moved_out) = (
            lines[k - 1], lines[k],
        )
        system = np.array([normal_in, normal_out])
        if not (moved_in or moved_out):
            vertices.append(points[corner])  # both edges kept: the vertex stays bitwise
        elif abs(np.linalg.det(system)) < 1e-12:
            vertices.append(points[corner])
            failed.update(((k - 1) % m, k))
        else:
            vertices.append(np.linalg.solve(system, np.array([offset_in, offset_out])))
    merged = np.array(vertices)
    chords = points[np.roll(corners, -1)] - points[corners]
    ahead = np.einsum("ij,ij->i", np.roll(merged, -1, axis=0) - merged, chords)
    failed.update(np.flatnonzero(ahead <= 0.0).tolist())  # an edge turned round
    if failed:
        return merged, failed
    inside = Polygon(points).buffer(CONTAINMENT_TOL_M)
    shapely.prepare(inside)
    edges = shapely.linestrings(np.stack([merged, np.roll(merged, -1, axis=0)], axis=1))
    failed.update(np.flatnonzero(~shapely.contains(inside, edges)).tolist())
    failed.update(_crossing_edges(edges))
    if failed:
        return merged, failed
    ring = _without_duplicates(merged)
    polygon = Polygon(ring) if len(ring) >= 3 else Polygon()
    if not (polygon.is_valid and polygon.exterior.is_ccw and inside.contains(polygon)):
        return merged, set(range(m))  # pragma: no cover - all edges inside, none crossing
    return ring, set()


def _crossing_edges(edges: np.ndarray) -> set[int]:
    """Indices of the ring's `edges` (shapely line strings, in ring order) that touch or
    cross an edge other than their neighbours; edges shorter than DUPLICATE_TOL_M (two
    corners become one) are skipped, their neighbours counted as adjacent."""
    proper = np.flatnonzero(shapely.length(edges) > DUPLICATE_TOL_M)
    m = len(proper)
    if m < 4:
        return set()
    i, j = shapely.STRtree(edges[proper]).query(edges[proper], predicate="intersects")
    gap = (j - i) % m
    return set(proper[i[(gap > 1) & (gap < m - 1)]].tolist())


def _corner_indices(points: np.ndarray, tolerance_m: float, *, placed: bool) -> np.ndarray:
    """Indices (ascending) of the vertices kept: Douglas-Peucker, then near-collinear
    vertices (the ring's start among them) merged one at a time, closest first, then
    gentle bends kept as two corners brought back to one (`_collapse_bends`), then, if
    `placed` (a noisy ring), each corner moved to where it best splits its neighbours' run
    (`_placed_corners`)."""
    simplified = Polygon(points).simplify(tolerance_m, preserve_topology=True)
    index = {xy: k for k, xy in enumerate(map(tuple, points.tolist()))}
    try:
        corners = sorted({index[xy] for xy in simplified.exterior.coords})
    except (KeyError, AttributeError):
        corners = list(range(len(points)))

    def deviation(j: int) -> float:
        return _chord_deviation(points, corners[j - 1], corners[(j + 1) % len(corners)])

    deviations = [deviation(j) for j in range(len(corners))]
    while len(corners) > 3:
        j = int(np.argmin(deviations))
        if deviations[j] > tolerance_m:
            break
        del corners[j], deviations[j]
        for i in (j - 1, j % len(corners)):
            deviations[i] = deviation(i)
    corners = _collapse_bends(points, corners, tolerance_m)
    if placed:
        corners = _placed_corners(points, corners, tolerance_m)
    return np.array(sorted(corners))


def _placed_corners(points: np.ndarray, corners: list[int], tolerance_m: float) -> list[int]:
    """`corners` (indices into the ring `points`, in ring order), each moved to the vertex
    between its two neighbours that best splits their run into two straight edges: the
    least total squared distance (m2) of the run's vertices from the two lines fitted to
    them (total least squares), where both edges keep their vertices within `tolerance_m`
    (metres) of their chords.

    Douglas-Peucker keeps the vertex farthest from the chord; on a noisy gentle bend that
    may be a point a metre or two before the bend, and the short edge's line, fitted
    through it, then tilts by a few tenths of a degree.
    """
    corners = list(corners)
    n, m = len(points), len(corners)
    if m < 3:
        return corners
    scatter = _RunScatter(points)
    moved = True
    while moved:  # each move lowers the total squared distance, so this ends
        moved = False
        for j in range(m):
            before, here, after = corners[j - 1], corners[j], corners[(j + 1) % m]
            run = _span(n, before, after)
            if len(run) < 4:
                continue
            candidates = run[1:-1]
            cost = scatter.squared_distance(before, candidates) + scatter.squared_distance(
                candidates, after
            )
            now = float(cost[np.flatnonzero(candidates == here)[0]])
            for at in np.argsort(cost, kind="stable"):
                k = int(candidates[at])
                if k == here or cost[at] >= now - 1e-12:
                    break
                if max(
                    _chord_deviation(points, before, k), _chord_deviation(points, k, after)
                ) <= tolerance_m:
                    corners[j], moved = k, True
                    break
    return corners


class _RunScatter:
    """Total-least-squares residuals of runs of a ring's vertices, from prefix sums of
    their moments (coordinates centred on the ring's mean)."""

    def __init__(self, points: np.ndarray) -> None:
        centred = np.vstack([points, points]) - points.mean(axis=0)  # twice: runs wrap
        x, y = centred.T
        moments = np.column_stack([np.ones_like(x), x, y, x * x, x * y, y * y])
        self._prefix = np.vstack([np.zeros(6), np.cumsum(moments, axis=0)])
        self._n = len(points)

    def squared_distance(self, start: np.ndarray | int, end: np.ndarray | int) -> np.ndarray:
        """Sum of squared distances (m2) of the vertices `start`..`end` (inclusive, ring
        order; arrays broadcast) from the line fitted to them."""
        start, end = np.broadcast_arrays(np.asarray(start), np.asarray(end))
        end = np.where(end < start, end + self._n, end)
        count, sx, sy, sxx, sxy, syy = (self._prefix[end + 1] - self._prefix[start]).T
        vxx, vyy, vxy = sxx - sx * sx / count, syy - sy * sy / count, sxy - sx * sy / count
        return np.maximum(0.5 * (vxx + vyy) - np.hypot(0.5 * (vxx - vyy), vxy), 0.0)


def _collapse_bends(points: np.ndarray, corners: list[int], tolerance_m: float) -> list[int]:
    """`corners` (ascending indices into the ring `points`) with each pair of neighbours that
    one vertex between them can replace, replaced by it: the vertex k that keeps every vertex
    from the corner before the pair to the corner after it within `tolerance_m` (metres) of
    the chords (before, k) and (k, after), the one with the smallest such distance.

    A gentle bend (a few degrees) is where Douglas-Peucker, led by the survey noise, picks a
    point a metre or two to one side of the bend and then needs a second one on the other
    side; removing either one alone cuts the bend deeper than the tolerance, replacing both
    by the point at the bend does not.
    """
    corners = list(corners)
    j = 0
    while len(corners) > 3 and j < len(corners):
        m = len(corners)
        before, first, second, after = (corners[(j + i) % m] for i in (-1, 0, 1, 2))
        k = _bend_vertex(points, (before, first, second, after), tolerance_m)
        if k is None:
            j += 1
            continue
        corners = sorted({*corners} - {first, second} | {k})
        j = max(corners.index(k) - 1, 0)  # the pairs beside the new corner are new
    return corners


def _bend_vertex(
    points: np.ndarray, corners: tuple[int, int, int, int], tolerance_m: float
) -> int | None:
    """The vertex from `first` to `second` of the ring `points` that best replaces both, for
    `corners` = (before, first, second, after) in counter-clockwise order: the one whose
    chords from `before` and to `after` pass nearest to every vertex from `before` to
    `after`, if that is within `tolerance_m` metres; else None."""
    before, first, second, after = corners
    n = len(points)
    span = _span(n, before, after)
    offset = len(_span(n, before, first)) - 1  # where `first` stands in span
    candidates = span[offset : offset + len(_span(n, first, second))]
    start, end = points[before], points[after]
    # the two corners replaced must lie near the new chords: a cheap first sieve
    sieve = np.maximum(
        _segment_distances(points[[first]], start, points[candidates])[:, 0],
        _segment_distances(points[[second]], points[candidates], end)[:, 0],
    )
    best, best_deviation = None, tolerance_m
    for at in np.flatnonzero(sieve <= tolerance_m) + offset:  # the candidate's place in span
        k = points[span[at]]
        deviation = max(
            float(_segment_distances(points[span[: at + 1]], start, k).max()),
            float(_segment_distances(points[span[at:]], k, end).max()),
        )
        if deviation <= best_deviation:
            best, best_deviation = int(span[at]), deviation
    return best


def _segment_distances(cloud: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Distances (c, s), metres, of the points `cloud` (s, 2) from the segments `start` ->
    `end` (each (c, 2) or (2,), broadcast to c segments)."""
    start, end = np.broadcast_arrays(np.atleast_2d(start), np.atleast_2d(end))
    along = end - start  # (c, 2)
    length2 = np.einsum("ij,ij->i", along, along)
    rel = cloud[None, :, :] - start[:, None, :]  # (c, s, 2)
    t = np.einsum("csi,ci->cs", rel, along) / np.where(length2 > 0.0, length2, 1.0)[:, None]
    foot = np.clip(t, 0.0, 1.0)[:, :, None] * along[:, None, :]
    return np.hypot(*np.moveaxis(rel - foot, -1, 0))


def _chord_deviation(points: np.ndarray, start: int, end: int) -> float:
    """Farthest distance, metres, of the ring vertices `start`..`end` (counter-clockwise)
    from the chord `start` -> `end`."""
    chord = LineString([points[start], points[end]])
    run = points[_span(len(points), start, end)]
    return float(shapely.distance(shapely.points(run), chord).max())


def _span(n: int, start: int, end: int) -> np.ndarray:
    """Indices of a ring of n vertices from `start` to `end` inclusive, counter-clockwise."""
    return np.arange(start, end + 1) if start < end else np.r_[start:n, 0 : end + 1]


def _inner_line(points: np.ndarray, span: np.ndarray) -> tuple[np.ndarray, float, bool]:
    """The edge replacing the vertices `span` as a line normal . x = offset (normal pointing
    into the field): fitted to them (total least squares), then moved inward until all lie on
    or outside it. The flag says whether it differs from the chord (vertices were merged)."""
    start, end = points[span[0]], points[span[-1]]
    chord = end - start
    if len(span) == 2:
        direction = chord / np.hypot(*chord)
    else:
        cloud = points[span]
        direction = np.linalg.svd(cloud - cloud.mean(axis=0))[2][0]
        direction = direction if direction @ chord > 0.0 else -direction
    normal = np.array([-direction[1], direction[0]])
    return normal, float(np.max(points[span] @ normal)), len(span) > 2


def _without_duplicates(points: np.ndarray) -> np.ndarray:
    """`points` without consecutive duplicates (within DUPLICATE_TOL_M) and closing point."""
    keep = [0]
    for k in range(1, len(points)):
        if np.hypot(*(points[k] - points[keep[-1]])) > DUPLICATE_TOL_M:
            keep.append(k)
    points = points[keep]
    if len(points) > 1 and np.hypot(*(points[-1] - points[0])) <= DUPLICATE_TOL_M:
        points = points[:-1]
    return points


# --- field files -------------------------------------------------------------------------

REFERENCE_FIELDS: tuple[str, ...] = (
    "triangle", "quadrilateral", "pentagon", "trapezoid", "rectangle", "field_test", "ten_ha",
)
"""Names of the reference fields shipped in `paddy/data/` (see tests/fixtures/README.md)."""
DEFAULT_FIELD = "pentagon"
"""The embedded field the CLI and demos use when none is given."""
GEOJSON_SUFFIXES = (".geojson", ".json")
UNSUPPORTED_SUFFIXES = (".shp", ".kml", ".kmz", ".gpkg", ".gpx", ".zip", ".dxf")
DEGREE_SPAN = 1.0
"""A text field whose coordinates all lie within +-180 and span less than this is in degrees."""


def read_field(
    path: str | Path,
    *,
    crs: str | None = None,
    entrance: tuple[float, float] | None = None,
    name: str | None = None,
    tolerance_m: float = SURVEY_TOLERANCE_M,
) -> Field:
    """Read a field file: WGS84 GeoJSON or the dissertation's projected text format.

    GeoJSON (RFC 7946, lon/lat degrees): a Polygon, a Feature or a FeatureCollection holding
    exactly one polygon, without holes. It is projected onto a transverse Mercator tangent at
    the polygon's centroid (`Georeference.centred_on`); the local origin is that centroid.
    The entrance comes from the feature property `entrance: [lon, lat]` or from `entrance`
    (lon, lat).

    Text (sec. 3.2 input, Table 6 coordinates): one `easting northing` vertex per line in
    metres, separated by whitespace or commas; `#` starts a comment; optional lines
    `entrance E N` and `crs EPSG:5186`. The local origin is the floor of the smallest
    easting and northing; `crs` (option first, then the file's line) may stay None, in which
    case lat/lon cannot be computed. `entrance` is then (E, N) in metres.

    Either way the levee is conditioned (`condition_boundary` with `tolerance_m`, metres);
    `Field.raw_boundary` keeps it as read.

    Raises FieldError naming the file and the offending line or vertex.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise FieldError(f"cannot read field file {path}: {exc.strerror or exc}") from exc
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FieldError(
            f"{path}: unknown field format (not a text file); give GeoJSON or "
            "'easting northing' text"
        ) from exc
    head = text.lstrip()[:1]
    suffix = path.suffix.lower()
    try:
        if suffix in GEOJSON_SUFFIXES or head == "{":
            if crs is not None:
                raise FieldError(f"crs {crs!r} given for GeoJSON, which is always WGS84 lon/lat")
            try:
                obj = json.loads(text)
            except json.JSONDecodeError as exc:
                raise FieldError(f"not valid JSON: {exc}") from exc
            return _field_from_geojson(
                obj, entrance=entrance, name=name, fallback_name=path.stem,
                tolerance_m=tolerance_m,
            )
        if suffix in UNSUPPORTED_SUFFIXES or head == "<":
            raise FieldError(
                f"unknown field format {suffix or head!r}; give GeoJSON (.geojson/.json) or "
                "the projected text format (.txt, 'easting northing' per line)"
            )
        return field_from_text(
            text, crs=crs, entrance=entrance, name=name or path.stem, tolerance_m=tolerance_m
        )
    except FieldError as exc:
        raise FieldError(f"{path}: {exc}") from exc


def field_from_text(
    text: str,
    *,
    crs: str | None = None,
    entrance: tuple[float, float] | None = None,
    name: str = "field",
    tolerance_m: float = SURVEY_TOLERANCE_M,
) -> Field:
    """A field from the projected text format (see `read_field`); entrance as (E, N) metres,
    boundary conditioned with `tolerance_m` (metres)."""
    vertices: list[tuple[float, float]] = []
    lines: list[int] = []
    file_entrance: tuple[float, float] | None = None
    entrance_line = 0
    file_crs: str | None = None
    for number, raw_line in enumerate(text.splitlines(), start=1):
        tokens = [t for t in re.split(r"[\s,;]+", raw_line.split("#", 1)[0].strip()) if t]
        if not tokens:
            continue
        keyword = tokens[0].lower()
        if keyword == "crs":
            if len(tokens) != 2:
                raise FieldError(f"line {number}: expected 'crs NAME', got {raw_line.strip()!r}")
            if file_crs is not None:
                raise FieldError(f"line {number}: a second 'crs' line; give the CRS once")
            file_crs = tokens[1]
        elif keyword == "entrance":
            if file_entrance is not None:
                raise FieldError(
                    f"line {number}: a second 'entrance' line (the first is line "
                    f"{entrance_line}); a field has one entrance"
                )
            file_entrance = _text_pair(tokens[1:], number, raw_line, "entrance E N")
            entrance_line = number
        elif not vertices and all(t.lower() in _HEADER_WORDS for t in tokens):
            continue  # a CSV header such as "easting,northing"
        else:
            vertices.append(_text_pair(tokens, number, raw_line, "easting northing"))
            lines.append(number)
    if not vertices:
        raise FieldError(
            "unknown field format: no 'easting northing' vertex lines found "
            "(give GeoJSON or the projected text format)"
        )
    points = np.array(vertices, dtype=float)
    labels = [f"line {n}" for n in lines]
    if len(points) < 3:
        raise FieldError(f"a field needs at least 3 vertices, got {len(points)}")
    if np.all(np.abs(points) <= 180.0) and float(np.ptp(points, axis=0).max()) < DEGREE_SPAN:
        raise FieldError(
            f"{labels[0]}: {vertices[0]} looks like lon/lat degrees, but the text format takes "
            "projected metres (easting northing); give WGS84 fields as GeoJSON"
        )
    _refuse_crossing_edges(points, labels)
    origin = np.floor(points.min(axis=0))
    georef = Georeference(float(origin[0]), float(origin[1]), crs or file_crs)
    entrance_en = entrance if entrance is not None else file_entrance
    local_entrance = None if entrance_en is None else georef.to_local(np.array(entrance_en))
    return Field.from_vertices(
        georef.to_local(points), entrance=local_entrance, georef=georef, name=name,
        tolerance_m=tolerance_m,
    )


def field_from_geojson(
    obj: dict[str, Any],
    *,
    entrance: tuple[float, float] | None = None,
    name: str | None = None,
    tolerance_m: float = SURVEY_TOLERANCE_M,
) -> Field:
    """A field from an in-memory GeoJSON object (see `read_field`); entrance as (lon, lat),
    boundary conditioned with `tolerance_m` (metres).

    The name is `name`, else the feature's `name` property, else "field".
    """
    return _field_from_geojson(
        obj, entrance=entrance, name=name, fallback_name="field", tolerance_m=tolerance_m
    )


def _field_from_geojson(
    obj: dict[str, Any],
    *,
    entrance: tuple[float, float] | None,
    name: str | None,
    fallback_name: str,
    tolerance_m: float,
) -> Field:
    if not isinstance(obj, dict) or "type" not in obj:
        raise FieldError("GeoJSON must be an object with a 'type' member")
    crs = obj.get("crs") or {}
    if not (isinstance(crs, dict) and isinstance(crs.get("properties") or {}, dict)):
        raise FieldError("GeoJSON crs must be an object with an object of 'properties'")
    crs_name = str((crs.get("properties") or {}).get("name", "CRS84"))
    if not crs_name.upper().endswith(("CRS84", "4326")):
        raise FieldError(f"GeoJSON crs {crs_name!r} is not WGS84; RFC 7946 GeoJSON is lon/lat")
    geometry, properties = _single_polygon(obj)
    ring = _polygon_ring(geometry)
    labels = [f"vertex {k}" for k in range(len(ring))]
    _refuse_crossing_edges(ring, labels)
    centroid = Polygon(ring).centroid  # in degrees: close enough to centre the projection
    lon0, lat0 = (centroid.x, centroid.y) if not centroid.is_empty else ring.mean(axis=0)
    georef = Georeference.centred_on(lon0, lat0)
    local = georef.from_lonlat(ring[:, 0], ring[:, 1])
    lonlat_entrance = entrance if entrance is not None else properties.get("entrance")
    local_entrance = None
    if lonlat_entrance is not None:
        lon, lat = _lonlat(lonlat_entrance, "entrance")
        local_entrance = georef.from_lonlat(np.array([lon]), np.array([lat]))[0]
    label = name or str(properties.get("name") or fallback_name)
    return Field.from_vertices(
        local, entrance=local_entrance, georef=georef, name=label, tolerance_m=tolerance_m
    )


def reference_field(name: str, *, tolerance_m: float = SURVEY_TOLERANCE_M) -> Field:
    """One of `REFERENCE_FIELDS`, loaded from the package's `data/` folder (clean polygons:
    conditioning keeps their vertices as they are)."""
    if name not in REFERENCE_FIELDS:
        raise FieldError(f"unknown reference field {name!r}; known: {', '.join(REFERENCE_FIELDS)}")
    resource = importlib.resources.files("paddy") / "data" / f"{name}.txt"
    try:
        return field_from_text(
            resource.read_text(encoding="utf-8"), name=name, tolerance_m=tolerance_m
        )
    except FieldError as exc:
        raise FieldError(f"reference field {name}: {exc}") from exc


def default_field() -> Field:
    """The embedded default field (the pentagon, 4361.3 m2)."""
    return reference_field(DEFAULT_FIELD)


FIELD_SPEC_HELP = (
    f"field file (GeoJSON or projected text), 'default' ({DEFAULT_FIELD}) or a reference "
    f"field: {', '.join(REFERENCE_FIELDS)}"
)
"""Command-line help of a field argument (`load_field`)."""


def load_field(
    spec: str | Path,
    *,
    crs: str | None = None,
    entrance: Sequence[float] | None = None,
    tolerance_m: float = SURVEY_TOLERANCE_M,
) -> Field:
    """A field named on the command line: a file (`read_field`), 'default' or a reference
    field's name (an existing file of that name wins). `entrance` is in the file's
    coordinates (projected metres, or lon/lat for GeoJSON); a reference field's are
    projected (EPSG:5186). The boundary is conditioned with `tolerance_m` (metres)."""
    name = str(spec)
    if name == "default" or (name in REFERENCE_FIELDS and not Path(name).exists()):
        field = reference_field(DEFAULT_FIELD if name == "default" else name,
                                tolerance_m=tolerance_m)
        if entrance is None:
            return field
        point = np.asarray(entrance, dtype=float)[None, :]
        return field.with_entrance(
            field.georef.to_local(point)[0] if field.georef is not None else point[0]
        )
    return read_field(
        spec, crs=crs, entrance=None if entrance is None else tuple(entrance),
        tolerance_m=tolerance_m,
    )


_HEADER_WORDS = frozenset({"easting", "northing", "e", "n", "x", "y"})


def _text_pair(tokens: list[str], number: int, raw_line: str, form: str) -> tuple[float, float]:
    if len(tokens) != 2:
        raise FieldError(f"line {number}: expected '{form}', got {raw_line.strip()!r}")
    try:
        e, n = float(tokens[0]), float(tokens[1])
    except ValueError:
        raise FieldError(
            f"line {number}: cannot read {raw_line.strip()!r} as '{form}' (metres)"
        ) from None
    if not (math.isfinite(e) and math.isfinite(n)):
        raise FieldError(f"line {number}: ({e}, {n}) is not a finite point")
    return e, n


def _is_polygon_feature(feature: Any) -> bool:
    geometry = feature.get("geometry") if isinstance(feature, dict) else None
    return isinstance(geometry, dict) and geometry.get("type") in ("Polygon", "MultiPolygon")


def _single_polygon(obj: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The one polygon geometry of a GeoJSON object and its feature's properties."""
    kind = obj["type"]
    if kind == "FeatureCollection":
        features = obj.get("features") or []
        polygons = [f for f in features if _is_polygon_feature(f)]
        if len(polygons) != 1:
            raise FieldError(
                f"a FeatureCollection must hold exactly one polygon feature, found {len(polygons)}"
            )
        return _single_polygon(polygons[0])
    if kind == "Feature":
        geometry = obj.get("geometry")
        if not isinstance(geometry, dict):
            raise FieldError("GeoJSON Feature has no geometry")
        properties = obj.get("properties") or {}
        if not isinstance(properties, dict):
            raise FieldError("GeoJSON Feature properties must be an object")
        return geometry, dict(properties)
    if kind in ("Polygon", "MultiPolygon"):
        return obj, {}
    raise FieldError(
        f"GeoJSON {kind!r} is not a field: give a Polygon, Feature or FeatureCollection"
    )


def _polygon_ring(geometry: dict[str, Any]) -> np.ndarray:
    """The exterior ring (n, 2) lon/lat of a Polygon (or single-part MultiPolygon)."""
    kind = geometry.get("type")
    coords = geometry.get("coordinates")
    if kind == "MultiPolygon":
        if not isinstance(coords, list) or len(coords) != 1:
            parts = len(coords) if isinstance(coords, list) else 0
            raise FieldError(f"MultiPolygon with {parts} parts: a field is one polygon")
        coords = coords[0]
    elif kind != "Polygon":
        raise FieldError(f"GeoJSON geometry {kind!r} is not a Polygon")
    if not isinstance(coords, list) or not coords:
        raise FieldError("GeoJSON Polygon has no coordinates")
    if len(coords) > 1:
        raise FieldError(
            f"the polygon has {len(coords) - 1} hole(s): holes (in-field obstacles) are not "
            "supported"
        )
    ring = coords[0]
    if not isinstance(ring, list):
        raise FieldError("GeoJSON Polygon ring is not a list of positions")
    points = np.array([_lonlat(p, f"vertex {k}") for k, p in enumerate(ring)], dtype=float)
    if len(points) < 3:
        raise FieldError(f"a field needs at least 3 vertices, got {len(points)}")
    return points


def _lonlat(position: Any, label: str) -> tuple[float, float]:
    """A GeoJSON position [lon, lat(, alt)] checked to be WGS84 degrees."""
    try:
        lon, lat = float(position[0]), float(position[1])
    except (TypeError, ValueError, IndexError, KeyError):
        raise FieldError(f"{label} {position!r} is not a [lon, lat] position") from None
    if not (math.isfinite(lon) and math.isfinite(lat)):
        raise FieldError(f"{label} ({lon}, {lat}) is not finite")
    if abs(lon) > 180.0 or abs(lat) > 90.0:
        raise FieldError(
            f"{label} ({lon}, {lat}) is not WGS84 lon/lat: GeoJSON coordinates are degrees "
            "(RFC 7946); give projected metres in the text format"
        )
    return lon, lat


def _refuse_crossing_edges(points: np.ndarray, labels: Sequence[str]) -> None:
    """Raise if two non-adjacent boundary edges cross; the message names their end vertices.

    Only proper crossings are found here (vectorised over all edge pairs); touching and
    overlapping edges are left to shapely's validity check in `Field.from_vertices`.
    """
    n = len(points)
    start, end = points, np.roll(points, -1, axis=0)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))  # edges 0 and n-1 share vertex 0
    i, j = i[keep], j[keep]

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (a[:, 0] - o[:, 0]) * (b[:, 1] - o[:, 1]) - (a[:, 1] - o[:, 1]) * (b[:, 0] - o[:, 0])

    a, b, c, d = start[i], end[i], start[j], end[j]
    crossing = (cross(a, b, c) * cross(a, b, d) < 0.0) & (cross(c, d, a) * cross(c, d, b) < 0.0)
    hits = np.flatnonzero(crossing)
    if hits.size:
        k, m = int(i[hits[0]]), int(j[hits[0]])
        raise FieldError(
            f"self-intersection: the edge {labels[k]} -> {labels[(k + 1) % n]} crosses the edge "
            f"{labels[m]} -> {labels[(m + 1) % n]}"
        )
