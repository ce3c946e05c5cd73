"""Drivable entry and exit paths: Dubins words of radius R through vias of the guide
polyline (chapter 5, beyond the dissertation, whose polyline turns on the spot at its nodes).

The rear axle, `Implement.offset_m` ahead of the implement centre, drives Dubins words
(arcs of radius exactly R, straights) from the start to the goal through via poses taken
from the guide every 2 m (`drive`), leaving and reaching the ends along their yaws for one
look-ahead length, so the implement, a rigid point behind the axle on the body yaw, moves
along the required heading there. Every sample (<= 0.25 m) keeps the implement centre in
the search space and the tractor and implement outlines inside the levee, or in the
entrance gap near the entrance (`Rig`). A work end with no room to drive forward is left,
or reached, with a straight reverse along its yaw; a work start on a line close to the
levee is reached by overshooting on a wide arc (6-16 R), then reversing back onto it.

Waypoints (`route_waypoints`) are implement-centre positions with hitch up, heading the
body yaw (`reverse` on a reverse), one per 0.25 m on arcs and at the ends of each straight;
turning speed on arcs, buffer tracks and reverses, transit speed on the straights.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from shapely.geometry import LineString

from paddy.errors import PlanningError
from paddy.planning import budget
from paddy.planning.entry_exit.config import EntryExitConfig, Pose2D
from paddy.planning.entry_exit.rig import Rig
from paddy.route import SegmentKind, Waypoint

SAMPLE_STEP_M = 0.25
"""Largest spacing of the samples of a drivable path (arc waypoints, clearance checks)."""
VIA_SPACING_M = 2.0
"""Spacing of the via poses the drivable path takes from the smoothed A* polyline."""
REVERSE_STEPS_M = (2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)
"""Straight reverses tried, shortest first, where forward travel cannot leave or reach a
work end (a headland pass that ends 4.5 m short of the levee, facing it; a first pass that
starts in a corner beside the entrance)."""
SWING_RADIUS_FACTORS = (6.0, 8.0, 10.0, 16.0)
"""Radii, in units of R, of the wide arc onto the pass line of an overshoot arrival: a
final arc of radius R onto a line 1.25 m off the levee (the outermost headland pass)
swings the tractor's front corner (2.9 m ahead, 1.0 m out) about 0.8 m outward of its
final track, a wide arc of radius R' only about 2.9^2 / (2 (R' + 1)) m."""
SWING_ANGLES_RAD = tuple(math.radians(a) for a in (10.0, 15.0, 20.0, 30.0))
"""Turning angles of that wide arc."""
STRAIGHT_WAYPOINT_M = 10.0
"""Largest spacing of waypoints along a straight (the diagnostics' continuity check)."""


class Piece(NamedTuple):
    """One piece of a rear-axle path: `L` / `R` an arc to the left / right (radius R unless
    `radius_m` says otherwise), `S` a straight, `A` a look-ahead (buffer) straight, `B` a
    straight driven in reverse."""

    letter: str
    length_m: float
    radius_m: float | None = None
    """Radius of an arc (m); None: the path's R (the Dubins words)."""


def dubins_words(start: Pose2D, goal: Pose2D, radius_m: float) -> list[tuple[Piece, Piece, Piece]]:
    """The forward paths of curvature <= 1/R from `start` to `goal` (rear-axle poses), as
    the six Dubins words (Dubins 1957; formulas of Shkel and Lumelsky 2001) that exist,
    shortest first; each three pieces, lengths in metres."""
    dx, dy = goal.x - start.x, goal.y - start.y
    d = math.hypot(dx, dy) / radius_m
    line = math.atan2(dy, dx)
    a, b = (start.yaw - line) % math.tau, (goal.yaw - line) % math.tau
    sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
    cab = math.cos(a - b)
    tau = math.tau
    words: list[tuple[str, float, float, float]] = []
    # LSL and RSR: with a straight of length ~0 (both arcs on one circle) the tangent's
    # direction is undefined; the goal yaw is then reached on the first arc alone
    p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)
    if p2 >= -1e-9:  # rounding at a tangent case
        p2 = max(p2, 0.0)
        th = math.atan2(cb - ca, d + sa - sb) if p2 > 1e-9 else b
        words.append(("LSL", (th - a) % tau, math.sqrt(p2), (b - th) % tau))
    p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)
    if p2 >= -1e-9:  # rounding at a tangent case
        p2 = max(p2, 0.0)
        th = math.atan2(ca - cb, d - sa + sb) if p2 > 1e-9 else b
        words.append(("RSR", (a - th) % tau, math.sqrt(p2), (th - b) % tau))
    p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)
    if p2 >= -1e-9:  # rounding at a tangent case
        p2 = max(p2, 0.0)
        p = math.sqrt(p2)
        th = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        words.append(("LSR", (th - a) % tau, p, (th - b) % tau))
    p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)
    if p2 >= -1e-9:  # rounding at a tangent case
        p2 = max(p2, 0.0)
        p = math.sqrt(p2)
        th = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        words.append(("RSL", (a - th) % tau, p, (b - th) % tau))
    c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
    if abs(c) <= 1.0:
        p = (tau - math.acos(c)) % tau
        t = (a - math.atan2(ca - cb, d - sa + sb) + 0.5 * p) % tau
        words.append(("RLR", t, p, (a - b - t + p) % tau))
    c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    if abs(c) <= 1.0:
        p = (tau - math.acos(c)) % tau
        t = (-a - math.atan2(ca - cb, d + sa - sb) + 0.5 * p) % tau
        words.append(("LRL", t, p, (b - a - t + p) % tau))
    words.sort(key=lambda w: w[1] + w[2] + w[3])
    return [tuple(Piece(letter, radius_m * u) for letter, u in zip(word, units, strict=True))
            for word, *units in words]  # type: ignore[misc]


