"""Search space of the entry-exit planner (chapter 5, Figure 50) and the entrance it opens on.

The levee moved in by half the implement width on every edge except the entrance edge
(kept, so that the path can reach the entrance); with `keep_entrance_edge=False` (beyond
the dissertation) the entrance edge is moved in too and only a gate one implement wide
joins the levee at the entrance. ENU `map` frame.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon

from paddy.errors import FieldError, PlanningError
from paddy.field import ENTRANCE_TOL_M, Entrance, Field
from paddy.planning.entry_exit.config import EntryExitConfig, Pose2D


def search_space(field: Field, config: EntryExitConfig) -> Polygon | MultiPolygon:
    """The levee moved in by 0.5 w on every edge but the entrance edge (Figure 50).

    With `keep_entrance_edge=False` the entrance edge is moved in too, and only a gate one
    implement wide and 0.5 w + r deep at the entrance joins the levee to the rest.
    """
    entrance = entrance_of(field)
    verts = field.vertices
    half = 0.5 * config.implement_width_m
    bands = [
        LineString([verts[k], verts[(k + 1) % len(verts)]]).buffer(half, quad_segs=64)
        for k in range(len(verts))
    ]
    others = shapely.union_all([b for k, b in enumerate(bands) if k != entrance.edge])
    if config.keep_entrance_edge:
        space = field.boundary.difference(others)
    else:
        inward, _ = entrance_poses(field)
        gate = strip(inward.xy, inward.xy + (half + config.grid_m) * inward.direction, half)
        space = shapely.union_all([
            field.boundary.difference(shapely.union_all([others, bands[entrance.edge]])),
            gate.intersection(field.boundary).difference(others),
        ])
    if space.is_empty:
        raise PlanningError(
            f"field '{field.name}' has no search space: moving its levee in by 0.5 w = "
            f"{half:.2f} m leaves nothing"
        )
    return space


def entrance_poses(field: Field) -> tuple[Pose2D, Pose2D]:
    """(entry start, exit goal) at the entrance: facing into the field and out of it,
    perpendicular to the entrance edge."""
    entrance = entrance_of(field)
    edge = field.edge_vectors()[entrance.edge]
    inward = math.atan2(edge[0], -edge[1])  # left normal (-ey, ex) of a CCW edge
    outward = math.atan2(-edge[0], edge[1])
    return Pose2D(entrance.x, entrance.y, inward), Pose2D(entrance.x, entrance.y, outward)


def entrance_of(field: Field) -> Entrance:
    """The field's entrance, refused when missing or off its edge of the levee."""
    entrance = field.entrance
    if entrance is None:
        raise FieldError(
            f"field '{field.name}' has no entrance; the entry-exit planner needs one "
            "(Field.with_entrance)"
        )
    verts = field.vertices
    if not 0 <= entrance.edge < len(verts):
        raise FieldError(f"entrance edge {entrance.edge} does not exist: the field has "
                         f"{len(verts)} edges")
    edge = LineString([verts[entrance.edge], verts[(entrance.edge + 1) % len(verts)]])
    off = edge.distance(Point(entrance.x, entrance.y))
    if off > ENTRANCE_TOL_M:
        raise FieldError(
            f"entrance ({entrance.x:.2f}, {entrance.y:.2f}) is {off:.2f} m from edge "
            f"{entrance.edge} of the levee; it must lie on it (within {ENTRANCE_TOL_M} m)"
        )
    return entrance


def strip(a: np.ndarray, b: np.ndarray, half: float) -> Polygon:
    """The rectangle reaching `half` (m) either side of the segment a -> b."""
    d = (b - a) / np.hypot(*(b - a))
    n = np.array([-d[1], d[0]]) * half
    return Polygon([a + n, b + n, b - n, a - n])
