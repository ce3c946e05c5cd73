"""Waypoint progression: the LBO rule, with a passed-perpendicular fallback, per driving block.

The tracker heads for target waypoint i along segment i (waypoint i-1 -> i). It moves on to
i+1 once the controlled point (the implement centre) comes within the waypoint's LBO (limit
of boundary offset; dissertation section 3, Han et al. 2013), or - the fallback, so that a
point passing a few centimetres wide of a 0.1 m LBO does not stall the route - once it has
crossed the line through waypoint i perpendicular to segment i. A run of segments with the
same `reverse` flag is a driving block; the last waypoint of a block is a cusp where the
tractor stops before driving the other way, so progression never runs past it on its own.
"""

from __future__ import annotations

import math

from paddy.tracking.geometry import RouteGeometry


def reached(geometry: RouteGeometry, i: int, x: float, y: float, lbo_m: float) -> bool:
    """Whether the point (x, y) has reached waypoint i: within `lbo_m`, or past its perpendicular.

    A zero-length segment i (a repeated waypoint, e.g. at a cusp) counts as reached.
    """
    (x0, y0), (x1, y1) = geometry.xy[i - 1].tolist(), geometry.xy[i].tolist()
    if math.hypot(x - x1, y - y1) <= lbo_m:
        return True
    dx, dy = x1 - x0, y1 - y0
    if dx * dx + dy * dy < 1e-18:
        return True
    return (x - x1) * dx + (y - y1) * dy >= 0.0


def advance(
    geometry: RouteGeometry, lbo_m: list[float], i: int, x: float, y: float
) -> tuple[int, bool]:
    """Target waypoint after the point (x, y) has moved; True when it reached its block's end.

    `lbo_m[i]` is waypoint i's LBO. Skips every waypoint already reached (several at once
    when waypoints are denser than the distance moved), but stops at the block end.
    """
    end = int(geometry.block_end[i])
    while reached(geometry, i, x, y, lbo_m[i]):
        if i == end:
            return i, True
        i += 1
    return i, False
