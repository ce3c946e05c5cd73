"""`paddy simulate ROUTE_OR_FIELD [--soil wet] [--speed-kmh 4] [--seed 0] --out DIR`.

Drives a route with the tracker against the simulated tractor (`paddy.sim.scenario.simulate`)
and writes DIR/route.csv (the route followed; x/y projected like `paddy plan` writes them
when the field is known), DIR/trajectory.csv (true state at 20 Hz,
`TRAJECTORY_COLUMNS`), DIR/metrics.json (coverage and boundary figures null without a
field) and DIR/report.png. ROUTE_OR_FIELD is a route.csv
(`paddy plan` output; x/y as written there) or a field file / `default`, planned here as
tillage with the C pattern, or puddling with `--implement harrow`
(`paddy.planning.request.plan`), which also gives coverage and boundary figures.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from paddy.errors import ConfigError
from paddy.field import FIELD_SPEC_HELP, Field, load_field
from paddy.planning.puddling import PuddlingConfig, winged_rotary
from paddy.route import KMH, Route, read_csv
from paddy.sim.scenario import SimConfig, simulate
from paddy.sim.sensors import GnssInsConfig
from paddy.sim.vehicle import SOILS, Soil, VehicleConfig
from paddy.tracking.tracker import TrackerConfig
from paddy.vehicle import ROTARY_CULTIVATOR

IMPLEMENTS = {"rotary": ROTARY_CULTIVATOR, "harrow": winged_rotary(PuddlingConfig())}
"""--implement choices: the tillage rotary cultivator; for puddling, the point the puddling
route follows (the rotary's centre) with the harrow's unfolded wings as its span."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", metavar="ROUTE_OR_FIELD",
                        help=f"route.csv or a {FIELD_SPEC_HELP}")
    parser.add_argument("--field", default=None, metavar="FILE",
                        help="the field of a route.csv (for coverage and boundary figures)")
    parser.add_argument("--implement", choices=sorted(IMPLEMENTS), default="rotary",
                        help="implement the route is planned for (harrow: puddling, wings)")
    parser.add_argument("--soil", choices=[s.value for s in Soil], default=Soil.WET.value)
    parser.add_argument("--speed-kmh", type=float, default=None, metavar="KMH",
                        help="work speed (hitch down; default: the route's, 4 km/h planned)")
    parser.add_argument("--turn-speed-kmh", type=float, default=2.0, metavar="KMH",
                        help="turn speed when planning a field")
    parser.add_argument("--lookahead", type=float, default=TrackerConfig.lookahead_m, metavar="M",
                        help="fixed look-ahead distance from the implement")
    parser.add_argument("--noiseless", action="store_true", help="perfect GNSS/INS")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True, metavar="DIR")


def run(args: argparse.Namespace) -> int:
    tracker_config = TrackerConfig(lookahead_m=args.lookahead,
                                   implement=IMPLEMENTS[args.implement])
    route_field = None
    if args.field is not None:
        route_field = load_field(args.field)
    field, route = load_route(args.source, work_kmh=args.speed_kmh, turn_kmh=args.turn_speed_kmh,
                              config=tracker_config, field=route_field)
    sensors = GnssInsConfig()
    sim_config = SimConfig(
        vehicle=VehicleConfig(soil=SOILS[Soil(args.soil)], implement=tracker_config.implement),
        sensors=sensors.noiseless() if args.noiseless else sensors,
    )
    out: Path = args.out
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create output folder {out}: {exc.strerror or exc}") from exc
    result = simulate(route, tracker_config=tracker_config, sim_config=sim_config,
                      seed=args.seed, field=field)
    metrics = {"source": args.source, "soil": args.soil, "seed": args.seed,
               "lookahead_m": args.lookahead, **result.metrics()}
    from paddy.sim.plots import write_run  # matplotlib only when a run is drawn

    write_run(result, out, metrics, title=f"{Path(args.source).name}, {args.soil} soil",
              georef=None if field is None else field.georef)
    covered = "" if metrics["skipped_pct"] is None else f", skipped {metrics['skipped_pct']:.2f} %"
    print(
        f"simulated {len(route)} waypoints in {metrics['time_s']:.0f} s "
        f"({metrics['final_state']}: {metrics['reason']}): lateral RMSE "
        f"{100 * metrics['lateral_rmse_m']:.1f} cm, heading RMSE "
        f"{metrics['heading_rmse_deg']:.2f} deg{covered}, "
        f"{metrics['realtime_factor']:.0f}x real time -> {out}"
    )
    return 0


def load_route(
    source: str,
    *,
    work_kmh: float | None,
    turn_kmh: float,
    config: TrackerConfig,
    field: Field | None = None,
) -> tuple[Field | None, Route]:
    """(field or None, route) for a route.csv, or a field planned for the implement: C-pattern
    tillage for the rotary cultivator, puddling for an implement with wings.

    A route.csv's x/y are taken in `field`'s projected frame when a field is given (as
    `paddy plan` writes them), else as the local frame.
    """
    if source.endswith(".csv"):
        route = read_csv(Path(source), georef=None if field is None else field.georef)
        return field, route if work_kmh is None else with_work_speed(route, work_kmh * KMH)
    from paddy.planning.request import Operation, PlanRequest, plan

    field = load_field(source)
    wings = config.implement.wings_width_m is not None
    request = PlanRequest(
        operation=Operation.PUDDLING if wings else Operation.TILLAGE, pattern="C",
        implement_width_m=config.implement.width_m,
        min_turn_radius_m=config.tractor.min_turn_radius_m,
        work_speed_mps=(4.0 if work_kmh is None else work_kmh) * KMH,
        turn_speed_mps=turn_kmh * KMH,
    )
    return field, plan(field, request)


def with_work_speed(route: Route, speed_mps: float) -> Route:
    """The route with every hitch-down waypoint's speed set to `speed_mps`."""
    return Route(tuple(
        dataclasses.replace(w, speed_mps=speed_mps) if w.hitch else w for w in route.waypoints
    ), dict(route.info))
