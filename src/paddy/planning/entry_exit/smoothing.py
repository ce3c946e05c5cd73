"""Smoothing of the A* path (chapter 5): LOPS (line of sight) and CNS (collinear nodes).

LOPS drops a node B while the straight A-C stays in free cells (A-C is never longer than
A-B-C by the triangle inequality, so only the line of sight is tested); it is applied to
every node: the U obstacles are blocked cells, so a shortcut cannot cut their arcs (the
dissertation kept turning-zone nodes out of LOPS instead). CNS drops collinear nodes.
"""

from __future__ import annotations

import numpy as np

from paddy.planning import budget
from paddy.planning.entry_exit.grid import SearchGrid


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
