"""Entry-exit grid search and smoothing (dissertation chapter 5, eqs. 4.1-4.2): A* on the
grid, LOPS and CNS."""

from __future__ import annotations

import heapq
import itertools

import numpy as np
import pytest
from shapely.geometry import Polygon

from paddy.planning.entry_exit.grid import SearchGrid, astar
from paddy.planning.entry_exit.smoothing import cns, lops


def _free_grid(blocked: np.ndarray) -> SearchGrid:
    """Unit cells with the origin at (0, 0): cell (i, j) is [j, j+1) x [i, i+1)."""
    return SearchGrid(np.zeros(2), 1.0, blocked, Polygon())


def _dijkstra_cost(
    blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
) -> int | None:
    """Plain 8-connected Dijkstra with costs 10/14, the reference for A*."""
    ny, nx = blocked.shape
    best = {start: 0}
    heap = [(0, start)]
    while heap:
        cost, (i, j) = heapq.heappop(heap)
        if (i, j) == goal:
            return cost
        if cost > best[(i, j)]:
            continue
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                a, b = i + di, j + dj
                if (di or dj) and 0 <= a < ny and 0 <= b < nx and not blocked[a, b]:
                    step = cost + (14 if di and dj else 10)
                    if step < best.get((a, b), 1 << 60):
                        best[(a, b)] = step
                        heapq.heappush(heap, (step, (a, b)))
    return None


# --- A* --------------------------------------------------------------------------------

WALL = np.zeros((5, 5), dtype=bool)
WALL[0:4, 2] = True  # column 2 open only at row 4


@pytest.mark.parametrize(("blocked", "start", "goal", "cost"), [
    (np.zeros((5, 7), dtype=bool), (0, 0), (2, 6), 68),  # 2 diagonal + 4 straight: 2*14 + 4*10
    (np.zeros((5, 7), dtype=bool), (4, 3), (4, 3), 0),
    (np.zeros((1, 9), dtype=bool), (0, 8), (0, 0), 80),  # 8 straight
    (WALL, (0, 0), (0, 4), 96),  # through the gap (4, 2): octile 48 there + 48 back up
])
def test_astar_finds_the_known_shortest_path_cost(blocked, start, goal, cost):
    found = astar(blocked, start, goal)
    assert found is not None
    assert found.cost == cost
    steps = np.abs(np.diff(found.cells, axis=0))
    assert np.all(steps.max(axis=1) == 1) if len(steps) else True
    moves = np.where(steps.sum(axis=1) == 2, 14, 10)
    assert int(moves.sum()) == cost
    assert tuple(found.cells[0]) == start and tuple(found.cells[-1]) == goal


@pytest.mark.parametrize("seed", range(6))
def test_astar_matches_dijkstra_and_never_enters_blocked_cells(seed):
    rng = np.random.default_rng(seed)
    blocked = rng.random((14, 17)) < 0.3
    blocked[0, 0] = blocked[-1, -1] = False
    found = astar(blocked, (0, 0), (13, 16))
    expected = _dijkstra_cost(blocked, (0, 0), (13, 16))
    if expected is None:
        assert found is None
    else:
        assert found is not None and found.cost == expected
        assert not blocked[found.cells[:, 0], found.cells[:, 1]].any()


def test_astar_returns_none_when_the_goal_is_walled_off():
    blocked = np.zeros((6, 6), dtype=bool)
    blocked[:, 3] = True
    assert astar(blocked, (0, 0), (5, 5)) is None
    assert astar(blocked, (0, 3), (5, 5)) is None  # a blocked start


# --- smoothers -------------------------------------------------------------------------

def test_lops_never_cuts_through_blocked_cells():
    blocked = np.zeros((20, 20), dtype=bool)
    blocked[4:16, 8:11] = True  # a block between start and goal
    grid = _free_grid(blocked)
    found = astar(blocked, (10, 1), (10, 18))
    points = grid.centres(found.cells)
    smooth = lops(points, grid)
    assert len(smooth) < len(points)
    assert np.allclose(smooth[0], points[0]) and np.allclose(smooth[-1], points[-1])
    for a, b in itertools.pairwise(smooth):
        samples = a + np.outer(np.linspace(0.0, 1.0, 400), b - a)
        cells = np.floor(samples).astype(int)
        assert not blocked[cells[:, 1], cells[:, 0]].any()


def test_lops_makes_a_free_staircase_one_straight():
    grid = _free_grid(np.zeros((10, 10), dtype=bool))
    stairs = np.array([[0.5, 0.5], [1.5, 0.5], [2.5, 1.5], [3.5, 1.5], [4.5, 2.5]])
    assert lops(stairs, grid).tolist() == [[0.5, 0.5], [4.5, 2.5]]


@pytest.mark.parametrize(("points", "kept"), [
    ([(0, 0), (1, 0), (2, 0), (3, 1)], [(0, 0), (2, 0), (3, 1)]),  # drops the collinear (1, 0)
    ([(0, 0), (1, 1), (2, 2), (3, 3)], [(0, 0), (3, 3)]),
    ([(0, 0), (1, 0), (1, 1), (2, 1)], [(0, 0), (1, 0), (1, 1), (2, 1)]),  # corners stay
    ([(0, 0), (2, 0), (1, 0)], [(0, 0), (2, 0), (1, 0)]),  # a reversal is not collinear travel
])
def test_cns_removes_only_collinear_points(points, kept):
    assert cns(np.array(points, dtype=float)).tolist() == [list(map(float, p)) for p in kept]
