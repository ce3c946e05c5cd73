r"""Entry-exit planner: entrance -> start of the work route, end of it -> entrance (chapter 5).

Three stages, as in Figure 49 of the dissertation:

1. **Search space** (Figure 50, eq. 4.1): the levee moved in by half the implement width on
   every edge except the entrance edge (kept, so that the path can reach the entrance), laid
   on a square grid of `grid_m` over the field's bounding box (ENU `map` frame, axis-aligned,
   as the dissertation grids the east-aligned box). A cell is free only when the whole cell
   square lies in the search space, so any polyline through free cells keeps the implement
   0.5 w off the levee; every other cell has the prohibitive cost (it is never entered).
   `keep_entrance_edge=False` (beyond the dissertation) moves the entrance edge in too and
   keeps only a gate one implement wide at the entrance, so no path runs along that levee.
2. **U-shaped virtual obstacles** (Figure 51) at the start and at the goal, so that A* has to
   leave the start and reach the goal along the required heading. Our reading of the missing
   figure, for a pose E with heading u and buffer track E -> M of the look-ahead length
   (M = E + L u at the start, M = E - L u at the goal):

   * a **buffer-track corridor** E -> M, 1.5 cells either side of the axis, walled on both
     sides and closed behind E: the path can only enter or leave it at its mouth M;
   * two **turning circles** of the minimum turning radius R tangent to the corridor at M
     (centres M +- (R + half corridor) n), polygons through arc points every 45 deg: a tractor
     reaching M with heading u must have come round one of them, so A*'s shortest path hugs
     their arcs, a curve of about radius R.

   The turning zone is the corridor plus the free cells within `turning_zone_m` of the
   obstacles; waypoints there get the turning speed.
   Either end can go without its U (`u_at_start` / `u_at_goal`); a work route that starts
   or ends close to the levee often leaves no room for one (`TooNarrowError`).
3. **A\*** (eq. 4.2, f = g + h + o) 8-connected with move costs 10 / 14, diagonal-distance
   heuristic; o is 0 on free cells and prohibitive elsewhere, so blocked cells are closed
   from the start. Then **LOPS** (drop B while the straight A-C stays in free cells; A-C is
   never longer than A-B-C by the triangle inequality, so only the line of sight is tested)
   and **CNS** (drop collinear nodes). LOPS is applied to every node: because the U obstacles
   are blocked cells, a shortcut cannot cut their arcs (the dissertation kept turning-zone
   nodes out of LOPS instead). The buffer tracks are then written exactly: S -> M at the start
   and M -> G at the goal, so the last look-ahead length is aligned with the arrival heading.

Waypoints are implement-centre positions with hitch up, kind ENTRY or EXIT, heading the
direction of travel of the segment ending at each waypoint (body yaw, driven forward).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, MultiPolygon, Point, Polygon

from paddy.errors import ConfigError, FieldError, PlanningError
from paddy.field import ENTRANCE_TOL_M, Entrance, Field
from paddy.route import KMH, Route, SegmentKind, Waypoint
from paddy.vehicle import Implement, Tractor

STRAIGHT_COST = 10
"""A* cost of a horizontal or vertical move (Figure 52 (a))."""
DIAGONAL_COST = 14
"""A* cost of a diagonal move, about 10 sqrt(2)."""
ARC_STEP_RAD = math.radians(45.0)
"""Spacing of the arc points of a U-shaped obstacle (Figure 51 (a))."""
CORRIDOR_HALF_CELLS = 1.5
"""Half width of a buffer-track corridor, in cells (3 cells wide)."""
WALL_CELLS = 3.0
"""Thickness of the corridor walls, in cells: at least 2 full cells, so no diagonal leaks."""


class TooNarrowError(PlanningError):
    """The U-shaped obstacles do not fit: a buffer track leaves the search space, one U
    covers the other's buffer track, or there is no way round the turning circles.

    Example scenario: a coverage route that ends 3 m short of a corner, heading into it.
    """


class Pose2D(NamedTuple):
    """A planar pose in `map` (ENU): implement centre x, y (m) and body yaw (rad, CCW from east)."""

    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    @property
    def direction(self) -> np.ndarray:
        """Unit vector of the yaw."""
        return np.array([math.cos(self.yaw), math.sin(self.yaw)])


@dataclass(frozen=True, kw_only=True)
class EntryExitConfig:
    """Settings of the entry-exit planner (chapter 5); metres, m/s."""

    implement_width_m: float = 2.2
    """Implement width w; the search space is the levee moved in by 0.5 w."""
    min_turn_radius_m: float = 4.0
    """Minimum turning radius R of the U-shaped obstacles' arcs."""
    lookahead_m: float = 3.0
    """Look-ahead distance: length of the straight buffer track at start and goal."""
    grid_m: float = 0.1
    """Grid size r of the search space (10 cm in the dissertation)."""
    speed_mps: float = 4.0 * KMH
    """Transit speed outside the turning zones (4 km/h in the dissertation)."""
    turn_speed_mps: float = 1.0 * KMH
    """Speed inside the turning zones (1 km/h in the dissertation)."""
    turning_zone_m: float = 0.5
    """Free cells this close to a U obstacle form its turning zone."""
    u_obstacles: bool = True
    """Place the U-shaped virtual obstacles; False gives the plain A* path for comparison."""
    lbo_m: float = 0.1
    """Limit of boundary offset written into every waypoint."""
    keep_entrance_edge: bool = True
    """Keep the whole entrance edge in the search space, as the dissertation does; False
    keeps only a gate one implement wide at the entrance, so that no path runs along the
    entrance edge's levee closer than 0.5 w."""

    def __post_init__(self) -> None:
        for name in ("implement_width_m", "min_turn_radius_m", "lookahead_m", "grid_m",
                     "speed_mps", "turn_speed_mps", "lbo_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f"entry-exit {name} must be a positive number, got {value!r}")
        if not (math.isfinite(self.turning_zone_m) and self.turning_zone_m >= 0.0):
            raise ConfigError(f"turning_zone_m must be >= 0, got {self.turning_zone_m!r}")
        if self.grid_m > 0.25 * min(self.implement_width_m, self.lookahead_m):
            raise ConfigError(
                f"grid_m {self.grid_m} m is too coarse for implement_width_m "
                f"{self.implement_width_m} m and lookahead_m {self.lookahead_m} m "
                "(at most a quarter of either)"
            )
        if self.turn_speed_mps > self.speed_mps:
            raise ConfigError(
                f"turn_speed_mps {self.turn_speed_mps} exceeds speed_mps {self.speed_mps}"
            )
        if self.lbo_m >= self.lookahead_m:
            raise ConfigError(f"lbo_m {self.lbo_m} must be below lookahead_m {self.lookahead_m}")

    @classmethod
    def for_vehicle(cls, tractor: Tractor, implement: Implement, **options: Any) -> EntryExitConfig:
        """Settings for this tractor and implement: R from the tractor, w the implement's
        width with the wings folded (entry and exit are driven folded, hitch up)."""
        return cls(implement_width_m=implement.width_m,
                   min_turn_radius_m=tractor.min_turn_radius_m, **options)


@dataclass(frozen=True)
class SearchGrid:
    """The gridded search space: cell (row i, col j) covers
    [x0 + j r, x0 + (j+1) r) x [y0 + i r, y0 + (i+1) r) in `map`."""

    origin: np.ndarray
    """(x0, y0): lower-left corner of cell (0, 0), metres."""
    cell_m: float
    blocked: np.ndarray
    """(ny, nx) bool: outside the search space or inside a U obstacle (prohibitive cost)."""
    space: Polygon | MultiPolygon
    """The search space: levee moved in by 0.5 w except on the entrance edge."""
    turning_zone: Polygon | MultiPolygon
    """Where waypoints get the turning speed (empty without U obstacles)."""

    @property
    def shape(self) -> tuple[int, int]:
        return self.blocked.shape

    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """(row, col) of the cell containing each point of `xy` (n, 2) (eq. 4.1)."""
        ij = np.floor((np.atleast_2d(xy) - self.origin) / self.cell_m).astype(int)
        return ij[:, ::-1]

    def centres(self, cells: np.ndarray) -> np.ndarray:
        """Centres (n, 2) of cells given as (row, col) pairs."""
        cells = np.atleast_2d(cells)
        return self.origin + (cells[:, ::-1] + 0.5) * self.cell_m

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """True when the straight a -> b crosses only free cells (exact grid traversal)."""
        p = (np.asarray(a, dtype=float) - self.origin) / self.cell_m
        q = (np.asarray(b, dtype=float) - self.origin) / self.cell_m
        d = q - p
        ts = [np.array([0.0, 1.0])]
        for axis in (0, 1):
            if d[axis] != 0.0:
                lo, hi = sorted((p[axis], q[axis]))
                lines = np.arange(math.floor(lo) + 1, math.ceil(hi))
                ts.append((lines - p[axis]) / d[axis])
        t = np.unique(np.concatenate(ts))
        mids = p + np.outer(0.5 * (t[:-1] + t[1:]), d)
        cols, rows = np.floor(mids).astype(int).T
        ny, nx = self.blocked.shape
        if rows.min() < 0 or cols.min() < 0 or rows.max() >= ny or cols.max() >= nx:
            return False
        return not bool(self.blocked[rows, cols].any())


class AStarResult(NamedTuple):
    """Cells of the A* path, start to goal, as (row, col); cost in 10/14 units."""

    cells: np.ndarray
    cost: int
    expanded: int


def astar(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> AStarResult | None:
    """Shortest 8-connected path over the free cells of `blocked` (eq. 4.2), or None.

    Moves cost 10 (horizontal, vertical) and 14 (diagonal); h is the diagonal distance
    10 max(dx, dy) + 4 min(dx, dy), consistent for these costs, so a closed cell is final.
    Blocked cells carry the prohibitive obstacle cost o and start closed. Ties in f are
    broken towards the smaller h (the deeper node). The hot loop runs on a bytearray of
    closed cells over a padded grid, with neighbour offsets on the flattened index, and dicts
    of g and parent for the visited cells only.
    """
    padded = np.pad(np.asarray(blocked, dtype=bool), 1, constant_values=True)
    width = padded.shape[1]
    s = (start[0] + 1) * width + start[1] + 1
    t = (goal[0] + 1) * width + goal[1] + 1
    closed = bytearray(padded.tobytes())
    if closed[s] or closed[t]:
        return None
    goal_row, goal_col = divmod(t, width)
    straight, diagonal = STRAIGHT_COST, DIAGONAL_COST
    saving = 2 * straight - diagonal  # h = 10 (dx + dy) - 6 min(dx, dy)

    def h(m: int) -> int:
        row, col = divmod(m, width)
        dy = row - goal_row if row > goal_row else goal_row - row
        dx = col - goal_col if col > goal_col else goal_col - col
        return straight * (dx + dy) - saving * (dx if dx < dy else dy)

    index_bits = padded.size.bit_length()
    h_bits = (straight * sum(padded.shape)).bit_length()
    mask = (1 << index_bits) - 1
    # visited cells only: no O(cells) set-up, so a 10 ha field at 10 cm starts at once
    g = {s: 0}
    parent = {s: s}
    offsets = (
        (1, straight), (-1, straight), (width, straight), (-width, straight),
        (width + 1, diagonal), (width - 1, diagonal),
        (-width + 1, diagonal), (-width - 1, diagonal),
    )
    heap = [((h(s) << h_bits | h(s)) << index_bits) | s]
    heappush, heappop = heapq.heappush, heapq.heappop
    unreached = 1 << 62
    expanded = 0
    while heap:
        n = heappop(heap) & mask
        if closed[n]:
            continue
        if n == t:
            break
        closed[n] = 1
        expanded += 1
        gn = g[n]
        for offset, cost in offsets:
            m = n + offset
            if closed[m]:
                continue
            gm = gn + cost
            if gm < g.get(m, unreached):
                g[m] = gm
                parent[m] = n
                row, col = divmod(m, width)  # h(m), inlined: this is the hot loop
                dy = row - goal_row if row > goal_row else goal_row - row
                dx = col - goal_col if col > goal_col else goal_col - col
                hm = straight * (dx + dy) - saving * (dx if dx < dy else dy)
                heappush(heap, (((gm + hm) << h_bits | hm) << index_bits) | m)
    else:
        return None
    path = [t]
    while path[-1] != s:
        path.append(parent[path[-1]])
    flat = np.array(path[::-1])
    cells = np.column_stack(np.divmod(flat, width)) - 1
    return AStarResult(cells, g[t], expanded)


def lops(points: np.ndarray, grid: SearchGrid) -> np.ndarray:
    """Line-of-sight path smoother: from anchor A drop each next node B while the straight
    A -> C (C the node after B) crosses only free cells; keeps the end points."""
    kept = [0]
    for i in range(1, len(points) - 1):
        if not grid.segment_free(points[kept[-1]], points[i + 1]):
            kept.append(i)
    kept.append(len(points) - 1)
    return points[kept]


def cns(points: np.ndarray, *, tol: float = 1e-9) -> np.ndarray:
    """Collinear-node smoother: drop every node lying on the straight between its neighbours
    (same direction on both sides, so a reversal is kept); keeps the end points."""
    kept = [points[0]]
    for i in range(1, len(points) - 1):
        a, b, c = kept[-1], points[i], points[i + 1]
        ab, bc = b - a, c - b
        cross = ab[0] * bc[1] - ab[1] * bc[0]
        scale = float(np.hypot(*ab) * np.hypot(*bc))
        if not (abs(cross) <= tol * max(scale, 1e-12) and float(ab @ bc) > 0.0):
            kept.append(b)
    kept.append(points[-1])
    return np.array(kept)


@dataclass(frozen=True)
class EntryExitResult:
    """A planned entry or exit path and what it cost."""

    route: Route
    wp_astar: int
    """Nodes of the raw A* path."""
    wp_lops: int
    """Waypoints after LOPS (exact start/goal and buffer-track points included)."""
    wp_cns: int
    """Waypoints after CNS, before turning-zone speed changes are split in."""
    length_m: float
    ms: float
    """Compute time of the whole plan (grid, obstacles, A*, smoothing), milliseconds."""
    min_clearance_m: float
    """Smallest distance of the path to the levee, entrance edge excluded."""
    arrival_heading_error_rad: float
    """|heading of the last look-ahead length - required arrival heading|."""
    departure_heading_error_rad: float
    """|heading of the first look-ahead length - required departure heading|."""
    max_turn_rad: float
    """Largest heading change at a waypoint, start and goal yaw included (a turn in place
    where the path ignores them)."""
    inside: bool
    """Every segment of the path lies in the search space."""
    expanded: int
    """Cells A* expanded."""
    u_at_start: bool
    """A U obstacle was placed at the start."""
    u_at_goal: bool
    """A U obstacle was placed at the goal."""
    grid: SearchGrid = field(repr=False)

    def stats(self) -> dict[str, float | int | bool]:
        """The figures as a JSON-ready dict (degrees at this I/O edge)."""
        return {
            "wp_astar": self.wp_astar, "wp_lops": self.wp_lops, "wp_cns": self.wp_cns,
            "wp_route": len(self.route), "length_m": round(self.length_m, 3),
            "ms": round(self.ms, 1), "min_clearance_m": round(self.min_clearance_m, 3),
            "arrival_heading_err_deg": round(math.degrees(self.arrival_heading_error_rad), 3),
            "departure_heading_err_deg": round(math.degrees(self.departure_heading_error_rad), 3),
            "max_turn_deg": round(math.degrees(self.max_turn_rad), 3),
            "inside": self.inside, "expanded": self.expanded,
            "u_at_start": self.u_at_start, "u_at_goal": self.u_at_goal,
        }


def search_space(field: Field, config: EntryExitConfig) -> Polygon | MultiPolygon:
    """The levee moved in by 0.5 w on every edge but the entrance edge (Figure 50).

    With `keep_entrance_edge=False` the entrance edge is moved in too, and only a gate one
    implement wide and 0.5 w + r deep at the entrance joins the levee to the rest.
    """
    entrance = _entrance(field)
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
        gate = _strip(inward.xy, inward.xy + (half + config.grid_m) * inward.direction, half)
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
    entrance = _entrance(field)
    edge = field.edge_vectors()[entrance.edge]
    inward = math.atan2(edge[0], -edge[1])  # left normal (-ey, ex) of a CCW edge
    outward = math.atan2(-edge[0], edge[1])
    return Pose2D(entrance.x, entrance.y, inward), Pose2D(entrance.x, entrance.y, outward)


def plan_path(
    field: Field, start: Pose2D, goal: Pose2D, config: EntryExitConfig, *, kind: SegmentKind,
    u_at_start: bool = True, u_at_goal: bool = True,
) -> EntryExitResult:
    """Plan from `start` (departing along its yaw) to `goal` (arriving along its yaw).

    With `config.u_obstacles`, a U obstacle is placed at the start and at the goal, unless
    `u_at_start` / `u_at_goal` leave that end without one. Raises `FieldError` without an
    entrance (it defines the search space), `TooNarrowError` when the U obstacles do not
    fit, and `PlanningError` when a pose lies outside the search space or the goal cannot
    be reached.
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
    start_u = _u_obstacle(start, arrive=False, config=config) if (
        config.u_obstacles and u_at_start) else None
    goal_u = _u_obstacle(goal, arrive=True, config=config) if (
        config.u_obstacles and u_at_goal) else None
    _check_u_fits(space, (start, start_u), (goal, goal_u), config)
    placed = [u for u in (start_u, goal_u) if u is not None]
    grid = _build_grid(field, space, placed, config)
    s_cell, g_cell = _snap(grid, start, "start"), _snap(grid, goal, "goal")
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
    nodes = _between_corridors(grid.centres(found.cells), start_u, goal_u)
    head = [start_u.mouth] if start_u is not None else []
    tail = [goal_u.mouth] if goal_u is not None else []
    core = np.vstack([*head, nodes, *tail])
    smooth_lops = lops(core, grid)
    smooth = cns(smooth_lops)
    inner = smooth[(start_u is None):len(smooth) - (goal_u is None)]
    points = np.vstack([start.xy, inner, goal.xy])
    wp_lops = len(smooth_lops) + (start_u is not None) + (goal_u is not None)
    wp_cns = len(points)
    points = _split_at(points, grid.turning_zone, config.grid_m)
    route = Route(tuple(_waypoints(points, start, grid.turning_zone, config, kind)),
                  {"planner": "entry_exit", "kind": kind.value})
    path = LineString(points)
    return EntryExitResult(
        route=route, wp_astar=len(found.cells), wp_lops=wp_lops, wp_cns=wp_cns,
        length_m=float(path.length), ms=1e3 * (time.perf_counter() - began),
        min_clearance_m=_clearance(field, path),
        arrival_heading_error_rad=_heading_error(points[::-1], goal.yaw + math.pi,
                                                 config.lookahead_m),
        departure_heading_error_rad=_heading_error(points, start.yaw, config.lookahead_m),
        max_turn_rad=_max_turn(points, start.yaw, goal.yaw),
        inside=bool(space.buffer(1e-6).covers(path)), expanded=found.expanded,
        u_at_start=start_u is not None, u_at_goal=goal_u is not None, grid=grid,
    )


def entry_path(
    field: Field, work_start: Pose2D, config: EntryExitConfig, *,
    u_at_entrance: bool = True, u_at_work: bool = True,
) -> EntryExitResult:
    """Entrance (facing into the field) -> `work_start`, arriving along its yaw."""
    inward, _ = entrance_poses(field)
    return plan_path(field, inward, work_start, config, kind=SegmentKind.ENTRY,
                     u_at_start=u_at_entrance, u_at_goal=u_at_work)


def exit_path(
    field: Field, work_end: Pose2D, config: EntryExitConfig, *,
    u_at_entrance: bool = True, u_at_work: bool = True,
) -> EntryExitResult:
    """`work_end` (departing along its yaw) -> entrance, arriving perpendicular out of it."""
    _, outward = entrance_poses(field)
    return plan_path(field, work_end, outward, config, kind=SegmentKind.EXIT,
                     u_at_start=u_at_work, u_at_goal=u_at_entrance)


def complete_route(
    field: Field, coverage: Route, config: EntryExitConfig, *, without_u_if_too_narrow: bool = False
) -> Route:
    """Entrance -> entry path -> `coverage` -> exit path -> entrance, as one route.

    The entry arrives at the coverage route's first waypoint along its heading, the exit
    leaves its last waypoint along its heading; the joint waypoints are shared
    (`Route.then`), so the entry's last waypoint replaces the coverage route's first.
    A coverage route often starts or ends near the levee, where the U obstacles cannot fit
    (`TooNarrowError`); with `without_u_if_too_narrow` such a path is planned with the U at
    the entrance only, then without any, and its `info["entry"]` / `info["exit"]` figures
    say where U obstacles were placed (`u_at_start`, `u_at_goal`).
    """
    first, last = coverage[0], coverage[-1]
    plans = []
    for plan, pose in ((entry_path, Pose2D(first.x, first.y, first.heading)),
                       (exit_path, Pose2D(last.x, last.y, last.heading))):
        plans.append(_with_fewer_u(plan, field, pose, config, fallback=without_u_if_too_narrow))
    entry, leave = plans
    joined = Route(entry.route.waypoints, dict(coverage.info)).then(coverage).then(leave.route)
    return joined.with_info(entry=entry.stats(), exit=leave.stats())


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


# --- search space and U obstacles ----------------------------------------------------------

class _UObstacle(NamedTuple):
    obstacle: Polygon | MultiPolygon
    """Walls, cap and turning circles, the corridor cut out."""
    corridor: Polygon
    track: LineString
    """The buffer track from the pose to the mouth."""
    mouth: np.ndarray
    """M: where the buffer track meets the turning circles."""


def _u_obstacle(pose: Pose2D, *, arrive: bool, config: EntryExitConfig) -> _UObstacle:
    """U-shaped obstacle at `pose` (Figure 51): corridor E -> M, walls, cap behind E, and
    two turning circles of radius R tangent to the corridor at M (arc points every 45 deg)."""
    r, radius = config.grid_m, config.min_turn_radius_m
    half = CORRIDOR_HALF_CELLS * r
    wall = WALL_CELLS * r
    e = pose.xy
    d = -pose.direction if arrive else pose.direction  # from E towards the mouth
    mouth = e + config.lookahead_m * d
    normal = np.array([-d[1], d[0]])
    corridor = _strip(e - r * d, mouth, half)
    box = _strip(e - (r + wall) * d, mouth, half + wall)
    circles = []
    for side in (1.0, -1.0):
        centre = mouth + side * (radius + half) * normal
        towards_axis = math.atan2(-side * normal[1], -side * normal[0])
        angles = towards_axis + ARC_STEP_RAD * np.arange(round(2 * math.pi / ARC_STEP_RAD))
        circles.append(Polygon(centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])))
    obstacle = shapely.union_all([box, *circles]).difference(corridor)
    return _UObstacle(obstacle, corridor, LineString([e, mouth]), mouth)


def _strip(a: np.ndarray, b: np.ndarray, half: float) -> Polygon:
    d = (b - a) / np.hypot(*(b - a))
    n = np.array([-d[1], d[0]]) * half
    return Polygon([a + n, b + n, b - n, a - n])


def _check_u_fits(space: Polygon | MultiPolygon, start: tuple[Pose2D, _UObstacle | None],
                  goal: tuple[Pose2D, _UObstacle | None], config: EntryExitConfig) -> None:
    """Each buffer track must lie in the search space and clear of the other U obstacle; an
    end without a U must lie clear of the other end's."""
    tolerant = space.buffer(1e-6)
    for name, (pose, own), (_, other) in (("start", start, goal), ("goal", goal, start)):
        x, y = pose.x, pose.y
        if own is None:
            if other is not None and other.obstacle.intersects(Point(x, y)):
                raise TooNarrowError(
                    f"field too narrow for the U-shaped obstacles: the obstacle at the other "
                    f"end covers the {name} ({x:.2f}, {y:.2f})"
                )
            continue
        if not tolerant.covers(own.track):
            raise TooNarrowError(
                f"field too narrow for the U-shaped obstacles: the {config.lookahead_m:g} m "
                f"buffer track at the {name} ({x:.2f}, {y:.2f}) leaves the search space"
            )
        if other is not None and other.obstacle.intersects(own.corridor):
            raise TooNarrowError(
                f"field too narrow for the U-shaped obstacles: the obstacle at the other end "
                f"covers the buffer track at the {name} ({x:.2f}, {y:.2f}); start and goal "
                f"are too close for R = {config.min_turn_radius_m:g} m"
            )


def _build_grid(field: Field, space: Polygon | MultiPolygon, structures: Sequence[_UObstacle],
                config: EntryExitConfig) -> SearchGrid:
    r = config.grid_m
    xmin, ymin, xmax, ymax = field.boundary.bounds
    origin = np.array([xmin - r, ymin - r])
    shape = (math.ceil((ymax - ymin) / r) + 2, math.ceil((xmax - xmin) / r) + 2)
    # a cell is free only when its whole square is in the space: its centre r/sqrt(2) inside
    free = _rasterise(space.buffer(-r / math.sqrt(2.0)), origin, r, shape)
    turning_zone: Polygon | MultiPolygon = Polygon()
    if structures:
        obstacles = shapely.union_all([s.obstacle for s in structures])
        free &= ~_rasterise(obstacles, origin, r, shape)
        turning_zone = shapely.union_all(
            [obstacles.buffer(config.turning_zone_m + r)] + [s.corridor for s in structures]
        ).difference(obstacles)
    return SearchGrid(origin, r, ~free, space, turning_zone)


def _rasterise(geom: Polygon | MultiPolygon, origin: np.ndarray, cell: float,
               shape: tuple[int, int]) -> np.ndarray:
    """Cells (ny, nx) whose centre lies inside `geom`, by even-odd scanlines over its rings."""
    ny, nx = shape
    toggles = np.zeros((ny, nx + 1), dtype=np.uint8)  # wraps, but keeps the parity
    polygons = [geom] if isinstance(geom, Polygon) else list(getattr(geom, "geoms", []))
    for polygon in polygons:
        if polygon.is_empty:
            continue
        for ring in (polygon.exterior, *polygon.interiors):
            xy = np.asarray(ring.coords)
            x1, y1, x2, y2 = xy[:-1, 0], xy[:-1, 1], xy[1:, 0], xy[1:, 1]
            lo = np.clip(np.ceil((np.minimum(y1, y2) - origin[1]) / cell - 0.5), 0, ny).astype(int)
            hi = np.clip(np.ceil((np.maximum(y1, y2) - origin[1]) / cell - 0.5), 0, ny).astype(int)
            counts = hi - lo
            edge = np.repeat(np.arange(len(counts)), counts)
            rows = lo[edge] + np.arange(edge.size) - np.repeat(np.cumsum(counts) - counts, counts)
            yc = origin[1] + (rows + 0.5) * cell
            frac = (yc - y1[edge]) / (y2[edge] - y1[edge])
            xc = x1[edge] + frac * (x2[edge] - x1[edge])
            cols = np.clip(np.ceil((xc - origin[0]) / cell - 0.5), 0, nx).astype(int)
            np.add.at(toggles, (rows, cols), 1)
    return (np.cumsum(toggles, axis=1, dtype=np.uint8)[:, :nx] & 1).astype(bool)


def _snap(grid: SearchGrid, pose: Pose2D, name: str) -> tuple[int, int]:
    """The free cell nearest to the pose, within two cells of it (eq. 4.1)."""
    row, col = grid.cell_of(pose.xy)[0]
    ny, nx = grid.shape
    window = np.array([(i, j) for i in range(row - 2, row + 3) for j in range(col - 2, col + 3)
                       if 0 <= i < ny and 0 <= j < nx])
    if window.size:
        window = window[~grid.blocked[window[:, 0], window[:, 1]]]
    if not window.size:
        raise PlanningError(
            f"{name} ({pose.x:.2f}, {pose.y:.2f}) has no free grid cell within "
            f"{2 * grid.cell_m:g} m: it lies outside the search space"
        )
    nearest = window[np.argmin(np.hypot(*(grid.centres(window) - pose.xy).T))]
    return int(nearest[0]), int(nearest[1])


def _unreachable(field: Field, space: Polygon | MultiPolygon, start: Pose2D, goal: Pose2D,
                 config: EntryExitConfig, s_cell: tuple[int, int],
                 g_cell: tuple[int, int], with_u: bool) -> PlanningError:
    where = (f"goal ({goal.x:.2f}, {goal.y:.2f}) is unreachable from start "
             f"({start.x:.2f}, {start.y:.2f})")
    if with_u:
        plain = _build_grid(field, space, [], config)
        if astar(plain.blocked, s_cell, g_cell) is not None:
            return TooNarrowError(
                f"field too narrow for the U-shaped obstacles: {where} around them "
                f"(R = {config.min_turn_radius_m:g} m, buffer {config.lookahead_m:g} m)"
            )
    return PlanningError(f"{where} inside the search space")


def _entrance(field: Field) -> Entrance:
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


# --- path post-processing ------------------------------------------------------------------

def _between_corridors(nodes: np.ndarray, start_u: _UObstacle | None,
                       goal_u: _UObstacle | None) -> np.ndarray:
    """The A* nodes between leaving the start corridor and entering the goal corridor (all
    of them at an end without U obstacle)."""
    first, last = 0, len(nodes) - 1
    if start_u is not None:
        first = int(np.argmin(shapely.contains_xy(start_u.corridor, nodes[:, 0], nodes[:, 1])))
    if goal_u is not None:
        in_goal = shapely.contains_xy(goal_u.corridor, nodes[:, 0], nodes[:, 1])
        last -= int(np.argmin(in_goal[::-1]))
    return nodes[first:last + 1]


def _split_at(points: np.ndarray, zone: Polygon | MultiPolygon, min_gap_m: float) -> np.ndarray:
    """Insert a waypoint wherever the path crosses the turning-zone border, unless within
    `min_gap_m` of a waypoint already there."""
    if zone.is_empty:
        return points
    border = zone.boundary
    out = [points[0]]
    for a, b in itertools.pairwise(points):
        segment = LineString([a, b])
        crossings = segment.intersection(border)
        cuts = sorted(segment.project(p) for p in _points_of(crossings))
        for s in cuts:
            if min_gap_m < s < segment.length - min_gap_m:
                out.append(np.asarray(segment.interpolate(s).coords[0]))
        out.append(b)
    return np.array(out)


def _points_of(geom: shapely.Geometry) -> list[Point]:
    if geom.is_empty:
        return []
    if isinstance(geom, Point):
        return [geom]
    return [p for g in getattr(geom, "geoms", [geom]) for p in
            ([g] if isinstance(g, Point) else [Point(c) for c in g.coords])]


def _waypoints(points: np.ndarray, start: Pose2D, zone: Polygon | MultiPolygon,
               config: EntryExitConfig, kind: SegmentKind) -> list[Waypoint]:
    steps = np.diff(points, axis=0)
    headings = np.concatenate([[start.yaw], np.arctan2(steps[:, 1], steps[:, 0])])
    mids = np.vstack([points[:1], 0.5 * (points[:-1] + points[1:])])
    turning = shapely.intersects_xy(zone, mids[:, 0], mids[:, 1]) if not zone.is_empty else (
        np.zeros(len(points), dtype=bool))
    return [
        Waypoint(x=float(x), y=float(y), heading=float(math.remainder(yaw, math.tau)), kind=kind,
                 speed_mps=config.turn_speed_mps if slow else config.speed_mps,
                 lbo_m=config.lbo_m, hitch=False)
        for (x, y), yaw, slow in zip(points, headings, turning, strict=True)
    ]


def _clearance(field: Field, path: LineString) -> float:
    verts = field.vertices
    edge = _entrance(field).edge
    others = MultiLineString([[verts[k], verts[(k + 1) % len(verts)]]
                              for k in range(len(verts)) if k != edge])
    return float(path.distance(others))


def _max_turn(points: np.ndarray, start_yaw: float, goal_yaw: float) -> float:
    steps = np.diff(points, axis=0)
    yaws = np.concatenate([[start_yaw], np.arctan2(steps[:, 1], steps[:, 0]), [goal_yaw]])
    return float(np.max(np.abs(np.remainder(np.diff(yaws) + math.pi, math.tau) - math.pi)))


def _heading_error(points: np.ndarray, yaw: float, length: float) -> float:
    """|direction of the straight from points[0] to the point `length` along the path - yaw|
    (pass the points reversed and yaw + pi for the arrival end)."""
    line = LineString(points)
    far = np.asarray(line.interpolate(min(length, line.length)).coords[0])
    d = far - points[0]
    return abs(math.remainder(math.atan2(d[1], d[0]) - yaw, math.tau))