def sample_pieces(start: Pose2D, pieces: Sequence[Piece], radius_m: float,
                  step_m: float = SAMPLE_STEP_M) -> tuple[np.ndarray, np.ndarray]:
    """Rear-axle poses (n, 3) = (x, y, yaw) from `start` along `pieces`, at most `step_m`
    apart (arcs of radius `radius_m`, or a piece's own `radius_m`, and straights alike),
    the start first; and for each pose the index of the
    piece that ends there (-1 for the start). Body yaw follows the rear axle's direction of
    travel (reversed on `B`), so the poses are those of the kinematic model of sec. 5.2."""
    x, y, yaw = start
    poses, owner = [np.array([[x, y, yaw]])], [np.array([-1])]
    for k, (letter, length, own_radius) in enumerate(pieces):
        if length <= 1e-9:
            continue
        s = length * np.arange(1, math.ceil(length / step_m) + 1) / math.ceil(length / step_m)
        if letter in "SAB":
            sign = -1.0 if letter == "B" else 1.0
            xs, ys = x + sign * s * math.cos(yaw), y + sign * s * math.sin(yaw)
            yaws = np.full_like(s, yaw)
        else:
            turn = 1.0 if letter == "L" else -1.0
            rho = radius_m if own_radius is None else own_radius
            cx, cy = x - turn * rho * math.sin(yaw), y + turn * rho * math.cos(yaw)
            yaws = yaw + turn * s / rho
            xs, ys = cx + turn * rho * np.sin(yaws), cy - turn * rho * np.cos(yaws)
        poses.append(np.column_stack([xs, ys, yaws]))
        owner.append(np.full(len(s), k))
        x, y, yaw = float(xs[-1]), float(ys[-1]), float(yaws[-1])
    return np.vstack(poses), np.concatenate(owner)


class _End(NamedTuple):
    """How a path leaves its start or reaches its goal: pieces and the Dubins end pose."""

    pieces: tuple[Piece, ...]
    pose: Pose2D
    """Rear-axle pose where the Dubins part begins (departure) or ends (arrival)."""
    reverse_m: float


class Drive(NamedTuple):
    """A drivable rear-axle path: pieces, their samples and whether the outlines fit."""

    pieces: tuple[Piece, ...]
    poses: np.ndarray
    """Rear-axle poses (n, 3) every <= `SAMPLE_STEP_M`."""
    owner: np.ndarray
    """Index of the piece ending at each pose (-1 at the start)."""
    body_inside: bool
    """Every outline stays inside the levee or the entrance gap."""


def _advance(pose: Pose2D, distance_m: float) -> Pose2D:
    return Pose2D(pose.x + distance_m * math.cos(pose.yaw),
                  pose.y + distance_m * math.sin(pose.yaw), pose.yaw)


def _swing_start(end: Pose2D, turn: float, radius_m: float, angle_rad: float) -> Pose2D:
    """The pose from which a forward arc (left `turn` = 1, right -1) of `radius_m` and
    `angle_rad` ends at `end`."""
    cx = end.x - turn * radius_m * math.sin(end.yaw)
    cy = end.y + turn * radius_m * math.cos(end.yaw)
    yaw = end.yaw - turn * angle_rad
    return Pose2D(cx + turn * radius_m * math.sin(yaw), cy - turn * radius_m * math.cos(yaw), yaw)


