"""The rig on the hitch as one rigid body: its outline, its reach, its poses along a route.

The body frame has its origin at the rear-axle centre, x forward (`paddy.geometry.frames`).
The rig outline is the tractor body and the implement, whose centre is `offset_m` behind
the rear axle; a route's x/y is the implement centre, so its rear-axle path is
`rear_axle_xy`. All lengths in metres (SPEC "The machine").
"""

from __future__ import annotations

import dataclasses

import numpy as np

from paddy.geometry.frames import point_ahead, rear_axle_from_centre
from paddy.machine import ROTARY, Implement, Machine, Tractor
from paddy.route import Route

DENSIFY_STEP_M = 0.1
"""Straight-line interpolation step between waypoints for the outline check."""


def body_points(tractor: Tractor, *implements: Implement, wings: bool = False) -> np.ndarray:
    """Corners (4 + 4 per implement, 2) of the tractor body and of every implement on the
    hitch (the rotary, and the harrow behind it when puddling; wings unfolded with `wings`)
    in the rear-axle body frame."""
    return np.vstack([
        tractor.outline(0.0, 0.0, 0.0),
        *(part.outline(-part.offset_m, 0.0, 0.0, wings=wings) for part in implements),
    ])


def rig_reach_m(tractor: Tractor, *implements: Implement) -> float:
    """Length (m) of the rig from the rear edge of its last implement to the tractor's front."""
    return max(tractor.length_m - tractor.rear_overhang_m + part.offset_m + 0.5 * part.depth_m
               for part in implements)


def rear_axle_xy(route: Route, implement: Implement) -> np.ndarray:
    """Tractor reference points (n, 2): the rear-axle centre at every waypoint."""
    return np.column_stack(rear_axle_from_centre(*route.xy.T, route.headings, implement.offset_m))


def towed_route(route: Route, machine: Machine, implement: str) -> Route:
    """A route of the rotary cultivator's centre (as the planners give it) as the route of
    `implement`'s centre on the same hitch: the same drive (rear-axle poses unchanged), every
    waypoint moved back along the body axis by the difference of the offsets (map frame)."""
    back = machine.implement(implement).offset_m - machine.implement(ROTARY).offset_m
    if back == 0.0:
        return route
    xs, ys = point_ahead(*route.xy.T, route.headings, -back)
    return Route(tuple(
        dataclasses.replace(w, x=float(x), y=float(y))
        for w, x, y in zip(route.waypoints, xs, ys, strict=True)
    ), dict(route.info))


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
