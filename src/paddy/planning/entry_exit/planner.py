"""The entry-exit planner (chapter 5, Figure 49): the stages composed into a path, and the
entry and exit paths joined to a coverage route.

Search space and grid (`space`, `grid`), U obstacles (`u_obstacles`), A* and smoothing
(`grid`, `smoothing`) give the guide polyline; `drivable` turns it into a path a tractor
can drive.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Point, Polygon

from paddy.errors import ConfigError, PlanningError
from paddy.field import Field
from paddy.planning import budget
from paddy.planning.entry_exit.config import EntryExitConfig, Pose2D
from paddy.planning.entry_exit.drivable import Drive, drive, route_waypoints
from paddy.planning.entry_exit.grid import SearchGrid, astar, build_grid, snap
from paddy.planning.entry_exit.rig import Rig
from paddy.planning.entry_exit.smoothing import cns, lops
from paddy.planning.entry_exit.space import entrance_poses, search_space
from paddy.planning.entry_exit.u_obstacles import (
    TooNarrowError,
    between_corridors,
    check_u_fits,
    u_obstacle,
)
from paddy.route import Route, SegmentKind


@dataclass(frozen=True)
class EntryExitResult:
    """A planned entry or exit path and what it cost; every figure is measured on the final
    drivable path (`Drive`), not taken from its construction."""

    route: Route
    wp_astar: int
    """Nodes of the raw A* path."""
    wp_lops: int
    """Waypoints after LOPS (exact start/goal and buffer-track points included)."""
    wp_cns: int
    """Waypoints after CNS: the guide polyline of the drivable path."""
    length_m: float
    """Length of the implement-centre polyline of the route."""
    ms: float
    """Compute time of the whole plan (grid, obstacles, A*, smoothing, drivable path), ms."""
    drive_ms: float
    """Of `ms`, the time spent turning the guide polyline into the drivable path."""
    min_clearance_m: float
    """Smallest signed distance of the tractor and implement outlines to the levee, outside
    the entrance zone (`Rig`); negative where an outline crosses it."""
    arrival_heading_error_rad: float
    """Angle between the implement's motion over the last look-ahead length (or the final
    reverse, if shorter) and the required arrival direction."""
    departure_heading_error_rad: float
    """The same over the first look-ahead length (or the first reverse)."""
    max_turn_rad: float
    """Largest body-yaw change between consecutive waypoints."""
    min_radius_m: float
    """Smallest arc radius of the rear-axle path (inf for a straight path)."""
    reverse_m: float
    """Length driven in reverse at a work end."""
    inside: bool
    """Every sample of the implement centre lies in the search space."""
    body_inside: bool
    """Every outline stays inside the levee or the entrance gap."""
    expanded: int
    """Cells A* expanded."""
    u_at_start: bool
    """A U obstacle was placed at the start."""
    u_at_goal: bool
    """A U obstacle was placed at the goal."""
    grid: SearchGrid = field(repr=False)
    guide: np.ndarray = field(repr=False)
    """The smoothed A* polyline (n, 2) of implement centres, start to goal (after CNS)."""
    drive: Drive = field(repr=False)

    def stats(self) -> dict[str, float | int | bool | None]:
        """The figures as a JSON-ready dict (degrees at this I/O edge; no radius: None)."""
        return {
            "wp_astar": self.wp_astar, "wp_lops": self.wp_lops, "wp_cns": self.wp_cns,
            "wp_final": len(self.route), "length_m": round(self.length_m, 3),
            "ms": round(self.ms, 1), "drive_ms": round(self.drive_ms, 1),
            "min_clearance_m": round(self.min_clearance_m, 3),
            "arrival_heading_err_deg": round(math.degrees(self.arrival_heading_error_rad), 3),
            "departure_heading_err_deg": round(math.degrees(self.departure_heading_error_rad), 3),
            "max_turn_deg": round(math.degrees(self.max_turn_rad), 3),
            "min_radius_m": round(self.min_radius_m, 3) if math.isfinite(self.min_radius_m)
            else None,
            "reverse_m": round(self.reverse_m, 3), "inside": self.inside,
            "body_inside": self.body_inside, "expanded": self.expanded,
            "u_at_start": self.u_at_start, "u_at_goal": self.u_at_goal,
        }


def plan_path(
    field: Field, start: Pose2D, goal: Pose2D, config: EntryExitConfig, *, kind: SegmentKind,
    u_at_start: bool = True, u_at_goal: bool = True, reverse_at_start: bool = False,
    reverse_at_goal: bool = False,
) -> EntryExitResult:
    """Plan from `start` (departing along its yaw) to `goal` (arriving along its yaw); poses
    of the implement centre, yaw the body yaw.

    With `config.u_obstacles`, a U obstacle is placed at the start and at the goal, unless
    `u_at_start` / `u_at_goal` leave that end without one. A* and LOPS/CNS give the guide
    polyline; `drive` turns it into the drivable path (arcs of radius R for the rear axle),
    reversing at the start / goal where `reverse_at_start` / `reverse_at_goal` allow and
    forward travel has no room. Raises `FieldError` without an entrance (it defines the
    search space), `TooNarrowError` when the U obstacles do not fit, and `PlanningError`
    when a pose lies outside the search space, the goal cannot be reached or no drivable
    path keeps the implement centre in the search space.
    """
    if kind not in (SegmentKind.ENTRY, SegmentKind.EXIT):
        raise ConfigError(f"entry-exit kind must be ENTRY or EXIT, got {kind!r}")
    began = time.perf_counter()
    start, goal = Pose2D(*map(float, start)), Pose2D(*map(float, goal))
    space = search_space(field, config)
    for name, pose in (("start", start), ("goal", goal)):
        if space.distance(Point(pose.x, pose.y)) > 1e-6:
            raise PlanningError(
                f"{name} ({pose.x:.2f}, {pose.y:.2f}) lies outside the search space (the levee "
                f"moved in by 0.5 w = {0.5 * config.implement_width_m:.2f} m, except at the "
                "entrance)"
            )
    start_u = u_obstacle(start, arrive=False, config=config) if (
        config.u_obstacles and u_at_start) else None
    goal_u = u_obstacle(goal, arrive=True, config=config) if (
        config.u_obstacles and u_at_goal) else None
    check_u_fits(space, (start, start_u), (goal, goal_u), config)
    placed = [u for u in (start_u, goal_u) if u is not None]
    budget.progress("A* search", 0.0)
    grid = build_grid(field, space, [u.obstacle for u in placed], config)
    s_cell, g_cell = snap(grid, start, "start"), snap(grid, goal, "goal")
    # A* floods every cell with f below the optimum, so start it at the end whose U forces
    # the detour: paid first, it no longer leaves a plateau of equal f to sweep
    backward = goal_u is not None and start_u is None
    found = astar(grid.blocked, g_cell, s_cell) if backward else astar(grid.blocked, s_cell, g_cell)
    if found is not None and backward:
        found = found._replace(cells=found.cells[::-1])
    if found is None:
        raise _unreachable(field, space, start, goal, config, s_cell, g_cell, bool(placed))
    # smooth from mouth to mouth (or the snapped cell at an end without U), then write the
    # exact poses and buffer tracks at the ends
    nodes = between_corridors(grid.centres(found.cells), start_u, goal_u)
    head = [start_u.mouth] if start_u is not None else []
    tail = [goal_u.mouth] if goal_u is not None else []
    core = np.vstack([*head, nodes, *tail])
    smooth_lops = lops(core, grid)
    smooth = cns(smooth_lops)
    inner = smooth[(start_u is None):len(smooth) - (goal_u is None)]
    points = np.vstack([start.xy, inner, goal.xy])
    wp_lops = len(smooth_lops) + (start_u is not None) + (goal_u is not None)
    budget.progress("drivable path", 0.5)
    driving = time.perf_counter()
    rig = Rig(field, space, config)
    path = drive(rig, points, start, goal, config, reverse_at_start=reverse_at_start,
                 reverse_at_goal=reverse_at_goal)
    drive_ms = 1e3 * (time.perf_counter() - driving)
    route = Route(tuple(route_waypoints(path, config, kind)),
                  {"planner": "entry_exit", "kind": kind.value})
    implement = rig.implement_xy(path.poses)
    arcs = [p for p in path.pieces if p.letter in "LR" and p.length_m > 1e-9]
    steps = np.abs(np.diff(np.unwrap(route.headings)))
    return EntryExitResult(
        route=route, wp_astar=len(found.cells), wp_lops=wp_lops, wp_cns=len(points),
        length_m=float(route.segment_lengths().sum()),
        ms=1e3 * (time.perf_counter() - began), drive_ms=drive_ms,
        min_clearance_m=rig.clearance(path.poses),
        arrival_heading_error_rad=_heading_error(path, implement, goal.yaw, config.lookahead_m,
                                                 arrival=True),
        departure_heading_error_rad=_heading_error(path, implement, start.yaw,
                                                   config.lookahead_m, arrival=False),
        max_turn_rad=float(steps.max(initial=0.0)),
        min_radius_m=min((config.min_turn_radius_m if p.radius_m is None else p.radius_m
                          for p in arcs), default=math.inf),
        reverse_m=sum((p.length_m for p in path.pieces if p.letter == "B"), 0.0),
        inside=bool(shapely.contains_xy(rig.space, implement[:, 0], implement[:, 1]).all()),
        body_inside=not rig.outline_outside(path.poses).any(), expanded=found.expanded,
        u_at_start=start_u is not None, u_at_goal=goal_u is not None, grid=grid, guide=points,
        drive=path,
    )


def entry_path(
    field: Field, work_start: Pose2D, config: EntryExitConfig, *,
    u_at_entrance: bool = True, u_at_work: bool = True,
) -> EntryExitResult:
    """Entrance (facing into the field) -> `work_start`, arriving along its yaw (or, where
    there is no room to arrive forward, overshooting and reversing onto it)."""
    inward, _ = entrance_poses(field)
    return plan_path(field, inward, work_start, config, kind=SegmentKind.ENTRY,
                     u_at_start=u_at_entrance, u_at_goal=u_at_work, reverse_at_goal=True)


def exit_path(
    field: Field, work_end: Pose2D, config: EntryExitConfig, *,
    u_at_entrance: bool = True, u_at_work: bool = True,
) -> EntryExitResult:
    """`work_end` (departing along its yaw, or first reversing along it where the levee is
    too close ahead) -> entrance, arriving perpendicular out of it."""
    _, outward = entrance_poses(field)
    return plan_path(field, work_end, outward, config, kind=SegmentKind.EXIT,
                     u_at_start=u_at_work, u_at_goal=u_at_entrance, reverse_at_start=True)


def complete_route(
    field: Field, coverage: Route, config: EntryExitConfig, *, without_u_if_too_narrow: bool = False
) -> Route:
    """Entrance -> entry path -> `coverage` -> exit path -> entrance, as one route.

    The entry arrives at the coverage route's first waypoint along its heading, the exit
    leaves its last waypoint along its heading (or reverses out of it first); the joint
    waypoints are shared (`Route.then`), so the entry's last waypoint replaces the coverage
    route's first (both stay when the entry arrives in reverse: the cusp). Both paths are
    drivable (`drive`); `info["entry"]["body_inside"]` / `info["exit"]["body_inside"]`
    say whether the outlines stayed inside the levee (see `check_entry_exit`).
    A coverage route often starts or ends near the levee, where the U obstacles cannot fit
    (`TooNarrowError`); with `without_u_if_too_narrow` such a path is planned with the U at
    the entrance only, then without any, and its `info["entry"]` / `info["exit"]` figures
    say where U obstacles were placed (`u_at_start`, `u_at_goal`).
    """
    first, last = coverage[0], coverage[-1]
    plans = []
    for k, (name, plan, pose) in enumerate((
            ("entry path", entry_path, Pose2D(first.x, first.y, first.heading)),
            ("exit path", exit_path, Pose2D(last.x, last.y, last.heading)))):
        with budget.span(name, 0.5 * k, 0.5 * (k + 1)):
            plans.append(_with_fewer_u(plan, field, pose, config,
                                       fallback=without_u_if_too_narrow))
    entry, leave = plans
    joined = Route(entry.route.waypoints, dict(coverage.info)).then(coverage).then(leave.route)
    return joined.with_info(entry=entry.stats(), exit=leave.stats()).with_predicted()


def _with_fewer_u(plan: Callable[..., EntryExitResult], field: Field, pose: Pose2D,
                  config: EntryExitConfig, *, fallback: bool) -> EntryExitResult:
    """`plan` with both U obstacles; on `TooNarrowError` and `fallback`, with the entrance's
    only, then with none."""
    if fallback:
        for at_work in (True, False):
            try:
                return plan(field, pose, config, u_at_entrance=True, u_at_work=at_work)
            except TooNarrowError:
                continue
        return plan(field, pose, config, u_at_entrance=False, u_at_work=False)
    return plan(field, pose, config)


def _unreachable(field: Field, space: Polygon | MultiPolygon, start: Pose2D, goal: Pose2D,
                 config: EntryExitConfig, s_cell: tuple[int, int],
                 g_cell: tuple[int, int], with_u: bool) -> PlanningError:
    where = (f"goal ({goal.x:.2f}, {goal.y:.2f}) is unreachable from start "
             f"({start.x:.2f}, {start.y:.2f})")
    if with_u:
        plain = build_grid(field, space, [], config)
        if astar(plain.blocked, s_cell, g_cell) is not None:
            return TooNarrowError(
                f"field too narrow for the U-shaped obstacles: {where} around them "
                f"(R = {config.min_turn_radius_m:g} m, buffer {config.lookahead_m:g} m)"
            )
    return PlanningError(f"{where} inside the search space")


def _heading_error(path: Drive, implement: np.ndarray, yaw: float, length: float, *,
                   arrival: bool) -> float:
    """Angle between the implement's displacement over the last (`arrival`) or first
    `length` of its motion, cut at the cusp of a reverse there, and the required direction
    of travel: `yaw`, or `yaw + pi` when that stretch is driven in reverse."""
    backwards = np.array([p.letter == "B" for p in path.pieces])[path.owner[1:]]
    xy = implement[::-1] if arrival else implement
    if arrival:
        backwards = backwards[::-1]  # segment k joins xy[k] and xy[k + 1]
    changed = np.flatnonzero(backwards != backwards[0])
    run_xy = xy[:changed[0] + 1] if changed.size else xy
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(run_xy, axis=0).T))])
    far = np.array([np.interp(min(length, s[-1]), s, run_xy[:, k]) for k in (0, 1)])
    d = run_xy[0] - far if arrival else far - run_xy[0]
    wanted = yaw + (math.pi if backwards[0] else 0.0)
    return abs(math.remainder(math.atan2(d[1], d[0]) - wanted, math.tau))
