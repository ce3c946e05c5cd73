"""U-shaped virtual obstacles at the start and the goal (chapter 5, Figure 51).

They make A* leave the start and reach the goal along the required heading. Our reading of
the missing figure, for a pose E with heading u and buffer track E -> M of the look-ahead
length (M = E + L u at the start, M = E - L u at the goal):

* a **buffer-track corridor** E -> M, 1.5 cells either side of the axis, walled on both
  sides and closed behind E: the path can only enter or leave it at its mouth M;
* two **turning circles** of the minimum turning radius R tangent to the corridor at M
  (centres M +- (R + half corridor) n), polygons through arc points every 45 deg: a tractor
  reaching M with heading u must have come round one of them, so A*'s shortest path hugs
  their arcs, a curve of about radius R.

A work route that starts or ends close to the levee often leaves no room for one
(`TooNarrowError`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon

from paddy.errors import PlanningError
from paddy.planning.entry_exit.config import EntryExitConfig, Pose2D
from paddy.planning.entry_exit.space import strip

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


class UObstacle(NamedTuple):
    """The U-shaped obstacle at one end of a path (Figure 51) and its buffer track."""

    obstacle: Polygon | MultiPolygon
    """Walls, cap and turning circles, the corridor cut out."""
    corridor: Polygon
    track: LineString
    """The buffer track from the pose to the mouth."""
    mouth: np.ndarray
    """M: where the buffer track meets the turning circles."""


def u_obstacle(pose: Pose2D, *, arrive: bool, config: EntryExitConfig) -> UObstacle:
    """U-shaped obstacle at `pose` (Figure 51): corridor E -> M, walls, cap behind E, and
    two turning circles of radius R tangent to the corridor at M (arc points every 45 deg)."""
    r, radius = config.grid_m, config.min_turn_radius_m
    half = CORRIDOR_HALF_CELLS * r
    wall = WALL_CELLS * r
    e = pose.xy
    d = -pose.direction if arrive else pose.direction  # from E towards the mouth
    mouth = e + config.lookahead_m * d
    normal = np.array([-d[1], d[0]])
    corridor = strip(e - r * d, mouth, half)
    box = strip(e - (r + wall) * d, mouth, half + wall)
    circles = []
    for side in (1.0, -1.0):
        centre = mouth + side * (radius + half) * normal
        towards_axis = math.atan2(-side * normal[1], -side * normal[0])
        angles = towards_axis + ARC_STEP_RAD * np.arange(round(2 * math.pi / ARC_STEP_RAD))
        circles.append(Polygon(centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])))
    obstacle = shapely.union_all([box, *circles]).difference(corridor)
    return UObstacle(obstacle, corridor, LineString([e, mouth]), mouth)


def check_u_fits(space: Polygon | MultiPolygon, start: tuple[Pose2D, UObstacle | None],
                  goal: tuple[Pose2D, UObstacle | None], config: EntryExitConfig) -> None:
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


def between_corridors(nodes: np.ndarray, start_u: UObstacle | None,
                       goal_u: UObstacle | None) -> np.ndarray:
    """The A* nodes between leaving the start corridor and entering the goal corridor (all
    of them at an end without U obstacle)."""
    first, last = 0, len(nodes) - 1
    if start_u is not None:
        first = int(np.argmin(shapely.contains_xy(start_u.corridor, nodes[:, 0], nodes[:, 1])))
    if goal_u is not None:
        in_goal = shapely.contains_xy(goal_u.corridor, nodes[:, 0], nodes[:, 1])
        last -= int(np.argmin(in_goal[::-1]))
    return nodes[first:last + 1]