def _ends(axle: Pose2D, config: EntryExitConfig, *, arrive: bool, reverse: bool) -> list[_End]:
    """Ways to leave (or reach) the rear-axle pose `axle`: along its yaw for one look-ahead
    length; where `reverse`, first a straight reverse along it of each `REVERSE_STEPS_M`
    (at the goal: overshoot by that much, then reverse onto the pose). An overshooting
    arrival may also reach its overshoot pose on a wide arc (`SWING_RADIUS_FACTORS`,
    `SWING_ANGLES_RAD`, either side) instead of the look-ahead straight, so that a goal on
    a line close to the levee is reached without the swing of a radius-R turn onto it."""
    look = config.lookahead_m
    steps = [0.0, *[b for b in REVERSE_STEPS_M if b <= config.max_reverse_m]] if reverse else [0.0]
    ends = []
    for back in steps:
        if arrive:
            ahead = _advance(axle, back)
            pieces = (Piece("A", look), *([Piece("B", back)] if back else []))
            ends.append(_End(pieces, _advance(ahead, -look), back))
            if not back:
                continue
            for factor, angle, turn in itertools.product(
                    SWING_RADIUS_FACTORS, SWING_ANGLES_RAD, (1.0, -1.0)):
                wide = factor * config.min_turn_radius_m
                arc = Piece("L" if turn > 0 else "R", wide * angle, wide)
                ends.append(_End((arc, Piece("B", back)),
                                 _swing_start(ahead, turn, wide, angle), back))
        elif back:
            ends.append(_End((Piece("B", back),), _advance(axle, -back), back))
        else:
            ends.append(_End((Piece("A", look),), _advance(axle, look), 0.0))
    return ends


def _vias(guide: np.ndarray, config: EntryExitConfig) -> list[Pose2D]:
    """Rear-axle via poses every `VIA_SPACING_M` along the smoothed A* polyline of implement
    centres, one look-ahead length clear of its ends: the implement on the polyline, yaw
    along it, the rear axle `offset_m` ahead."""
    line = LineString(guide)
    look = config.lookahead_m
    vias = []
    for s in np.arange(look, line.length - look, VIA_SPACING_M)[1:]:
        a = np.asarray(line.interpolate(s - 0.5 * config.grid_m).coords[0])
        b = np.asarray(line.interpolate(s + 0.5 * config.grid_m).coords[0])
        yaw = math.atan2(b[1] - a[1], b[0] - a[0])
        x, y = line.interpolate(s).coords[0]
        vias.append(Pose2D(*config.implement.rear_axle_from_centre(x, y, yaw), yaw))
    return vias


def drive(rig: Rig, guide: np.ndarray, start: Pose2D, goal: Pose2D, config: EntryExitConfig, *,
          reverse_at_start: bool, reverse_at_goal: bool) -> Drive:
    """Turn the smoothed A* polyline `guide` (implement centres, `start` to `goal`) into a
    path a tractor can drive.

    The rear axle, `offset_m` ahead of the implement centre, drives the path; it leaves
    the start and reaches the goal along their yaws for one look-ahead length, so the
    implement, a rigid point behind it, moves along the required heading over that length.
    In between, Dubins words (arcs of radius exactly R and straights, curvature <= 1/R)
    join the end poses through via poses taken from the guide: greedily, from each pose to
    the farthest via (or the end) that a collision-free word reaches, trying every word,
    shortest first. Collision-free: at every sample (<= 0.25 m) the implement centre lies in
    the search space and the outlines inside the levee or the entrance gap (`Rig`). Where
    forward travel cannot leave (reach) a work end, a straight reverse of
    `REVERSE_STEPS_M` is tried there; the overshoot of a goal may be reached on a wide arc
    (`_ends`). When no path keeps the outlines in, the implement
    centre alone is held in the search space and `body_inside` is False. Raises
    `PlanningError` when not even that is possible.
    """
    radius = config.min_turn_radius_m
    s_axle = Pose2D(*config.implement.rear_axle_from_centre(start.x, start.y, start.yaw),
                    start.yaw)
    g_axle = Pose2D(*config.implement.rear_axle_from_centre(goal.x, goal.y, goal.yaw), goal.yaw)
    vias = _vias(guide, config)
    for body in (True, False):
        hops: dict[tuple[Pose2D, Pose2D], tuple[Piece, ...] | None] = {}

        def hop(a: Pose2D, b: Pose2D, body: bool = body,
                hops: dict[tuple[Pose2D, Pose2D], tuple[Piece, ...] | None] = hops,
                ) -> tuple[Piece, ...] | None:
            if (a, b) not in hops:
                hops[(a, b)] = _free_word(rig, a, b, radius, body=body)
            return hops[(a, b)]

        departures = [e for e in _ends(s_axle, config, arrive=False, reverse=reverse_at_start)
                      if rig.free(sample_pieces(s_axle, e.pieces, radius)[0], body=body)]
        arrivals = [e for e in _ends(g_axle, config, arrive=True, reverse=reverse_at_goal)
                    if rig.free(sample_pieces(e.pose, e.pieces, radius)[0], body=body)]
        pairs = sorted(itertools.product(departures, arrivals),
                       key=lambda pair: pair[0].reverse_m + pair[1].reverse_m)
        for leave, reach in pairs:
            chain = _chain([leave.pose, *vias, reach.pose], hop)
            if chain is not None:
                pieces = (*leave.pieces, *chain, *reach.pieces)
                poses, owner = sample_pieces(s_axle, pieces, radius)
                return Drive(pieces, poses, owner, body)
    raise PlanningError(
        f"no drivable path from ({start.x:.2f}, {start.y:.2f}) to ({goal.x:.2f}, {goal.y:.2f}) "
        f"with arcs of R = {radius:g} m keeps the implement centre in the search space "
        f"(reversing up to {config.max_reverse_m:g} m at a work end)"
    )


