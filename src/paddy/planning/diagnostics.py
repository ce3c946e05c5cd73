"""Route diagnostics (dissertation sec. 3.2 "two diagnostic algorithms", Fig. 7).

The dissertation checks (1) that every waypoint lies inside the boundary moved inward by
0.5 w and (2) that no three consecutive route vectors turn sharper than the tractor can
drive. We add (3): the tractor body (`Tractor.outline`) and every implement on the hitch
(`Implement.outline`, wings as the route sets them) stay inside the levee at every pose,
waypoints and densified steps.

Frames: `map` (ENU, metres). A route's x/y is the implement centre; the tractor reference
point (rear-axle centre) is `Implement.rear_axle_from_centre(x, y, heading)`, the point whose
path the planners build from arcs of radius >= R (`Tractor.min_turn_radius_m`). Check (2) is
therefore made on the rear-axle path: the implement centre, a rigid point `offset_m` behind
the rear axle, sweeps circles of radius sqrt(R^2 + offset^2) on arcs but kinks where an arc
meets a straight (its velocity turns by atan(offset / R) there), which is no steering demand.

`check_route` returns problems instead of raising, so tests and the planners share it; the
`ConvexField` half-planes are the planners' fast inner check (convex fields only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from paddy.field import Field
from paddy.route import Route, SegmentKind
from paddy.vehicle import Implement, Tractor

INSIDE_TOL_M = 1e-6
"""Rounding allowance of every inside test."""
TURN_TOL_RAD = 1e-3
"""Allowance of the sharp-turn check: chords of an arc sampled every 0.3 m with R = 4 m
fall short of its length by about 1e-4 rad of allowed turn."""
DENSIFY_STEP_M = 0.1
"""Straight-line interpolation step between waypoints for the outline check."""


@dataclass(frozen=True)
class Problem:
    """One diagnostic failure: which check, at which waypoint, by how much."""

    check: str
    """'inside_operating_limit', 'sharp_turn', 'tractor_outline', 'implement_outline',
    'continuity'."""
    index: int
    """Waypoint index (for densified samples: the waypoint ending the step)."""
    message: str


class ConvexField:
    """A convex levee as inward half-planes: signed clearance of points, vectorised.

    Clearance of a point = its smallest signed distance to the edge lines (m, positive
    inside); for a convex polygon a point is inside exactly when its clearance is >= 0.
    """

    def __init__(self, vertices: np.ndarray) -> None:
        v = np.asarray(vertices, dtype=float)
        edges = np.roll(v, -1, axis=0) - v
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        self.normals = np.column_stack([-edges[:, 1], edges[:, 0]]) / lengths[:, None]
        """Inward unit normals (n, 2) of a counter-clockwise polygon."""
        self.offsets = np.einsum("ij,ij->i", self.normals, v)
        self.vertices = v

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Signed distances (..., n_edges) of points (..., 2) to each edge line."""
        return np.asarray(points) @ self.normals.T - self.offsets

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Smallest signed distance to the levee, per point (...)."""
        return self.distances(points).min(axis=-1)


def body_points(tractor: Tractor, implement: Implement) -> np.ndarray:
    """Corners (8, 2) of the tractor body and the implement in the rear-axle body frame."""
    return np.vstack(
        [tractor.outline(0.0, 0.0, 0.0), implement.outline(-implement.offset_m, 0.0, 0.0)]
    )


def pose_clearance(field: ConvexField, poses: np.ndarray, body: np.ndarray) -> np.ndarray:
    """Clearance (N,) of the body outline for rear-axle poses (N, 3) = (x, y, heading)."""
    return point_clearance(field, poses, body).min(axis=-1)


def point_clearance(field: ConvexField, poses: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Clearance (N, P) of each body-frame point (P, 2) at each rear-axle pose (N, 3)."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    px = poses[:, :1] + c[:, None] * points[:, 0] - s[:, None] * points[:, 1]
    py = poses[:, 1:2] + s[:, None] * points[:, 0] + c[:, None] * points[:, 1]
    return field.clearance(np.stack([px, py], axis=-1))


def rear_axle_xy(route: Route, implement: Implement) -> np.ndarray:
    """Tractor reference points (n, 2): the rear-axle centre at every waypoint."""
    heads = route.headings
    return route.xy + implement.offset_m * np.column_stack([np.cos(heads), np.sin(heads)])


def turn_excess(xy: np.ndarray, radius_m: float) -> np.ndarray:
    """Direction change over three consecutive vectors minus what radius R allows (rad).

    For waypoints i..i+3 the direction of vector (i, i+1) and of vector (i+2, i+3) may differ
    by at most (path length between their midpoints) / R on a path of curvature <= 1/R. Positive
    entries flag an impossible sharp turn. A reversal (cusp) is not a turn and is skipped by
    the caller, which checks each run of one travel direction.
    """
    steps = np.diff(xy, axis=0)
    lengths = np.hypot(steps[:, 0], steps[:, 1])
    keep = lengths > 1e-9
    steps, lengths = steps[keep], lengths[keep]
    if len(steps) < 3:
        return np.zeros(0)
    angle = np.arctan2(steps[:, 1], steps[:, 0])
    change = np.abs(np.angle(np.exp(1j * (angle[3 - 1 :] - angle[: len(angle) - 2]))))
    travel = 0.5 * lengths[:-2] + lengths[1:-1] + 0.5 * lengths[2:]  # midpoint to midpoint
    return change - travel / radius_m


def densified_poses(
    route: Route, *, whole_straights: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Implement-centre poses (m, 3) every <= `DENSIFY_STEP_M` and their ending waypoints.

    With `whole_straights` a step that keeps its heading is not cut: every body point then
    moves on a straight line, which stays inside a convex levee when both its ends do.
    """
    xy, heads = route.xy, np.unwrap(route.headings)
    steps = np.hypot(*np.diff(xy, axis=0).T)
    parts = np.maximum(1, np.ceil(steps / DENSIFY_STEP_M).astype(int))
    if whole_straights:
        parts[np.abs(np.diff(heads)) < 1e-9] = 1
    origin = np.repeat(np.arange(len(steps)), parts)
    t = (np.arange(len(origin)) - np.repeat(np.cumsum(parts) - parts, parts) + 1) / parts[origin]
    pos = xy[origin] + t[:, None] * (xy[origin + 1] - xy[origin])
    head = heads[origin] + t * (heads[origin + 1] - heads[origin])
    poses = np.vstack([[[*xy[0], heads[0]]], np.column_stack([pos, head])])
    return poses, np.concatenate([[0], origin + 1])


