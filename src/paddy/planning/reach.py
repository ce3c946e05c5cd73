"""What any route could till: the union of every legal implement swath in a field.

A coverage figure means little without its ceiling. Near the levee no route tills
everything: the implement centre must stay 0.5 w inside the boundary (diagnostic 1 of
sec. 3.2), the tractor and implement outlines must keep a margin from the levee at every
pose, and in a corner both bind. `reachable_swath` is the union, over every heading, of the
swath (the implement's working line, w wide across the heading, as `paddy.coverage`
sweeps it) of every pose allowed there; `coverage_bound_pct` is its share of the field.
No manoeuvre is asked for, so the bound holds for any planner; it is what the planners'
ideal-following coverage is measured against (`paddy bench planner`).

At heading h the allowed implement centres c form a convex polygon with the field's edge
normals n_e: for every edge e, n_e . c >= d_e + max(0.5 w, margin - min_b n_e . v_b(h)), with
v_b(h) the outline point b (tractor and implement corners) relative to the implement centre,
rotated to h. The swaths of all of them are that polygon swept along the working line: the
convex hull of its vertices moved +-0.5 w across h. Headings are sampled every
`HEADING_STEP_DEG`: between samples the true union is larger by at most 0.5 w times half a
step (5 mm at 0.5 deg), below the 5 cm coverage raster. Frames: `map` (ENU, m). Convex
fields only, as the planners.
"""

from __future__ import annotations

import itertools

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from paddy.field import Field
from paddy.geometry.clearance import ConvexField
from paddy.machine import Implement, Tractor
from paddy.rig import body_points

HEADING_STEP_DEG = 0.5
"""Heading sampling of `reachable_swath`."""
PAIRWISE_MAX_EDGES = 24
"""Above this many edges `coverage_bound_pct` goes through `reachable_area_m2`: the pairwise
allowed-centre polygons of `reachable_swath` test every pair of edge lines, (E^2 / 2) x 720
headings of them (a 400-vertex circle: 920 MB and minutes)."""


def reachable_swath(
    field: Field,
    tractor: Tractor,
    implement: Implement,
    *,
    margin_m: float,
    heading_step_deg: float = HEADING_STEP_DEG,
) -> BaseGeometry:
    """Union of the swaths of every allowed implement pose in `field` (module docstring).

    `margin_m`: the distance the tractor and implement outlines keep from the levee. The
    allowed-centre polygons are found by testing every pair of edge lines.
    """
    cf, across, lines = _allowed_centres(field, tractor, implement, margin_m, heading_step_deg)
    corners = _corners(cf.normals, lines)  # (H, P, 2), NaN where infeasible
    half = 0.5 * implement.width_m * across
    swaths = []
    for h in range(len(lines)):
        c = corners[h][~np.isnan(corners[h, :, 0])]
        if len(c):
            swaths.append(shapely.MultiPoint(np.vstack([c + half[h], c - half[h]])).convex_hull)
    return shapely.union_all(swaths).intersection(field.boundary)


def reachable_area_m2(
    field: Field, tractor: Tractor, implement: Implement, *, margin_m: float,
    heading_step_deg: float = HEADING_STEP_DEG,
) -> float | None:
    """Area (m2) of `reachable_swath`, in O(E log E) per heading.

    The same allowed-centre polygons {c : n_e . c >= lines[h, e]} as `reachable_swath`,
    found by duality instead of testing every pair of edge lines: about a point p strictly
    inside the polygon (slack s_e = n_e . p - lines[h, e] > 0) the constraints read
    a_e . (c - p) <= 1 with a_e = -n_e / s_e, and the polygon's vertices are where two
    constraints that are neighbours on the convex hull of the a_e hold together. p is the
    field's centroid; None when it is not strictly inside every heading's polygon.
    """
    cf, across, lines = _allowed_centres(field, tractor, implement, margin_m, heading_step_deg)
    centre = np.asarray(field.boundary.centroid.coords[0])
    slack = cf.normals @ centre - lines  # (H, E): n_e . p - lines > 0 when p is inside
    if not (slack > 1e-9).all():
        return None
    dual = -cf.normals[None, :, :] / slack[:, :, None]  # (H, E, 2)
    half = 0.5 * implement.width_m * across
    swaths = []
    for h in range(len(lines)):
        hull = np.asarray(shapely.MultiPoint(dual[h]).convex_hull.exterior.coords)
        a, b = hull[:-1], hull[1:]
        det = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        # a . q = 1 and b . q = 1
        q = np.column_stack([b[:, 1] - a[:, 1], a[:, 0] - b[:, 0]]) / det[:, None]
        corners = centre + q
        swaths.append(shapely.MultiPoint(np.vstack([corners + half[h], corners - half[h]]))
                      .convex_hull)
    return float(shapely.union_all(swaths).intersection(field.boundary).area)


def coverage_bound_pct(
    field: Field, tractor: Tractor, implement: Implement, *, margin_m: float
) -> float:
    """Largest ideal-following coverage (% of the field area) any route can reach: the area
    of `reachable_swath`, through `reachable_area_m2` above `PAIRWISE_MAX_EDGES` edges."""
    area = None
    if len(field.vertices) > PAIRWISE_MAX_EDGES:
        area = reachable_area_m2(field, tractor, implement, margin_m=margin_m)
    if area is None:
        area = reachable_swath(field, tractor, implement, margin_m=margin_m).area
    return 100.0 * area / field.area_m2


def _allowed_centres(
    field: Field, tractor: Tractor, implement: Implement, margin_m: float,
    heading_step_deg: float,
) -> tuple[ConvexField, np.ndarray, np.ndarray]:
    """The field's half-planes, the across-heading unit vectors (H, 2) and the lines (H, E)
    of the allowed-centre polygons {c : n_e . c >= lines[h, e]} at every sampled heading."""
    cf = field.half_planes
    headings = np.radians(np.arange(0.0, 360.0, heading_step_deg))
    u = np.column_stack([np.cos(headings), np.sin(headings)])  # (H, 2)
    across = np.column_stack([-u[:, 1], u[:, 0]])
    # outline corners relative to the implement centre, body frame, rotated to each heading
    rel = body_points(tractor, implement) + np.array([implement.offset_m, 0.0])  # (B, 2)
    v = rel[None, :, :1] * u[:, None, :] + rel[None, :, 1:] * across[:, None, :]  # (H, B, 2)
    reach = np.einsum("hbk,ek->hbe", v, cf.normals).min(axis=1)  # (H, E)
    inset = np.maximum(0.5 * implement.width_m, margin_m - reach)  # (H, E)
    return cf, across, cf.offsets[None, :] + inset


def _corners(normals: np.ndarray, lines: np.ndarray) -> np.ndarray:
    """Vertices (H, P, 2) of the polygons {c : normals @ c >= lines[h]}: every pair of edge
    lines meeting inside all the others (NaN elsewhere)."""
    pairs = list(itertools.combinations(range(len(normals)), 2))
    points = np.full((lines.shape[0], len(pairs), 2), np.nan)
    for k, (i, j) in enumerate(pairs):
        a = normals[[i, j]]
        if abs(np.linalg.det(a)) < 1e-12:
            continue
        points[:, k] = np.linalg.solve(a, lines[:, [i, j]].T).T
    inside = (np.einsum("hpk,ek->hpe", points, normals) >= lines[:, None, :] - 1e-9).all(axis=2)
    points[~inside] = np.nan
    return points

