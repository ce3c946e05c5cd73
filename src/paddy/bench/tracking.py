"""`paddy bench tracking --json`: the tracker against the simulator on the reference fields.

Per reference field (default: the dissertation's three), a C-pattern tillage plan (2.2 m
rotary, R 4 m, turns 2 km/h) is driven in the simulator with RTK noise on, in four
conditions: work 4 km/h on wet soil (the reference), 2 km/h on wet soil, 4 and 2 km/h on dry
soil.
Each row is `SimResult.metrics()` plus field, speed_kmh, soil and `targets` (issue 6: lateral
RMSE on straight work segments <= 5 cm, heading RMSE <= 1.3 deg, skipped <= 1.5 %, no
boundary violation, >= 100x real time, tracker step p99 < 2 ms on CPU and on wall time, each
labelled in `step_clocks`). A run that does not reach
the end of its route raises PaddyError before anything is printed.
"""

from __future__ import annotations

import argparse
import platform

from paddy.errors import PaddyError, PlanningError
from paddy.field import reference_field
from paddy.planning.request import Operation, PlanRequest, plan
from paddy.route import KMH
from paddy.sim.scenario import SimConfig, simulate
from paddy.sim.vehicle import SOILS, Soil, VehicleConfig
from paddy.tracking.tracker import TrackerConfig

FIELDS = ("triangle", "quadrilateral", "pentagon")
"""The three fields of the dissertation's tillage tests (Table 12)."""
CONDITIONS = ((4.0, Soil.WET), (2.0, Soil.WET), (4.0, Soil.DRY), (2.0, Soil.DRY))
"""(work speed km/h, soil): the reference condition first."""
TARGETS = {
    "lateral_rmse_m": ("<=", 0.05),
    "heading_rmse_deg": ("<=", 1.3),
    "skipped_pct": ("<=", 1.5),
    "boundary_violations": ("<=", 0),
    "realtime_factor": (">=", 100.0),
    "step_cpu_p99_ms": ("<", 2.0),
    "step_wall_p99_ms": ("<", 2.0),
}
"""The step-time target is checked on both clocks: CPU time is the tracker's own cost, wall
time adds whatever preempted the process (on a shared machine it can miss on load alone)."""
STEP_CLOCKS = {
    "step_p99_ms": "wall clock (time.perf_counter), includes preemption; = step_wall_p99_ms",
    "step_wall_p99_ms": "wall clock (time.perf_counter), includes preemption",
    "step_cpu_p99_ms": "CPU time of the tracker thread (time.thread_time)",
}
"""What each step-time figure measures; printed with every row as `step_clocks`."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fields", nargs="+", default=list(FIELDS), metavar="NAME",
                        help="reference fields (default: triangle quadrilateral pentagon)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lookahead", type=float, default=TrackerConfig.lookahead_m,
                        metavar="M", help="fixed look-ahead distance from the implement")


def run(args: argparse.Namespace) -> list[dict]:
    tracker_config = TrackerConfig(lookahead_m=args.lookahead)
    rows = []
    for name in args.fields:
        field = reference_field(name)
        for speed_kmh, soil in CONDITIONS:
            request = PlanRequest(operation=Operation.TILLAGE, pattern="C",
                                  work_speed_mps=speed_kmh * KMH, turn_speed_mps=2.0 * KMH)
            try:
                route = plan(field, request)
            except PlanningError as exc:
                rows.append({"field": name, "speed_kmh": speed_kmh, "soil": soil.value,
                             "error": str(exc)})
                continue
            sim_config = SimConfig(vehicle=VehicleConfig(soil=SOILS[soil]))
            result = simulate(route, tracker_config=tracker_config, sim_config=sim_config,
                              seed=args.seed, field=field)
            metrics = result.metrics()
            if not metrics["finished"]:
                raise PaddyError(
                    f"{name} at {speed_kmh:g} km/h on {soil.value} soil stopped before the end "
                    f"of the route: {metrics['final_state']} ({metrics['reason']})"
                )
            rows.append({"field": name, "speed_kmh": speed_kmh, "soil": soil.value,
                         **_rounded(metrics), "step_clocks": STEP_CLOCKS,
                         "targets": _targets(metrics),
                         "machine": platform.node()})
    return rows


def _targets(metrics: dict) -> dict[str, bool]:
    checks = {"<=": float.__le__, ">=": float.__ge__, "<": float.__lt__}
    return {key: checks[op](float(metrics[key]), float(limit))
            for key, (op, limit) in TARGETS.items() if key in metrics}


def _rounded(metrics: dict) -> dict:
    return {k: round(v, 5) if isinstance(v, float) else v for k, v in metrics.items()}