def check_route(
    field: Field,
    route: Route,
    tractor: Tractor,
    implement: Implement,
    *,
    towed: Implement | None = None,
    max_gap_m: float = 20.0,
) -> list[Problem]:
    """All diagnostic failures of a route (empty when it passes), never raising.

    `implement` is the one whose centre the route's x/y is; `towed` a second implement on
    the hitch behind it (the paddy drive harrow behind the rotary, chapter 4), its centre
    `towed.offset_m` behind the rear axle. Checks: waypoints inside the levee moved in by
    0.5 w (w: the implement's, or where the wings are out the widest unfolded span on the
    hitch); rear-axle path no sharper than R; the outlines of the tractor and of every
    implement on the hitch (wings as set) inside the levee at every waypoint and every
    densified step; consecutive waypoints no farther apart than `max_gap_m` (continuity).
    """
    problems: list[Problem] = []
    rig = (implement,) if towed is None else (implement, towed)
    span = max(part.working_width(True) for part in rig)
    width = np.array([span if w.wings else implement.width_m for w in route.waypoints])
    xy = route.xy
    gate = entrance_zone(field, route, tractor, rig[-1])
    for half in np.unique(0.5 * width):
        limit = field.boundary.buffer(-half + INSIDE_TOL_M, join_style="mitre", mitre_limit=50.0)
        rows = np.flatnonzero(np.isclose(0.5 * width, half) & ~gate)
        bad = rows[~shapely.contains_xy(limit, xy[rows, 0], xy[rows, 1])]
        problems += [
            Problem(
                "inside_operating_limit",
                int(i),
                f"waypoint {i} ({xy[i, 0]:.3f}, {xy[i, 1]:.3f}) is closer than "
                f"{half:.3f} m (0.5 w) to the levee",
            )
            for i in bad[:5]
        ]
    axle = rear_axle_xy(route, implement)
    reverse = route.column("reverse").astype(bool)
    run_starts = np.flatnonzero(np.diff(reverse.astype(int)) != 0) + 1
    for first, last in zip(np.r_[0, run_starts - 1], np.r_[run_starts, len(route)], strict=True):
        excess = turn_excess(axle[first:last], tractor.min_turn_radius_m)
        for i in np.flatnonzero(excess > TURN_TOL_RAD)[:3]:
            problems.append(
                Problem(
                    "sharp_turn",
                    int(first + i),
                    f"rear-axle path near waypoint {first + i} turns {excess[i]:.3f} rad sharper "
                    f"than radius {tractor.min_turn_radius_m} m allows",
                )
            )
    gaps = np.flatnonzero(route.segment_lengths() > max_gap_m)
    problems += [
        Problem(
            "continuity",
            int(i),
            f"waypoint {i} is {route.segment_lengths()[i]:.1f} m "
            f"from the previous one (> {max_gap_m} m)",
        )
        for i in gaps[:3]
    ]
    poses, owner = densified_poses(route, whole_straights=field.is_convex())
    # a step is driven with the wings of the waypoint that ends it
    wings = route.column("wings").astype(bool)[owner]
    through_gate = gate[owner] | gate[np.maximum(owner - 1, 0)]
    levee = field.boundary.buffer(INSIDE_TOL_M, join_style="mitre")
    shapely.prepare(levee)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    axle_x, axle_y = poses[:, 0] + implement.offset_m * c, poses[:, 1] + implement.offset_m * s

    def placed(part: Implement) -> np.ndarray:
        behind = part.offset_m - implement.offset_m
        x, y = poses[:, 0] - behind * c, poses[:, 1] - behind * s
        return np.where(
            wings[:, None, None],
            _place(part.outline(0.0, 0.0, 0.0, wings=True), x, y, c, s),
            _place(part.outline(0.0, 0.0, 0.0), x, y, c, s),
        )

    outlines = {
        "tractor_outline": _place(tractor.outline(0.0, 0.0, 0.0), axle_x, axle_y, c, s),
        "implement_outline": np.concatenate([placed(part) for part in rig], axis=1),
    }
    for name, corners in outlines.items():
        inside = shapely.contains_xy(levee, corners[..., 0].ravel(), corners[..., 1].ravel())
        bad_pose = np.flatnonzero(~inside.reshape(corners.shape[:2]).all(axis=1) & ~through_gate)
        for p in bad_pose[:3]:
            problems.append(
                Problem(
                    name,
                    int(owner[p]),
                    f"{name.split('_')[0]} leaves the levee at waypoint "
                    f"{owner[p]} (pose {np.round(poses[p], 3).tolist()})",
                )
            )
    return problems


