"""`paddy bench entry-exit`: the chapter 5 simulation case on the pentagon (Figure 55).

The entrance is the pentagon's own (on edge 0). In the entrance-edge frame (along the edge
in its counter-clockwise direction, and into the field) the work route starts 15 m along
and 10 m in, and ends 20 m along and 15 m in. For each start-goal direction difference
(SGDDA: the angle counter-clockwise from the departure vector at the start to the arrival
vector at the goal) 0, 45, ..., 315 deg, the entry path (entrance -> start) and the exit
path (end -> entrance) are planned with and without the U-shaped obstacles.

Every figure is measured on the final drivable path (Dubins arcs of R for the rear axle
through the smoothed A* polyline): `arrival_heading_err_deg` is the angle between the
implement's motion over the last look-ahead length and the required heading,
`min_clearance_m` the smallest distance of the tractor and implement outlines to the levee
outside the entrance zone, `drive_ms` what turning the polyline into that path cost and
`wp_final` the waypoints of the route. `check_problems` counts what `check_entry_exit`
finds (rear-axle radius, yaw steps, outlines, search space).

A row is `ok` when the path's implement centre lies in the search space, the outlines stay
inside the levee (or the entrance gap), `check_entry_exit` finds nothing, it arrives
within 5 deg of the required heading and, with the U obstacles, CNS keeps at most 20 % of
the A* nodes. Any path outside the search space aborts the benchmark.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from paddy.errors import PlanningError
from paddy.field import reference_field
from paddy.planning.entry_exit.checks import check_entry_exit
from paddy.planning.entry_exit.config import EntryExitConfig, Pose2D
from paddy.planning.entry_exit.planner import entry_path, exit_path
from paddy.planning.entry_exit.space import entrance_poses

START_ALONG_IN_M = (15.0, 10.0)
"""Work-route start relative to the entrance: along the entrance edge, into the field."""
END_ALONG_IN_M = (20.0, 15.0)
"""Work-route end relative to the entrance."""
MAX_ARRIVAL_ERROR_DEG = 5.0
MAX_CNS_RATIO = 0.2
TARGET_MS = 500.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--field", default="pentagon", help="reference field with an entrance")
    parser.add_argument("--grid-m", type=float, default=0.1, help="grid size r, metres")
    parser.add_argument("--sgdda-step-deg", type=float, default=45.0,
                        help="step of the start-goal direction differences, degrees")


def run(args: argparse.Namespace) -> list[dict[str, Any]]:
    field = reference_field(args.field)
    inward, outward = entrance_poses(field)
    into = inward.direction
    along = np.array([into[1], -into[0]])  # the entrance edge's direction (interior on its left)
    entrance = np.array([field.entrance.x, field.entrance.y])
    start = entrance + START_ALONG_IN_M[0] * along + START_ALONG_IN_M[1] * into
    end = entrance + END_ALONG_IN_M[0] * along + END_ALONG_IN_M[1] * into
    rows = []
    for u_obstacles in (True, False):
        config = EntryExitConfig(grid_m=args.grid_m, u_obstacles=u_obstacles)
        for sgdda in np.arange(0.0, 360.0 - 1e-9, args.sgdda_step_deg):
            turn = math.radians(float(sgdda))
            for path in ("entry", "exit"):
                if path == "entry":
                    result = entry_path(field, Pose2D(*start, inward.yaw + turn), config)
                else:
                    result = exit_path(field, Pose2D(*end, outward.yaw - turn), config)
                if not result.inside:
                    raise PlanningError(
                        f"{path} path at SGDDA {sgdda:g} deg leaves the search space"
                    )
                stats = result.stats()
                ratio = result.wp_cns / result.wp_astar
                problems = check_entry_exit(field, result.route, config)
                rows.append({
                    "field": field.name, "path": path, "sgdda_deg": float(sgdda),
                    "u_obstacles": u_obstacles, "grid_m": config.grid_m, **stats,
                    "cns_ratio": round(ratio, 3), "within_target_ms": result.ms <= TARGET_MS,
                    "check_problems": len(problems),
                    "ok": bool(result.inside and result.body_inside and not problems
                               and stats["arrival_heading_err_deg"] <= MAX_ARRIVAL_ERROR_DEG
                               and (ratio <= MAX_CNS_RATIO or not u_obstacles)),
                })
    return rows
