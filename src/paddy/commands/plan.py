"""`paddy plan FIELD --operation tillage --pattern C --out DIR`: plan a coverage route.

Writes DIR/route.csv (`paddy.route.CSV_COLUMNS`, ending in `# end rows=N`), DIR/route.geojson,
DIR/summary.json (planner facts, predicted time and distance per segment kind and group,
entry and exit included, the waypoint count, ideal-following coverage) and DIR/plan.png;
puddling adds DIR/traffic_puddling.png and DIR/traffic_leveling.png (`OUTPUTS`). Each file
appears whole or not at all, and a failed plan leaves none of them in DIR
(`paddy.outputs.OutputFolder`). FIELD is a field file (`paddy.field.read_field`) or `default`
(the embedded pentagon). Planning goes through `paddy.planning.request.plan`, the entry
point the planner service uses too, with the machine of --machine (default: the core's
TX853, `paddy.machine`).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from paddy.errors import ConfigError
from paddy.field import FIELD_SPEC_HELP, Field, load_field
from paddy.geo import output_frame, projected_crs
from paddy.machine import Implement, Machine, load_machine
from paddy.outputs import OutputFolder, write_text_atomic
from paddy.planning.request import Operation, PlanRequest, plan
from paddy.route import KMH, Route, SegmentKind, write_csv, write_geojson

DEFAULT_TIME_BUDGET_S = 120.0
"""Default of `--time-budget`: the 10 ha reference field plans in a few seconds."""
OUTPUTS = ("route.csv", "route.geojson", "summary.json", "plan.png",
           "traffic_puddling.png", "traffic_leveling.png")
"""Every file `paddy plan` writes into --out (the traffic maps for puddling only)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "field", metavar="FIELD", help=FIELD_SPEC_HELP
    )
    parser.add_argument("--operation", choices=[op.value for op in Operation], default="tillage")
    parser.add_argument("--pattern", choices=("X", "C"), default="C", help="headland-turn pattern")
    parser.add_argument(
        "--machine", type=Path, default=None, metavar="FILE",
        help="machine description (YAML; default: the TX853 of paddy/data/machine.yaml)",
    )
    parser.add_argument(
        "--implement", default="", metavar="NAME",
        help="the machine's implement to plan for (default: rotary for tillage, harrow "
             "for puddling)",
    )
    parser.add_argument(
        "--headland-passes",
        type=int,
        default=None,
        metavar="N",
        help="n_h (default: as few as the diagnostics allow)",
    )
    parser.add_argument(
        "--driving-angle",
        type=float,
        default=None,
        metavar="DEG",
        help="track direction, degrees CCW from east (default: longest edge)",
    )
    parser.add_argument(
        "--search-angle",
        action="store_true",
        help="search the driving angle that minimises predicted time",
    )
    parser.add_argument(
        "--overlap", type=float, default=0.1, metavar="M", help="initial overlap w_o-init"
    )
    parser.add_argument(
        "--shift-out", action="store_true",
        help="work the outermost passes at --levee-margin from the levee after reversing onto "
             "them at --levee-clearance (more coverage for ideal following; off for the "
             "closed loop)",
    )
    parser.add_argument(
        "--no-corner-clean-ups", action="store_true",
        help="leave the corner notches of the outermost round (shorter route, less coverage)",
    )
    parser.add_argument(
        "--levee-clearance", type=float, default=PlanRequest.levee_clearance_m, metavar="M",
        help="gap between the outermost pass's implement edge and the levee (default: what the "
             "tracker needs in the closed loop)",
    )
    parser.add_argument(
        "--levee-margin", type=float, default=PlanRequest.levee_margin_m, metavar="M",
        help="gap between the levee and tractor/implement in manoeuvres",
    )
    parser.add_argument("--work-speed", type=float, default=4.0, metavar="KMH")
    parser.add_argument("--turn-speed", type=float, default=2.0, metavar="KMH")
    parser.add_argument(
        "--entrance",
        type=float,
        nargs=2,
        default=None,
        metavar=("E", "N"),
        help="entrance on the levee (projected metres, or lon lat for GeoJSON)",
    )
    parser.add_argument("--crs", default=None,
                        help="projected CRS of a text field in metres, e.g. EPSG:5186")
    parser.add_argument(
        "--entry-exit",
        action="store_true",
        help="add the entry and exit paths from and back to the entrance",
    )
    parser.add_argument(
        "--sequence",
        choices=("ga", "gathering", "exact", "one_way"),
        default="",
        help="track order of puddling (default ga) and of tillage with the C pattern "
             "(default gathering)",
    )
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the genetic algorithm (>= 0)")
    parser.add_argument(
        "--time-budget", type=float, default=DEFAULT_TIME_BUDGET_S, metavar="S",
        help=f"stop planning with an error after S seconds (> 0; default "
             f"{DEFAULT_TIME_BUDGET_S:g})",
    )
    parser.add_argument("--w1", type=float, default=1.0, help="eq. 4.6 weight of d_start")
    parser.add_argument("--w2", type=float, default=1.0, help="eq. 4.6 weight of d_end")
    parser.add_argument(
        "--out", type=Path, required=True, metavar="DIR",
        help=f"output folder, created if missing; the files this command writes "
             f"({', '.join(OUTPUTS)}) are removed from it first, and again if the plan fails, "
             f"so none are left from an earlier run; other files stay",
    )