def entrance_zone(field: Field, route: Route, tractor: Tractor, implement: Implement) -> np.ndarray:
    """Entry/exit waypoints within one rig length of the entrance, where the tractor and
    implement drive through the gap in the levee: exempt from the levee checks (bool per
    waypoint). The rig reaches from the implement's rear edge to the tractor's front."""
    if field.entrance is None:
        return np.zeros(len(route), dtype=bool)
    near = np.hypot(*(route.xy - field.entrance.xy).T) < rig_reach_m(tractor, implement)
    return route.of_kind(SegmentKind.ENTRY, SegmentKind.EXIT) & near


def rig_reach_m(tractor: Tractor, implement: Implement) -> float:
    """Length (m) of the rig from the implement's rear edge to the tractor's front."""
    return tractor.length_m - tractor.rear_overhang_m + implement.offset_m + 0.5 * implement.depth_m


def _place(
    local: np.ndarray, x: np.ndarray, y: np.ndarray, c: np.ndarray, s: np.ndarray
) -> np.ndarray:
    px = x[:, None] + c[:, None] * local[:, 0] - s[:, None] * local[:, 1]
    py = y[:, None] + s[:, None] * local[:, 0] + c[:, None] * local[:, 1]
    return np.stack([px, py], axis=-1)


def arc_radii(xy: np.ndarray) -> np.ndarray:
    """Circumradius (m) of every three consecutive points (inf where collinear)."""
    a, b, c = xy[:-2], xy[1:-1], xy[2:]
    ab, bc, ca = (np.hypot(*(q - p).T) for p, q in ((a, b), (b, c), (c, a)))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = ab * bc * ca / (2.0 * cross)
    proper = (np.minimum(ab, bc) > 1e-9) & (cross > 1e-12 * ab * bc)
    return np.where(proper, radius, math.inf)
