"""Check of the entry and exit parts of a route for what a tractor can drive (chapter 5)."""

from __future__ import annotations

import math

import numpy as np
import shapely

from paddy.field import Field
from paddy.geometry.arcs import arc_radii
from paddy.geometry.frames import rear_axle_from_centre, wrap_angle
from paddy.planning.entry_exit.config import EntryExitConfig
from paddy.planning.entry_exit.rig import Rig
from paddy.planning.entry_exit.space import search_space
from paddy.rig import densified_poses
from paddy.route import Route, SegmentKind

MAX_HEADING_STEP_RAD = math.radians(5.0)
"""Largest body-yaw change `check_entry_exit` accepts between consecutive waypoints."""
RADIUS_TOL_M = 1e-3
"""Allowance of `check_entry_exit` on the rear-axle arc radius."""


def check_entry_exit(field: Field, route: Route, config: EntryExitConfig) -> list[str]:
    """Problems of the ENTRY and EXIT parts of `route` (empty when they pass), never raising.

    Each part (the exit with the coverage waypoint it leaves from) is checked for what a
    tractor can drive: the body yaw changes by at most `MAX_HEADING_STEP_RAD` between
    consecutive waypoints; the rear axle (`offset_m` ahead of each implement centre along
    the body yaw) moves along the yaw, forward or, on reverse segments, backward (within
    1 deg); every circle through three consecutive rear-axle points of one travel
    direction has a radius >= R - `RADIUS_TOL_M`; every implement centre lies in the search
    space; the tractor and implement outlines stay inside the levee or the entrance gap
    (`Rig`) at every waypoint and every densified step.
    """
    rig = Rig(field, search_space(field, config), config)
    offset = config.implement.offset_m
    kinds = [w.kind for w in route]
    problems: list[str] = []
    for kind in (SegmentKind.ENTRY, SegmentKind.EXIT):
        rows = [i for i, k in enumerate(kinds) if k is kind]
        if not rows:
            continue
        first = rows[0] - 1 if kind is SegmentKind.EXIT and rows[0] > 0 else rows[0]
        part = Route(route.waypoints[first:rows[-1] + 1])
        name = f"{kind.value} (waypoints {first}-{rows[-1]})"
        heads = np.unwrap(part.headings)
        jumps = np.flatnonzero(np.abs(np.diff(heads)) > MAX_HEADING_STEP_RAD)
        problems += [f"{name}: body yaw jumps {math.degrees(abs(heads[i + 1] - heads[i])):.1f} "
                     f"deg at waypoint {first + i + 1}" for i in jumps[:3]]
        axle = np.column_stack(rear_axle_from_centre(*part.xy.T, heads, offset))
        steps = np.diff(axle, axis=0)
        backward = part.column("reverse")[1:].astype(bool)
        moving = np.hypot(*steps.T) > 1e-6
        motion = np.arctan2(steps[:, 1], steps[:, 0]) - np.where(backward, math.pi, 0.0)
        slip = np.abs(wrap_angle(motion - 0.5 * (heads[1:] + heads[:-1])))
        problems += [f"{name}: rear axle moves {math.degrees(slip[i]):.1f} deg off the body yaw "
                     f"into waypoint {first + i + 1}"
                     for i in np.flatnonzero(moving & (slip > math.radians(1.0)))[:3]]
        cusps = np.flatnonzero(np.diff(backward.astype(int)) != 0) + 1
        for a, b in zip(np.r_[0, cusps], np.r_[cusps, len(backward)], strict=True):
            radii = arc_radii(axle[a:b + 1]) if b - a >= 2 else np.zeros(0)
            tight = np.flatnonzero(radii < config.min_turn_radius_m - RADIUS_TOL_M)
            problems += [f"{name}: rear-axle arc of radius {radii[i]:.3f} m < R = "
                         f"{config.min_turn_radius_m:g} m at waypoint {first + a + i + 1}"
                         for i in tight[:3]]
        xy = part.xy
        outside = np.flatnonzero(~shapely.contains_xy(rig.space, xy[:, 0], xy[:, 1]))
        problems += [f"{name}: implement centre of waypoint {first + i} ({xy[i, 0]:.3f}, "
                     f"{xy[i, 1]:.3f}) lies outside the search space" for i in outside[:3]]
        poses, owner = densified_poses(part)
        poses[:, :2] = np.column_stack(rear_axle_from_centre(*poses.T, offset))
        crossing = np.flatnonzero(rig.outline_outside(poses))
        problems += [f"{name}: tractor or implement outline crosses the levee (outside the "
                     f"entrance gap) before waypoint {first + owner[p]} at rear-axle pose "
                     f"{np.round(poses[p], 2).tolist()}" for p in crossing[:3]]
    return problems
