"""Path pieces and the infield headland turns, X and C type (dissertation sec. 3.2, Fig. 12).

Reference point: every path here is the **rear-axle centre** of the tractor (the point
whose radius `Tractor.min_turn_radius_m` = R bounds), as poses (x, y, heading) with heading
the body yaw (rad, ENU). Arcs have radius >= R on this path. The route's waypoints are the
implement centre, a rigid point `Implement.offset_m` behind the rear axle
(`legs_to_waypoints`): on an arc of rear-axle radius R it runs on a circle of radius
sqrt(R^2 + offset^2). On a reverse leg the tractor drives opposite to its heading.

Turns are planned in a canonical frame, then placed: the tractor leaves track i at the
origin heading +x (rear axle) and must arrive at (dx, s) heading pi, s the signed lateral
distance to the next track (left positive), dx the along-track offset of its start.

- `XTurn` (one-way pattern, adjacent tracks, 0 < |s| < 2R): forward arc R through 90 deg,
  reverse straight 2R - |s|, forward arc R through 90 deg, plus straights that absorb dx.
- `CTurn` (gathering pattern, |s| >= 2R): two forward arcs R joined by their common
  tangent (Dubins LSL/RSR). With the track ends on an oblique border the tangent runs
  parallel to the chord of the two ends, at R beyond them; in a convex field the levee
  bulges outward from that chord, so the tangent keeps the operating limit d_OL (eq. 3.3)
  wherever its ends do, and the diagnostics verify it on the whole path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from paddy.errors import PlanningError
from paddy.geometry.frames import centre_from_rear_axle, to_frame, transform, wrap_angle
from paddy.machine import Implement
from paddy.route import SegmentKind, Waypoint

ARC_STEP_M = 0.3
"""Waypoint spacing on arcs (m of rear-axle travel); the brief asks 0.2-0.5 m."""
STRAIGHT_STEP_M = 10.0
"""Longest distance between waypoints on a straight."""


@dataclass(frozen=True)
class Leg:
    """A piece of rear-axle path driven in one direction with one set of commands."""

    kind: SegmentKind
    poses: np.ndarray
    """(n, 3) rear-axle x, y (m) and heading (rad); row 0 is where the leg starts."""
    reverse: bool = False
    hitch: bool = False
    wings: bool = False
    """Harrow wings unfolded on this leg (puddling); tillage legs keep them folded."""

    @property
    def end(self) -> np.ndarray:
        return self.poses[-1]

    @property
    def length_m(self) -> float:
        return float(np.hypot(*np.diff(self.poses[:, :2], axis=0).T).sum())


def straight(pose: np.ndarray, length_m: float, *, reverse: bool = False) -> np.ndarray:
    """Poses (2, 3) of a straight of `length_m` from `pose`, backwards when `reverse`."""
    x, y, h = pose
    sign = -1.0 if reverse else 1.0
    return np.array(
        [[x, y, h], [x + sign * length_m * math.cos(h), y + sign * length_m * math.sin(h), h]]
    )


def arc(
    pose: np.ndarray, radius_m: float, angle_rad: float, *, reverse: bool = False
) -> np.ndarray:
    """Poses of a circular arc from `pose` whose heading turns by `angle_rad` (CCW > 0).

    Rear-axle radius `radius_m`; samples every <= `ARC_STEP_M` of travel. Driving forward a
    positive angle is a left turn; in reverse a positive angle has its centre on the right.
    """
    x, y, h = pose
    curvature = math.copysign(1.0, angle_rad) * (-1.0 if reverse else 1.0) / radius_m
    cx, cy = x - math.sin(h) / curvature, y + math.cos(h) / curvature
    n = max(2, math.ceil(radius_m * abs(angle_rad) / ARC_STEP_M) + 1)
    heads = h + np.linspace(0.0, angle_rad, n)
    return np.column_stack([cx + np.sin(heads) / curvature, cy - np.cos(heads) / curvature, heads])


def join(*parts: np.ndarray) -> np.ndarray:
    """Consecutive pose arrays as one, dropping each part's repeated first pose."""
    return np.vstack([parts[0], *(p[1:] for p in parts[1:])])


def mirror(poses: np.ndarray) -> np.ndarray:
    """Reflect canonical poses in the x axis (a left turn becomes a right turn)."""
    return np.column_stack([poses[:, 0], -poses[:, 1], -poses[:, 2]])


class HeadlandTurn(Protocol):
    """A headland turn between parallel tracks, planned in the canonical frame."""

    radius_m: float

    def canonical(self, dx: float, lateral: float) -> list[tuple[np.ndarray, bool]]:
        """(poses, reverse) pieces from (0, 0, 0) to (dx, lateral, pi), rear-axle frame."""
        ...

    def feasible(self, lateral: float) -> bool:
        """Whether this turn type can join tracks `lateral` apart."""
        ...

    def length_m(self, dx: float, lateral: float) -> float:
        """Rear-axle path length of `canonical(dx, lateral)`, in closed form (m)."""
        ...