def _chain(nodes: list[Pose2D],
           hop: Callable[[Pose2D, Pose2D], tuple[Piece, ...] | None]) -> list[Piece] | None:
    """Greedy: from each node to the farthest later node a free word reaches."""
    pieces: list[Piece] = []
    i = 0
    while i < len(nodes) - 1:
        for j in range(len(nodes) - 1, i, -1):
            budget.check()
            word = hop(nodes[i], nodes[j])
            if word is not None:
                pieces += word
                i = j
                break
        else:
            return None
    return pieces


def _free_word(rig: Rig, a: Pose2D, b: Pose2D, radius: float, *,
               body: bool) -> tuple[Piece, ...] | None:
    """The shortest Dubins word a -> b whose samples are all free, or None."""
    for word in dubins_words(a, b, radius):
        poses, _ = sample_pieces(a, word, radius)
        end = poses[-1]
        if math.hypot(end[0] - b.x, end[1] - b.y) > 1e-6 or abs(
                math.remainder(end[2] - b.yaw, math.tau)) > 1e-6:
            continue  # a word that does not close (rounding at a degenerate case)
        if rig.free(poses, body=body):
            return word
    return None


def route_waypoints(path: Drive, config: EntryExitConfig, kind: SegmentKind) -> list[Waypoint]:
    """Route waypoints of a drivable path: the implement centre at every arc sample and at
    the ends of each straight (and every `STRAIGHT_WAYPOINT_M` along it), body yaw, reverse
    on `B`; turning speed on arcs, buffer tracks and reverses, transit speed on the Dubins
    straights."""
    owner = path.owner
    letters = np.array([p.letter for p in path.pieces])[np.maximum(owner, 0)]
    n = len(owner)
    nxt = np.append(owner[1:], -2)
    run_starts = np.r_[0, np.flatnonzero(np.diff(owner) != 0) + 1]
    in_run = np.arange(n) - run_starts[np.searchsorted(run_starts, np.arange(n), "right") - 1]
    every = round(STRAIGHT_WAYPOINT_M / SAMPLE_STEP_M)
    keep = ((np.arange(n) == 0) | np.isin(letters, ["L", "R"]) | (nxt != owner)
            | (in_run % every == every - 1))
    keep[-1] = True
    offset = config.implement.offset_m
    waypoints = []
    for (x, y, yaw), letter in zip(path.poses[keep], letters[keep], strict=True):
        waypoints.append(Waypoint(
            x=float(x - offset * math.cos(yaw)), y=float(y - offset * math.sin(yaw)),
            heading=float(math.remainder(yaw, math.tau)), kind=kind,
            speed_mps=config.speed_mps if letter == "S" else config.turn_speed_mps,
            lbo_m=config.lbo_m, hitch=False, reverse=bool(letter == "B"),
        ))
    waypoints[0] = dataclasses.replace(waypoints[0], reverse=False)
    return waypoints
