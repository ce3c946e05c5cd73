"""`paddy simulate ROUTE_OR_FIELD [--soil wet] [--speed-kmh 4] [--seed 0] --out DIR`.

Drives a route with the tracker against the simulated tractor (`paddy.sim.scenario.simulate`)
and writes DIR/route.csv (the route followed), DIR/trajectory.csv (true state at 20 Hz,
`TRAJECTORY_COLUMNS`), DIR/metrics.json (coverage and boundary figures null without a
field; the files' frame under `frame`) and DIR/report.png. route.csv and trajectory.csv
share one frame: the field's projected coordinates, as `paddy plan` writes them, when the
field is known (a field planned here, or --field), else the route's local frame
(`paddy.sim.plots.write_run`). ROUTE_OR_FIELD is a route.csv
(`paddy plan` output; x/y as written there) or a field file / `default`, planned here as
tillage with the C pattern, or puddling with `--implement harrow`
(`paddy.planning.request.plan`), which also gives coverage and boundary figures. With
`--implement harrow` the run is the paddy drive harrow's, towed behind the rotary whose
centre a puddling route's x/y is: the route is taken at the harrow's centre (the same
rear-axle poses, `paddy.rig.towed_route`), which the tracker keeps on it, the outline
checks and the coverage (leveling) sweep with the wings as the route sets them; the
rotary's outline lies within the hull of the tractor's and the harrow's.

Each file appears whole or not at all, and a failed run leaves none of them in DIR
(`paddy.outputs.OutputFolder`). A route.csv is refused (exit 2) when `paddy.route.read_csv`
refuses it or when consecutive waypoints are more than `paddy.route.MAX_STEP_M` apart. Exit
status: 0 when the tracker finished the route inside the levee, `EXIT_RUN_FAILED` (3) when it
did not finish (SAFE_STOP, time limit) or the tractor or implement crossed the levee; the
files are written in both cases.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from paddy.errors import ConfigError, RouteError
from paddy.field import FIELD_SPEC_HELP, Field, load_field
from paddy.machine import ROTARY, Machine, load_machine
from paddy.outputs import OutputFolder
from paddy.planning.request import Operation, PlanRequest, plan
from paddy.planning.turns import STRAIGHT_STEP_M
from paddy.rig import towed_route
from paddy.route import KMH, MAX_STEP_M, Route, read_csv
from paddy.sim.scenario import SimConfig, simulate
from paddy.sim.sensors import GnssInsConfig
from paddy.sim.vehicle import SOILS, Soil, VehicleConfig
from paddy.tracking.tracker import TrackerConfig

EXIT_RUN_FAILED = 3
"""Exit status of a run that did not finish the route or crossed the levee."""
OUTPUTS = ("route.csv", "trajectory.csv", "metrics.json", "report.png")
"""Every file `paddy simulate` writes into --out (`paddy.sim.plots.write_run`)."""
OPERATIONS = {operation.implement: operation for operation in Operation}
"""--implement choices -> the operation a field is planned for (`Operation.implement`)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", metavar="ROUTE_OR_FIELD",
                        help=f"route.csv or a {FIELD_SPEC_HELP}")
    parser.add_argument("--field", default=None, metavar="FILE",
                        help="the field of a route.csv (for coverage and boundary figures)")
    parser.add_argument("--implement", choices=sorted(OPERATIONS), default="rotary",
                        help="implement the route is planned for (harrow: puddling, wings)")
    parser.add_argument(
        "--machine", type=Path, default=None, metavar="FILE",
        help="machine description (YAML; default: the TX853 of paddy/data/machine.yaml)",
    )
    parser.add_argument("--soil", choices=[s.value for s in Soil], default=Soil.WET.value)
    parser.add_argument("--speed-kmh", type=float, default=None, metavar="KMH",
                        help="work speed (hitch down; default: the route's, 4 km/h planned)")
    parser.add_argument("--turn-speed-kmh", type=float, default=2.0, metavar="KMH",
                        help="turn speed when planning a field")
    parser.add_argument("--lookahead", type=float, default=TrackerConfig.lookahead_m, metavar="M",
                        help="fixed look-ahead distance from the implement")
    parser.add_argument("--noiseless", action="store_true", help="perfect GNSS/INS")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise (>= 0)")
    parser.add_argument(
        "--out", type=Path, required=True, metavar="DIR",
        help=f"output folder, created if missing; the files this command writes "
             f"({', '.join(OUTPUTS)}) are removed from it first (not ROUTE_OR_FIELD itself), "
             f"and again if the run fails, so none are left from an earlier run; other files "
             f"stay",
    )


