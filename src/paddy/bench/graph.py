"""`paddy bench graph --json`: the lockstep node graph against the in-process loop.

The demo's graph (planner, simulator in lockstep with /clock, command watchdog, tracker)
plans the field and drives it, by default with the lockstep loop composed in one process
(`sim_composed.launch.yaml`), with `--processes` each node in its own (`sim.launch.yaml`);
`graph_mode` says which (composed, processes). Then
`paddy.sim.scenario.simulate` drives the same route with the same seed and soil. One row:
both real-time factors (simulated seconds per wall-clock second of the drive) and their
`ratio` (graph / in process), and both runs' lateral RMSE and boundary violations, which
must agree (one plant serves both). Needs the colcon overlay (`scripts/env.sh`); rclpy and
the bringup package are imported only here. A graph that does not reach the end of its
route (or `--max-time-s`) raises PaddyError before anything is printed.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
from pathlib import Path

from paddy.bench import require_positive
from paddy.errors import PaddyError
from paddy.field import FIELD_SPEC_HELP, load_field
from paddy.route import Route
from paddy.sim.vehicle import Soil


def add_drive_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of a drive in the graph (`paddy_bringup.demo.Drive`), the demo's and this
    bench's alike."""
    parser.add_argument("--field", default="default", help=FIELD_SPEC_HELP)
    parser.add_argument("--operation", default="tillage", choices=("tillage", "puddling"))
    parser.add_argument("--pattern", default="C", choices=("X", "C"))
    parser.add_argument("--soil", default=Soil.WET.value, choices=[s.value for s in Soil])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rate-factor", type=float, default=1000.0,
                        help="most simulated seconds per wall-clock second (the graph runs in "
                             "lockstep, so a slower machine slows the simulated time instead)")
    parser.add_argument("--max-time-s", type=float, default=None, metavar="S",
                        help="end both runs after this much simulated time (default: the "
                             "whole route)")
    parser.add_argument("--processes", action="store_true",
                        help="each node of the graph in its own process (default: the "
                             "lockstep loop composed in one)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_drive_arguments(parser)


def run(args: argparse.Namespace) -> list[dict]:
    try:
        from paddy_bringup.demo import Drive, graph_run, in_process_run
    except ImportError as exc:
        raise PaddyError(
            f"the graph bench needs ROS 2 and the colcon overlay (run it under "
            f"scripts/env.sh): {exc}"
        ) from exc
    require_positive(args, "max_time_s")
    with tempfile.TemporaryDirectory(prefix="paddy-bench-graph-") as logs:
        drive = Drive(
            field=load_field(args.field), logs=Path(logs), bag=Path(logs) / "bag",
            operation=args.operation,
            pattern=args.pattern, rate_factor=args.rate_factor, soil=Soil(args.soil),
            seed=args.seed, max_time_s=args.max_time_s, composed=not args.processes,
        )
        # the in-process run drives the route as planned (the graph's result is measured at
        # the operation's implement: for puddling, the route moved back to the harrow)
        planned: list[Route] = []
        graph_result = graph_run(drive, on_route=planned.append).result
    graph = graph_result.metrics()
    if not graph["finished"] and args.max_time_s is None:
        raise PaddyError(f"the graph stopped before the end of the route: "
                         f"{graph['final_state']} ({graph['reason']})")
    in_process = in_process_run(drive, planned[0]).metrics()
    return [{
        "field": drive.field.name,
        "seed": args.seed,
        "soil": args.soil,
        "time_s": graph["time_s"],
        "graph_mode": drive.mode,
        "graph_realtime_factor": graph["realtime_factor"],
        "in_process_realtime_factor": in_process["realtime_factor"],
        "ratio": graph["realtime_factor"] / in_process["realtime_factor"],
        "graph_lateral_rmse_m": graph["lateral_rmse_m"],
        "in_process_lateral_rmse_m": in_process["lateral_rmse_m"],
        "graph_boundary_violations": graph["boundary_violations"],
        "in_process_boundary_violations": in_process["boundary_violations"],
        "machine": f"{platform.node()} ({platform.processor() or platform.machine()})",
    }]
