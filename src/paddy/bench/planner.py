"""`paddy bench planner --json`: the tillage planner on the reference fields.

Per reference field and pattern (X, C), the default machine, with the default driving
angle and with the angle search: planning time (planning alone), n_h, n_i, w_o, predicted
time and distance per segment kind and group, ideal-following coverage and skipped area,
and `coverage_bound_pct`, the most any route could cover with the same outline margin
(`paddy.planning.reach`). Every plan is checked first (diagnostics, swept area outside the
levee, coverage >= 99 %); a wrong plan raises PaddyError before anything is printed. A plan
of headland rounds only (a field too small for inner tracks, `headland_only`) is reported
with its coverage and `meets_coverage_target` instead: on the 586.7 m2 trapezoid no route
can reach 99 % (its bound is 99.08 %: the implement centre 0.5 w inside the levee leaves
5.4 m2 in its corners and along its 108 m of levee out of reach).
"""

from __future__ import annotations

import argparse
import time

from paddy.coverage import CoverageRaster
from paddy.errors import PaddyError, PlanningError
from paddy.field import REFERENCE_FIELDS, reference_field
from paddy.machine import ROTARY, default_machine
from paddy.planning.diagnostics import check_route
from paddy.planning.reach import coverage_bound_pct
from paddy.planning.tillage import TillageConfig, TurnPattern, plan_tillage

MIN_COVERAGE_PCT = 99.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--fields",
        nargs="+",
        default=None,
        metavar="NAME",
        help=f"reference fields (default: all that plan; known: {', '.join(REFERENCE_FIELDS)})",
    )
    parser.add_argument("--no-search", action="store_true", help="skip the angle-search rows")
    parser.add_argument(
        "--repeat",
        type=int,
        default=3,
        help="plans per case; the fastest counts",
    )


def run(args: argparse.Namespace) -> list[dict]:
    names = args.fields or list(REFERENCE_FIELDS)
    machine = default_machine()
    implement, tractor = machine.implement(ROTARY), machine.tractor
    rows = []
    for name in names:
        field = reference_field(name)
        bound = coverage_bound_pct(
            field, tractor, implement, margin_m=TillageConfig().levee_margin_m
        )
        for search in (False,) if args.no_search else (False, True):
            for pattern in (TurnPattern.X, TurnPattern.C):
                config = TillageConfig(
                    implement=implement,
                    tractor=tractor,
                    pattern=pattern,
                    search_driving_angle=search,
                )
                try:
                    route, plan_ms = _plan(field, config, max(1, args.repeat))
                except PlanningError as exc:
                    rows.append(
                        {
                            "field": name,
                            "pattern": pattern.value,
                            "angle_search": search,
                            "error": str(exc),
                        }
                    )
                    continue
                row = _row(name, field, route, plan_ms, implement, tractor, search)
                rows.append({**row, "coverage_bound_pct": round(bound, 3)})
    return rows


def _plan(field, config: TillageConfig, repeat: int):
    best = float("inf")
    route = None
    for _ in range(repeat):
        started = time.perf_counter()
        route = plan_tillage(field, config)
        best = min(best, 1000.0 * (time.perf_counter() - started))
        best = min(best, route.info["plan_ms"])
    return route, best


def _row(name, field, route, plan_ms, implement, tractor, search) -> dict:
    problems = check_route(field, route, tractor, implement)
    if problems:
        raise PaddyError(f"{name} {route.info['pattern']}: {problems[0].message}")
    raster = CoverageRaster(field)
    raster.sweep_route(route, implement)
    coverage = raster.report()
    if coverage.outside_m2 > 0.0:
        raise PaddyError(
            f"{name} {route.info['pattern']}: {coverage.outside_m2:.2f} m2 swept outside the levee"
        )
    headland_only = bool(route.info.get("headland_only"))
    if coverage.covered_pct < MIN_COVERAGE_PCT and not headland_only:
        raise PaddyError(
            f"{name} {route.info['pattern']}: coverage {coverage.covered_pct:.2f} % "
            f"< {MIN_COVERAGE_PCT} %"
        )
    info = route.info
    return {
        "field": name,
        "pattern": info["pattern"],
        "angle_search": search,
        "driving_angle_deg": info["driving_angle_deg"],
        "plan_ms": round(plan_ms, 2),
        "n_h": info["n_h"],
        "n_i": info["n_i"],
        "w_o_m": info["w_o_m"],
        "predicted_time_s": _groups(info["predicted_time_s"]),
        "predicted_distance_m": _groups(info["predicted_distance_m"]),
        "headland_only": headland_only,
        "meets_coverage_target": coverage.covered_pct >= MIN_COVERAGE_PCT,
        "coverage_pct": round(coverage.covered_pct, 3),
        "skipped_pct": round(coverage.skipped_pct, 3),
        "field_area_m2": info["field_area_m2"],
        "waypoints": len(route),
    }


def _groups(values: dict[str, float]) -> dict[str, float]:
    return {k: v for k, v in values.items() if v or k == "total"}
