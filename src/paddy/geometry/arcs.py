"""Curvature of sampled paths: circumradii and the sharp-turn excess (sec. 3.2, check 2).

Paths are point sequences (n, 2) in `map` (ENU, metres), e.g. the rear-axle path, the one
the planners build from arcs of radius >= R.
"""

from __future__ import annotations

import math

import numpy as np


def arc_radii(xy: np.ndarray) -> np.ndarray:
    """Circumradius (m) of every three consecutive points (inf where collinear)."""
    a, b, c = xy[:-2], xy[1:-1], xy[2:]
    ab, bc, ca = (np.hypot(*(q - p).T) for p, q in ((a, b), (b, c), (c, a)))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = ab * bc * ca / (2.0 * cross)
    proper = (np.minimum(ab, bc) > 1e-9) & (cross > 1e-12 * ab * bc)
    return np.where(proper, radius, math.inf)


def turn_excess(xy: np.ndarray, radius_m: float) -> np.ndarray:
    """Direction change over three consecutive vectors minus what radius R allows (rad).

    For waypoints i..i+3 the direction of vector (i, i+1) and of vector (i+2, i+3) may differ
    by at most (path length between their midpoints) / R on a path of curvature <= 1/R. Positive
    entries flag an impossible sharp turn. A reversal (cusp) is not a turn and is skipped by
    the caller, which checks each run of one travel direction.
    """
    steps = np.diff(xy, axis=0)
    lengths = np.hypot(steps[:, 0], steps[:, 1])
    keep = lengths > 1e-9
    steps, lengths = steps[keep], lengths[keep]
    if len(steps) < 3:
        return np.zeros(0)
    angle = np.arctan2(steps[:, 1], steps[:, 0])
    change = np.abs(np.angle(np.exp(1j * (angle[3 - 1 :] - angle[: len(angle) - 2]))))
    travel = 0.5 * lengths[:-2] + lengths[1:-1] + 0.5 * lengths[2:]  # midpoint to midpoint
    return change - travel / radius_m
