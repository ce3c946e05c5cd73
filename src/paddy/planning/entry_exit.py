r"""Entry-exit planner: entrance -> start of the work route, end of it -> entrance (chapter 5).

Three stages, as in Figure 49 of the dissertation, and a fourth that makes the path drivable:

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

   Either end can go without its U (`u_at_start` / `u_at_goal`); a work route that starts
   or ends close to the levee often leaves no room for one (`TooNarrowError`).
3. **A\*** (eq. 4.2, f = g + h + o) 8-connected with move costs 10 / 14, diagonal-distance
   heuristic; o is 0 on free cells and prohibitive elsewhere, so blocked cells are closed
   from the start. Then **LOPS** (drop B while the straight A-C stays in free cells; A-C is
   never longer than A-B-C by the triangle inequality, so only the line of sight is tested)
   and **CNS** (drop collinear nodes). LOPS is applied to every node: because the U obstacles
   are blocked cells, a shortcut cannot cut their arcs (the dissertation kept turning-zone
   nodes out of LOPS instead). The buffer tracks are then written exactly: S -> M at the start
   and M -> G at the goal. The result is the **guide polyline**.
4. **Drivable path** (beyond the dissertation, whose polyline turns on the spot at its
   nodes): the rear axle, `Implement.offset_m` ahead of the implement centre, drives Dubins
   words (arcs of radius exactly R, straights) from the start to the goal through via
   poses taken from the guide every 2 m (`drive`), leaving and reaching the ends along
   their yaws for one look-ahead length, so the implement, a rigid point behind the axle
   on the body yaw, moves along the required heading there. Every sample (<= 0.25 m) keeps
   the implement centre in the search space and the tractor and implement outlines inside
   the levee, or in the entrance gap near the entrance (`Rig`). A work end with no room to
   drive forward (a last headland pass that ends with the tractor's front at the levee) is
   left, or reached, with a straight reverse along its yaw. A work start on a line close to
   the levee (the outermost headland pass, 1.2-1.25 m off it) is reached by overshooting:
   a wide arc (6-16 R) onto the line ahead of the start, whose front-corner swing is a few
   centimetres where a radius-R turn onto the line swings 0.8 m, then the straight reverse
   back onto the start. Body clearance is thus checked
   on the real poses instead of growing the search space's inset: the guide only proposes
   vias, and a word whose body crosses the levee is never taken while another exists.

Waypoints are implement-centre positions with hitch up, kind ENTRY or EXIT, heading the
body yaw (the rear axle's direction of travel; `reverse` on a reverse), one per 0.25 m on
arcs and at the ends of each straight. Turning speed on arcs, buffer tracks and reverses,
transit speed on the straights. `check_entry_exit` checks a route's entry and exit parts.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon

from paddy.errors import ConfigError, FieldError, PlanningError, require_numbers
from paddy.field import ENTRANCE_TOL_M, Entrance, Field
from paddy.machine import ROTARY, Implement, Tractor, default_machine
from paddy.planning import budget
from paddy.planning.diagnostics import arc_radii, densified_poses
from paddy.route import KMH, Route, SegmentKind, Waypoint

ASTAR_CHECK_EVERY = 4095
"""A* checks the plan's time budget once per 4096 expanded cells (a mask: 2^k - 1)."""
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
MAX_HEADING_STEP_RAD = math.radians(5.0)
"""Largest body-yaw change `check_entry_exit` accepts between consecutive waypoints."""
RADIUS_TOL_M = 1e-3
"""Allowance of `check_entry_exit` on the rear-axle arc radius."""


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

    lookahead_m: float = 3.0
    """Look-ahead distance: length of the straight buffer track at start and goal."""
    grid_m: float = 0.1
    """Grid size r of the search space (10 cm in the dissertation)."""
    speed_mps: float = 4.0 * KMH
    """Transit speed on the straights (4 km/h in the dissertation)."""
    turn_speed_mps: float = 1.0 * KMH
    """Speed on arcs, buffer tracks and reverses, the turning zones (1 km/h in the
    dissertation)."""
    u_obstacles: bool = True
    """Place the U-shaped virtual obstacles; False gives the plain A* path for comparison."""
    lbo_m: float = 0.1
    """Limit of boundary offset written into every waypoint."""
    keep_entrance_edge: bool = True
    """Keep the whole entrance edge in the search space, as the dissertation does; False
    keeps only a gate one implement wide at the entrance, so that no path runs along the
    entrance edge's levee closer than 0.5 w."""
    tractor: Tractor = field(default_factory=lambda: default_machine().tractor)
    """Body outline of the body-clearance checks, and R (`min_turn_radius_m`)."""
    implement: Implement = field(default_factory=lambda: default_machine().implement(ROTARY))
    """The implement, hitch up: its `offset_m` behind the rear axle and its folded outline."""
    entrance_gap_m: float = 4.0
    """Width of the opening in the levee at the entrance: the outlines may leave the field
    only through it."""
    max_reverse_m: float = 20.0
    """Longest straight reverse tried at a work end where forward travel has no room."""
    levee_margin_m: float = 0.05
    """Gap the drivable stage keeps between the levee and every outline corner (as
    `TillageConfig.levee_margin_m` does in the turns), outside the entrance gap."""

    def __post_init__(self) -> None:
        require_numbers(self, "entry-exit", positive=(
            "lookahead_m", "grid_m",
            "speed_mps", "turn_speed_mps", "lbo_m",
        ), non_negative=("max_reverse_m",))
        narrowest = max(self.tractor.width_m, self.implement.width_m)
        if not self.entrance_gap_m >= narrowest:
            raise ConfigError(
                f"entrance_gap_m {self.entrance_gap_m!r} is narrower than the tractor or the "
                f"folded implement ({narrowest:g} m)"
            )
        if not 0.0 <= self.levee_margin_m < 0.5 * self.implement_width_m:
            raise ConfigError(
                f"levee_margin_m {self.levee_margin_m!r} must lie in [0, 0.5 w = "
                f"{0.5 * self.implement_width_m:g})"
            )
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

    @property
    def implement_width_m(self) -> float:
        """Implement width w, wings folded (entry and exit are driven folded, hitch up); the
        search space is the levee moved in by 0.5 w."""
        return self.implement.width_m

    @property
    def min_turn_radius_m(self) -> float:
        """Minimum turning radius R of the U-shaped obstacles' arcs: the tractor's."""
        return self.tractor.min_turn_radius_m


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
    check = budget.check
    while heap:
        n = heappop(heap) & mask
        if closed[n]:
            continue
        if n == t:
            break
        closed[n] = 1
        expanded += 1
        if not expanded & ASTAR_CHECK_EVERY:
            check()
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
        budget.check()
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
    start_u = _u_obstacle(start, arrive=False, config=config) if (
        config.u_obstacles and u_at_start) else None
    goal_u = _u_obstacle(goal, arrive=True, config=config) if (
        config.u_obstacles and u_at_goal) else None
    _check_u_fits(space, (start, start_u), (goal, goal_u), config)
    placed = [u for u in (start_u, goal_u) if u is not None]
    budget.progress("A* search", 0.0)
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
    budget.progress("drivable path", 0.5)
    driving = time.perf_counter()
    rig = Rig(field, space, config)
    path = drive(rig, points, start, goal, config, reverse_at_start=reverse_at_start,
                 reverse_at_goal=reverse_at_goal)
    drive_ms = 1e3 * (time.perf_counter() - driving)
    route = Route(tuple(_waypoints(path, config, kind)),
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
    if structures:
        obstacles = shapely.union_all([s.obstacle for s in structures])
        free &= ~_rasterise(obstacles, origin, r, shape)
    return SearchGrid(origin, r, ~free, space)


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


# --- drivable geometry: a rear-axle path of arcs of radius R and straights -----------------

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


def rig_length_m(tractor: Tractor, implement: Implement) -> float:
    """From the rear of the implement to the front of the tractor, metres."""
    return (tractor.length_m - tractor.rear_overhang_m + implement.offset_m
            + 0.5 * implement.depth_m)


class Rig:
    """Where the tractor and its implement may be on an entry or exit path (`map` frame).

    The implement centre must stay in the search space (the levee moved in by 0.5 w but on
    the entrance edge); the tractor and implement outlines (`Tractor.outline`,
    `Implement.outline`, wings folded) `levee_margin_m` inside the levee, except that near
    the entrance they may pass through the **entrance gap**: a strip `entrance_gap_m` wide
    centred on the entrance, perpendicular to its edge, reaching one rig length out. The
    **entrance zone** is the set of poses whose implement centre lies within one rig length
    of the entrance; the reported body clearance leaves it out. Poses are rear-axle poses.
    """

    def __init__(self, field: Field, space: Polygon | MultiPolygon,
                 config: EntryExitConfig) -> None:
        self.offset_m = config.implement.offset_m
        self.space = space.buffer(1e-6)
        inward, _ = entrance_poses(field)
        self.entrance = inward.xy
        self.zone_m = rig_length_m(config.tractor, config.implement)
        into, along = inward.direction, np.array([inward.direction[1], -inward.direction[0]])
        half = 0.5 * config.entrance_gap_m
        gap = Polygon([self.entrance + sa * half * along + si * into
                       for sa, si in ((1, 0.5), (-1, 0.5), (-1, -self.zone_m),
                                      (1, -self.zone_m))])
        # 1 mm allowance: a coverage route may end with a corner exactly at its own margin
        inner = field.boundary.buffer(-max(config.levee_margin_m - 1e-3, 0.0),
                                      join_style="mitre")
        self.allowed = shapely.union(inner, gap).buffer(1e-6)
        self.levee = field.boundary.exterior
        self.inside = field.boundary
        for geom in (self.space, self.allowed, self.levee, self.inside):
            shapely.prepare(geom)
        self.corners = np.vstack([
            config.tractor.outline(0.0, 0.0, 0.0),
            config.implement.outline(-config.implement.offset_m, 0.0, 0.0),
        ])
        """Tractor and implement corners (8, 2) in the rear-axle body frame."""

    def implement_xy(self, poses: np.ndarray) -> np.ndarray:
        """Implement centres (n, 2) for rear-axle poses (n, 3)."""
        return poses[:, :2] - self.offset_m * np.column_stack(
            [np.cos(poses[:, 2]), np.sin(poses[:, 2])])

    def outlines(self, poses: np.ndarray) -> np.ndarray:
        """Outline corners (n, 8, 2) for rear-axle poses (n, 3)."""
        c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        px = poses[:, :1] + c * self.corners[:, 0] - s * self.corners[:, 1]
        py = poses[:, 1:2] + s * self.corners[:, 0] + c * self.corners[:, 1]
        return np.stack([px, py], axis=-1)

    def free(self, poses: np.ndarray, *, body: bool) -> bool:
        """Implement centres in the search space and, with `body`, outlines allowed."""
        xy = self.implement_xy(poses)
        if not shapely.contains_xy(self.space, xy[:, 0], xy[:, 1]).all():
            return False
        if not body:
            return True
        corners = self.outlines(poses).reshape(-1, 2)
        return bool(shapely.contains_xy(self.allowed, corners[:, 0], corners[:, 1]).all())

    def outline_outside(self, poses: np.ndarray) -> np.ndarray:
        """Per pose (n,): some outline corner lies outside the levee and the entrance gap."""
        corners = self.outlines(poses)
        inside = shapely.contains_xy(self.allowed, corners[..., 0], corners[..., 1])
        return ~inside.all(axis=1)

    def in_zone(self, poses: np.ndarray) -> np.ndarray:
        """Per pose (n,): the implement centre lies in the entrance zone."""
        return np.hypot(*(self.implement_xy(poses) - self.entrance).T) < self.zone_m

    def clearance(self, poses: np.ndarray) -> float:
        """Smallest signed distance (m, negative outside) of the outlines to the levee over
        the poses outside the entrance zone (all poses when every one is inside it)."""
        keep = ~self.in_zone(poses)
        corners = self.outlines(poses[keep] if keep.any() else poses).reshape(-1, 2)
        dist = shapely.distance(self.levee, shapely.points(corners))
        inside = shapely.contains_xy(self.inside, corners[:, 0], corners[:, 1])
        return float(np.min(np.where(inside, dist, -dist)))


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


def _waypoints(path: Drive, config: EntryExitConfig, kind: SegmentKind) -> list[Waypoint]:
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
        axle = part.xy + offset * np.column_stack([np.cos(heads), np.sin(heads)])
        steps = np.diff(axle, axis=0)
        backward = part.column("reverse")[1:].astype(bool)
        moving = np.hypot(*steps.T) > 1e-6
        motion = np.arctan2(steps[:, 1], steps[:, 0]) - np.where(backward, math.pi, 0.0)
        slip = np.abs(np.remainder(motion - 0.5 * (heads[1:] + heads[:-1]) + math.pi, math.tau)
                      - math.pi)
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
        poses[:, :2] += offset * np.column_stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])])
        crossing = np.flatnonzero(rig.outline_outside(poses))
        problems += [f"{name}: tractor or implement outline crosses the levee (outside the "
                     f"entrance gap) before waypoint {first + owner[p]} at rear-axle pose "
                     f"{np.round(poses[p], 2).tolist()}" for p in crossing[:3]]
    return problems
