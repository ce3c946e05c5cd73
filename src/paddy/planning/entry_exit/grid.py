"""The gridded search space and A* over it (chapter 5, eqs. 4.1-4.2, Figure 52).

The search space is laid on a square grid of `grid_m` over the field's bounding box (ENU
`map` frame, axis-aligned, as the dissertation grids the east-aligned box). A cell is free
only when the whole cell square lies in the search space, so any polyline through free
cells keeps the implement 0.5 w off the levee; every other cell, and every cell of a U
obstacle, has the prohibitive cost (it is never entered). A* (f = g + h + o) is
8-connected with move costs 10 / 14 and the diagonal-distance heuristic.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from paddy.errors import PlanningError
from paddy.field import Field
from paddy.planning import budget
from paddy.planning.entry_exit.config import EntryExitConfig, Pose2D

ASTAR_CHECK_EVERY = 4095
"""A* checks the plan's time budget once per 4096 expanded cells (a mask: 2^k - 1)."""
STRAIGHT_COST = 10
"""A* cost of a horizontal or vertical move (Figure 52 (a))."""
DIAGONAL_COST = 14
"""A* cost of a diagonal move, about 10 sqrt(2)."""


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


def build_grid(field: Field, space: Polygon | MultiPolygon,
               obstacles: Sequence[Polygon | MultiPolygon], config: EntryExitConfig) -> SearchGrid:
    """The search space, and the `obstacles` blocked in it, on the grid of `grid_m`."""
    r = config.grid_m
    xmin, ymin, xmax, ymax = field.boundary.bounds
    origin = np.array([xmin - r, ymin - r])
    shape = (math.ceil((ymax - ymin) / r) + 2, math.ceil((xmax - xmin) / r) + 2)
    # a cell is free only when its whole square is in the space: its centre r/sqrt(2) inside
    free = rasterise(space.buffer(-r / math.sqrt(2.0)), origin, r, shape)
    if obstacles:
        free &= ~rasterise(shapely.union_all(obstacles), origin, r, shape)
    return SearchGrid(origin, r, ~free, space)


def rasterise(geom: Polygon | MultiPolygon, origin: np.ndarray, cell: float,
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


def snap(grid: SearchGrid, pose: Pose2D, name: str) -> tuple[int, int]:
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