@dataclass(frozen=True)
class XTurn:
    """X-type turn: arc R forward, reverse straight, arc R forward (Fig. 12 (a))."""

    radius_m: float

    def feasible(self, lateral: float) -> bool:
        return 0.0 < abs(lateral) < 2.0 * self.radius_m

    def length_m(self, dx: float, lateral: float) -> float:
        """Arcs R through 2 x 90 deg, the reverse 2R - |s| and straights |dx|."""
        return abs(dx) + math.pi * self.radius_m + 2.0 * self.radius_m - abs(lateral)

    def canonical(self, dx: float, lateral: float) -> list[tuple[np.ndarray, bool]]:
        if not self.feasible(lateral):
            raise PlanningError(
                f"an X turn joins tracks 0..{2 * self.radius_m:g} m apart (2R), not {lateral:.2f} m"
            )
        r, s = self.radius_m, abs(lateral)
        x_turn = max(0.0, dx)
        pose = np.zeros(3)
        pieces: list[tuple[np.ndarray, bool]] = []
        if x_turn > 1e-9:
            pieces.append((straight(pose, x_turn), False))
            pose = pieces[-1][0][-1]
        first = arc(pose, r, math.pi / 2)
        back = straight(first[-1], 2.0 * r - s, reverse=True)
        second = arc(back[-1], r, math.pi / 2)
        pieces += [(first, False), (back, True), (second, False)]
        if x_turn - dx > 1e-9:
            pieces.append((straight(second[-1], x_turn - dx), False))
        return pieces if lateral > 0 else [(mirror(p), rev) for p, rev in pieces]


@dataclass(frozen=True)
class CTurn:
    """C-type turn: two forward arcs of R joined by a tangent straight (Fig. 12 (b))."""

    radius_m: float

    def feasible(self, lateral: float) -> bool:
        return abs(lateral) >= 2.0 * self.radius_m - 1e-9

    def length_m(self, dx: float, lateral: float) -> float:
        """Dubins LSL: pi R round the two arcs plus the tangent."""
        r = self.radius_m
        return math.pi * r + math.hypot(dx, abs(lateral) - 2.0 * r)

    def canonical(self, dx: float, lateral: float) -> list[tuple[np.ndarray, bool]]:
        if not self.feasible(lateral):
            raise PlanningError(
                f"a C turn needs tracks at least {2 * self.radius_m:g} m apart (2R), "
                f"got {lateral:.2f} m"
            )
        r, s = self.radius_m, abs(lateral)
        # Dubins LSL: circle centres (0, r) and (dx, s - r); tangent parallel to their chord
        phi = math.atan2(s - 2.0 * r, dx)
        first = arc(np.zeros(3), r, phi)
        tangent = straight(first[-1], math.hypot(dx, s - 2.0 * r))
        second = arc(tangent[-1], r, math.pi - phi)
        pieces = [(first, False), (tangent, False), (second, False)]
        return pieces if lateral > 0 else [(mirror(p), rev) for p, rev in pieces]


def turn_legs(
    turn: HeadlandTurn, exit_pose: np.ndarray, entry_pose: np.ndarray, kind: SegmentKind
) -> list[Leg]:
    """Place a headland turn from `exit_pose` to `entry_pose` (rear axle, map frame)."""
    target = to_frame(entry_pose[None, :], exit_pose)[0]
    if abs(math.cos(target[2]) + 1.0) > 1e-6:
        raise PlanningError(
            f"headland turn between non-opposite headings ({math.degrees(target[2]):.1f} deg)"
        )
    return [
        Leg(kind, transform(p, exit_pose), reverse=rev)
        for p, rev in turn.canonical(target[0], target[1])
    ]


def legs_to_waypoints(
    legs: list[Leg],
    implement: Implement,
    *,
    work_speed_mps: float,
    turn_speed_mps: float,
    lbo_m: float,
) -> list[Waypoint]:
    """Implement-centre waypoints for consecutive legs (each leg's start pose is shared).

    Zero-length steps (an empty alignment or tail) give no waypoint.

    Waypoint i carries the commands of the segment that ends there: hitch down and work
    speed on worked legs, hitch up and turn speed elsewhere. Headings are wrapped to
    [-pi, pi).
    """
    waypoints: list[Waypoint] = []
    for n, leg in enumerate(legs):
        poses = _subdivided(leg.poses)
        moved = np.r_[n == 0, np.hypot(*np.diff(poses[:, :2], axis=0).T) > 1e-9]
        poses = poses[moved]  # a leg's first pose repeats the previous leg's last
        xs, ys = centre_from_rear_axle(*poses.T, implement.offset_m)
        heads = wrap_angle(poses[:, 2])
        speed = work_speed_mps if leg.hitch else turn_speed_mps
        waypoints += [
            Waypoint(
                x=float(x),
                y=float(y),
                heading=float(h),
                kind=leg.kind,
                speed_mps=speed,
                lbo_m=lbo_m,
                hitch=leg.hitch,
                wings=leg.wings,
                reverse=leg.reverse,
            )
            for x, y, h in zip(xs, ys, heads, strict=True)
        ]
    return waypoints


def _subdivided(poses: np.ndarray) -> np.ndarray:
    """Poses with every step longer than `STRAIGHT_STEP_M` (a straight) cut into equal pieces."""
    steps = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    parts = np.maximum(1, np.ceil(steps / STRAIGHT_STEP_M - 1e-9).astype(int))
    if np.all(parts == 1):
        return poses
    origin = np.repeat(np.arange(len(steps)), parts)
    t = (np.arange(len(origin)) - np.repeat(np.cumsum(parts) - parts, parts) + 1) / parts[origin]
    step = poses[origin + 1] - poses[origin]
    step[:, 2] = wrap_angle(step[:, 2])  # shortest turn
    inner = poses[origin] + t[:, None] * step
    return np.vstack([poses[:1], inner])