def run(args: argparse.Namespace) -> int:
    inputs = [p for p in (args.source, args.field) if p is not None and Path(p).is_file()]
    with OutputFolder(args.out, OUTPUTS, inputs=inputs) as out:
        if args.seed < 0:
            raise ConfigError(f"--seed must be >= 0, got {args.seed}")
        tracker_config = TrackerConfig(lookahead_m=args.lookahead, implement=args.implement)
        machine = load_machine(args.machine)
        operation = OPERATIONS[args.implement]
        route_field = None
        if args.field is not None:
            route_field = load_field(args.field)
        field, route = load_route(args.source, work_kmh=args.speed_kmh,
                                  turn_kmh=args.turn_speed_kmh, operation=operation,
                                  machine=machine, implement=args.implement, field=route_field)
        refuse_jumps(route, args.source)
        sensors = GnssInsConfig()
        sim_config = SimConfig(
            vehicle=VehicleConfig(soil=SOILS[Soil(args.soil)], machine=machine,
                                  implement=machine.implement(args.implement)),
            sensors=sensors.noiseless() if args.noiseless else sensors,
        )
        result = simulate(route, tracker_config=tracker_config, sim_config=sim_config,
                          seed=args.seed, field=field)
        metrics = {"source": args.source, "soil": args.soil, "seed": args.seed,
                   "lookahead_m": args.lookahead, **result.metrics()}
        from paddy.sim.plots import write_run  # matplotlib only when a run is drawn

        write_run(result, out.path, metrics, title=f"{Path(args.source).name}, {args.soil} soil",
                  georef=None if field is None else field.georef)
    covered = "" if metrics["skipped_pct"] is None else f", skipped {metrics['skipped_pct']:.2f} %"
    print(
        f"simulated {len(route)} waypoints in {metrics['time_s']:.0f} s "
        f"({metrics['final_state']}: {metrics['reason']}): lateral RMSE "
        f"{100 * metrics['lateral_rmse_m']:.1f} cm, heading RMSE "
        f"{metrics['heading_rmse_deg']:.2f} deg{covered}, "
        f"{metrics['realtime_factor']:.0f}x real time -> {args.out}"
    )
    failure = run_failure(metrics)
    if failure:
        print(f"paddy simulate: {failure}; files written to {args.out}", file=sys.stderr)
        return EXIT_RUN_FAILED
    return 0


def run_failure(metrics: dict) -> str | None:
    """Why the run counts as failed (`EXIT_RUN_FAILED`), or None: the tracker did not
    finish the route, or the outlines crossed the levee (`boundary_violations` > 0)."""
    problems = []
    if not metrics["finished"]:
        problems.append(f"the run ended in {metrics['final_state']} ({metrics['reason']})")
    if metrics["boundary_violations"]:
        problems.append(
            f"{metrics['boundary_violations']} boundary violations (up to "
            f"{100 * metrics['boundary_max_depth_m']:.1f} cm over the levee)"
        )
    return " and ".join(problems) or None


def refuse_jumps(route: Route, source: str) -> None:
    """Raise RouteError when consecutive waypoints are more than `MAX_STEP_M` apart."""
    jumps = route.jumps()
    if not jumps.size:
        return
    i = int(jumps[0])
    lengths = route.segment_lengths()
    raise RouteError(
        f"{source}: waypoint {i} is {lengths[i]:.1f} m from waypoint {i - 1} ({jumps.size} "
        f"such steps); planned routes step at most {STRAIGHT_STEP_M:g} m (on straights), this "
        f"one {float(np.median(lengths[1:])):.2f} m in the median, and more than "
        f"{MAX_STEP_M:g} m is no drive between two waypoints: a row is missing or a "
        f"coordinate is wrong"
    )


def load_route(
    source: str,
    *,
    work_kmh: float | None,
    turn_kmh: float,
    operation: Operation,
    machine: Machine,
    implement: str = ROTARY,
    field: Field | None = None,
) -> tuple[Field | None, Route]:
    """(field or None, route) for a route.csv, or a field planned on `machine` for
    `operation` (tillage with the C pattern, or puddling), taken at `implement`'s centre
    (`paddy.rig.towed_route`).

    A route.csv's x/y are taken in `field`'s projected frame when a field is given (as
    `paddy plan` writes them), else as the local frame.
    """
    if source.endswith(".csv"):
        route = read_csv(Path(source), georef=None if field is None else field.georef)
        if work_kmh is not None:
            route = with_work_speed(route, work_kmh * KMH)
        return field, towed_route(route, machine, implement)
    field = load_field(source)
    request = PlanRequest(
        operation=operation, pattern="C",
        work_speed_mps=(4.0 if work_kmh is None else work_kmh) * KMH,
        turn_speed_mps=turn_kmh * KMH,
    )
    return field, towed_route(plan(field, request, machine=machine), machine, implement)


def with_work_speed(route: Route, speed_mps: float) -> Route:
    """The route with every hitch-down waypoint's speed set to `speed_mps`."""
    return Route(tuple(
        dataclasses.replace(w, speed_mps=speed_mps) if w.hitch else w for w in route.waypoints
    ), dict(route.info))
