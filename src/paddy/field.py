"""The field: a walled paddy (its levee as a polygon) and its single entrance.

Geometry is in the local `map` frame of a `Georeference` (ENU, metres). Constructors
normalise the boundary (counter-clockwise, no duplicate or closing vertex) and refuse
unusable input with a `FieldError` that names the problem and, where there is one, the
vertex.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from paddy.errors import FieldError
from paddy.geo import Georeference

MIN_AREA_M2 = 50.0
"""Smallest field the planner accepts; anything smaller is a unit or input mistake."""
DUPLICATE_TOL_M = 1e-3
"""Consecutive vertices closer than this are one vertex."""
ENTRANCE_TOL_M = 0.5
"""An entrance must lie within this distance of the levee."""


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
class Field:
    """A validated paddy field in the local `map` frame."""

    boundary: Polygon
    """The levee: a simple polygon, counter-clockwise, in `map` metres."""
    entrance: Entrance | None = None
    georef: Georeference | None = None
    name: str = "field"

    @classmethod
    def from_vertices(
        cls,
        vertices: Sequence[Sequence[float]] | np.ndarray,
        *,
        entrance: Sequence[float] | None = None,
        georef: Georeference | None = None,
        name: str = "field",
    ) -> Field:
        """Build a field from boundary vertices given in the georeference's local frame.

        `entrance` is a point (x, y) in the same frame; it is snapped onto the nearest edge.
        """
        points = _clean_vertices(vertices)
        _refuse_degrees(points, georef)
        polygon = Polygon(points)
        if not polygon.is_valid:
            raise FieldError(f"field boundary is not a simple polygon: {shapely.validation.explain_validity(polygon)}")
        if polygon.area < MIN_AREA_M2:
            raise FieldError(
                f"field area {polygon.area:.3g} m2 is below {MIN_AREA_M2:g} m2; "
                "are the coordinates in metres?"
            )
        polygon = shapely.geometry.polygon.orient(polygon, sign=1.0)
        field = cls(polygon, None, georef, name)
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
            raise FieldError(
                f"entrance ({x:.2f}, {y:.2f}) is {distance:.2f} m from the levee; "
                f"it must lie on the boundary (within {ENTRANCE_TOL_M} m)"
            )
        snapped = ring.interpolate(ring.project(Point(x, y)))
        verts = self.vertices
        edge_distances = [
            LineString([verts[k], verts[(k + 1) % len(verts)]]).distance(snapped)
            for k in range(len(verts))
        ]
        edge = int(np.argmin(edge_distances))
        return Field(self.boundary, Entrance(snapped.x, snapped.y, edge), self.georef, self.name)

    @property
    def vertices(self) -> np.ndarray:
        """Boundary vertices (n, 2), counter-clockwise, without the closing vertex."""
        return np.asarray(self.boundary.exterior.coords)[:-1]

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
    try:
        points = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError) as exc:
        raise FieldError(f"field vertices are not numbers: {exc}") from exc
    if points.ndim != 2 or points.shape[1] != 2:
        raise FieldError(f"field vertices must be (x, y) pairs, got an array of shape {points.shape}")
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        k = int(bad[0])
        raise FieldError(f"vertex {k} {tuple(points[k])} is not finite")
    keep = [0]
    for k in range(1, len(points)):
        if np.hypot(*(points[k] - points[keep[-1]])) > DUPLICATE_TOL_M:
            keep.append(k)
    points = points[keep]
    if len(points) > 1 and np.hypot(*(points[-1] - points[0])) <= DUPLICATE_TOL_M:
        points = points[:-1]
    if len(points) < 3:
        raise FieldError(f"a field needs at least 3 distinct vertices, got {len(points)}")
    return points


def _refuse_degrees(points: np.ndarray, georef: Georeference | None) -> None:
    """Refuse lat/lon pairs passed where metres are expected (a tiny field near 0..180)."""
    absolute = points if georef is None else georef.to_projected(points)
    span = np.ptp(absolute, axis=0)
    looks_like_degrees = (
        np.all(np.abs(absolute[:, 0]) <= 180.0) and np.all(np.abs(absolute[:, 1]) <= 180.0)
    )
    if looks_like_degrees and float(span.max()) < 1.0:
        raise FieldError(
            f"vertex 0 {tuple(absolute[0])} looks like degrees (lat/lon) but metres are expected; "
            "give the field as WGS84 GeoJSON or in projected (TM/UTM) metres"
        )
