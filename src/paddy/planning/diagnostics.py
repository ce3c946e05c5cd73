"""Route diagnostics (dissertation sec. 3.2 "two diagnostic algorithms", Fig. 7).

The dissertation checks (1) that every waypoint lies inside the boundary moved inward by
0.5 w and (2) that no three consecutive route vectors turn sharper than the tractor can
drive. We add (3): the tractor body (`Tractor.outline`) and every implement on the hitch
(`Implement.outline`, wings as the route sets them) stay inside the levee at every pose,
waypoints and densified steps.

Frames: `map` (ENU, metres). A route's x/y is the implement centre; the tractor reference
point (rear-axle centre) is `paddy.rig.rear_axle_xy` of it, the point whose
path the planners build from arcs of radius >= R (`Tractor.min_turn_radius_m`). Check (2) is
therefore made on the rear-axle path: the implement centre, a rigid point `offset_m` behind
the rear axle, sweeps circles of radius sqrt(R^2 + offset^2) on arcs but kinks where an arc
meets a straight (its velocity turns by atan(offset / R) there), which is no steering demand.

`check_route` returns problems instead of raising, so tests and the planners share it. The
geometry it measures with is `paddy.geometry` (placement, arc radii) and `paddy.rig` (outline,
reach, densified poses).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from paddy.field import Field
from paddy.geometry.arcs import turn_excess
from paddy.geometry.frames import place, point_ahead, rear_axle_from_centre
from paddy.machine import Implement, Tractor
from paddy.rig import densified_poses, rear_axle_xy, rig_reach_m
from paddy.route import Route, SegmentKind

INSIDE_TOL_M = 1e-6
"""Rounding allowance of every inside test."""
TURN_TOL_RAD = 1e-3
"""Allowance of the sharp-turn check: chords of an arc sampled every 0.3 m with R = 4 m
fall short of its length by about 1e-4 rad of allowed turn."""


@dataclass(frozen=True)
class Problem:
    """One diagnostic failure: which check, at which waypoint, by how much."""

    check: str
    """'inside_operating_limit', 'sharp_turn', 'tractor_outline', 'implement_outline',
    'continuity'."""
    index: int
    """Waypoint index (for densified samples: the waypoint ending the step)."""
    message: str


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
    gate = entrance_zone(field, route, tractor, *rig)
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
    axle_poses = np.column_stack(
        [*rear_axle_from_centre(*poses.T, implement.offset_m), poses[:, 2]]
    )

    def placed(part: Implement) -> np.ndarray:
        """`part`'s outline (wings as set) at each pose, its centre on the same body axis."""
        behind = part.offset_m - implement.offset_m
        centres = np.column_stack([*point_ahead(*poses.T, -behind), poses[:, 2]])
        return np.where(
            wings[:, None, None],
            place(part.outline(0.0, 0.0, 0.0, wings=True), centres),
            place(part.outline(0.0, 0.0, 0.0), centres),
        )

    outlines = {
        "tractor_outline": place(tractor.outline(0.0, 0.0, 0.0), axle_poses),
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


def entrance_zone(
    field: Field, route: Route, tractor: Tractor, *implements: Implement
) -> np.ndarray:
    """Entry/exit waypoints within one rig length of the entrance, where the tractor and
    its implements drive through the gap in the levee: exempt from the levee checks (bool
    per waypoint). The rig reaches from the last implement's rear edge to the tractor's
    front (`rig_reach_m`)."""
    if field.entrance is None:
        return np.zeros(len(route), dtype=bool)
    near = np.hypot(*(route.xy - field.entrance.xy).T) < rig_reach_m(tractor, *implements)
    return route.of_kind(SegmentKind.ENTRY, SegmentKind.EXIT) & near