def run(args: argparse.Namespace) -> int:
    inputs = [args.field] if Path(args.field).is_file() else []
    with OutputFolder(args.out, OUTPUTS, inputs=inputs) as out:
        if args.seed < 0:
            raise ConfigError(f"--seed must be >= 0, got {args.seed}")
        field = _field(args)
        request = _request(args)
        machine = load_machine(args.machine)
        route = plan(field, request, machine=machine, time_budget_s=args.time_budget)
        implement = request.route_implement(machine)
        write_csv(route, out / "route.csv", implement=implement, georef=field.georef)
        write_geojson(route, out / "route.geojson", field.georef)
        summary = _summary(field, route, implement)
        if request.operation is Operation.PUDDLING:
            summary["traffic"] = _traffic_maps(field, route, request, machine, out)
        write_text_atomic(out / "summary.json", json.dumps(summary, indent=1))
        _plot(field, route, out / "plan.png", width_m=implement.width_m,
              overlap_m=request.overlap_init_m)
    print(
        f"planned {args.operation} of {field.name} ({summary['field_area_m2']:.1f} m2): "
        f"n_h {summary['n_h']}, n_i {summary['n_i']}, {len(route)} waypoints, "
        f"{summary['predicted_time_s']['total']:.0f} s{_entry_exit_text(summary)}, "
        f"coverage {summary['coverage_pct']:.2f} % -> {args.out}"
    )
    return 0


def _entry_exit_text(summary: dict) -> str:
    """' (entry 95 s / 53 m, exit 80 s / 44 m)' when the route has them, else ''."""
    time, distance = summary["predicted_time_s"], summary["predicted_distance_m"]
    parts = [f"{kind.value} {time[kind.value]:.0f} s / {distance[kind.value]:.0f} m"
             for kind in (SegmentKind.ENTRY, SegmentKind.EXIT) if distance[kind.value] > 0.0]
    return f" ({', '.join(parts)})" if parts else ""


def _field(args: argparse.Namespace) -> Field:
    """The field of FIELD, --crs and --entrance (`load_field`: messages quote the
    coordinates given, projected E/N or lon/lat)."""
    if args.crs is not None:
        projected_crs(args.crs)
    return load_field(args.field, crs=args.crs, entrance=args.entrance)

def _request(args: argparse.Namespace) -> PlanRequest:
    return PlanRequest(
        operation=args.operation,
        pattern=args.pattern,
        implement=args.implement,
        headland_passes=args.headland_passes,
        driving_angle_rad=None if args.driving_angle is None else math.radians(args.driving_angle),
        search_driving_angle=args.search_angle,
        overlap_init_m=args.overlap,
        overlap_min_m=min(0.07, args.overlap),
        work_speed_mps=args.work_speed * KMH,
        turn_speed_mps=args.turn_speed * KMH,
        levee_clearance_m=args.levee_clearance,
        levee_margin_m=args.levee_margin,
        entry_exit=args.entry_exit,
        corner_clean_ups=not args.no_corner_clean_ups,
        shift_out=args.shift_out,
        sequence=args.sequence,
        seed=args.seed,
        start_weight=args.w1,
        end_weight=args.w2,
    )


def _summary(field: Field, route: Route, implement: Implement) -> dict:
    from paddy.coverage import CoverageRaster

    raster = CoverageRaster(field)
    raster.sweep_route(route, implement)
    coverage = raster.report()
    return {
        **route.info,
        "field": field.name,
        "waypoints": len(route),
        "coverage_pct": round(coverage.covered_pct, 3),
        "skipped_pct": round(coverage.skipped_pct, 3),
        "skipped_m2": round(coverage.skipped_m2, 3),
        "outside_m2": round(coverage.outside_m2, 3),
        "frame": output_frame(field.georef),
        **({} if field.boundary_report is None else {"boundary": field.boundary_report.as_dict()}),
    }


def _traffic_maps(
    field: Field, route: Route, request: PlanRequest, machine: Machine, out: OutputFolder
) -> dict:
    """traffic_puddling.png / traffic_leveling.png and their coverage figures."""
    from paddy.planning.puddling import route_traffic
    from paddy.report import plot_traffic

    stats = {}
    for name, raster in route_traffic(field, route, request.puddling_config(machine)).items():
        plot_traffic(raster, out / f"traffic_{name}.png", title=f"{field.name}: {name}")
        stats[name] = raster.report().as_dict()
    return stats


def _plot(field: Field, route: Route, path: Path, *, width_m: float, overlap_m: float) -> None:
    from paddy.planning.headland import operating_limit_m
    from paddy.report import plot_plan

    plot_plan(field, route, path, operating_limit_m=operating_limit_m(width_m, overlap_m))
