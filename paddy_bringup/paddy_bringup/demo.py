"""The demo: plan the default field and drive it in the node graph, at a rate factor.

1. Starts `sim.launch.yaml` (planner, simulator, command watchdog, tracker) as processes.
2. Waits until the nodes see each other and their topics flow, and says so.
3. Asks the planner for the complete route (coverage, plus entry and exit when the field has
   an entrance), waits for the tracker to take it, and starts the tracker.
4. Records the simulator's ground truth and the tracker's status until the route ends.
5. Stops the graph (SIGINT; every node must exit 0), drives the same route in process with
   the same seed for comparison, and writes into `--out`: `route.csv`, `trajectory.csv`,
   `metrics.json` (`graph` and `in_process`), `report.png` and the nodes' `logs/`.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import random
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from paddy_bridge.convert import field_to_msg, quaternion_to_yaw, route_from_msg, stamp_to_s
from paddy_bringup.launcher import Graph, LaunchError, load, resolve
from paddy_msgs.msg import TrackingStatus
from paddy_msgs.srv import PlanCoverage
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from paddy.errors import PaddyError
from paddy.field import FIELD_SPEC_HELP, Field, load_field
from paddy.route import Route
from paddy.sim.scenario import (
    TRAJECTORY_COLUMNS,
    SimConfig,
    SimResult,
    simulate,
)
from paddy.sim.vehicle import SOILS, Soil
from paddy.tracking.records import TrackerState
from paddy.tracking.tracker import TrackerConfig

NODES = ("planner", "simulator", "cmd_watchdog", "tracker")
"""The nodes of sim.launch.yaml."""
TOPICS = ("ins/odometry", "joint_states", "tracking_status")
"""Topics that must flow before the demo plans."""
COMPARED = ("lateral_rmse_m", "lateral_max_m", "heading_rmse_deg", "skipped_pct",
            "boundary_violations", "time_s", "realtime_factor")
"""Figures printed side by side for the graph and the in-process run."""


def say(text: str) -> None:
    print(f"[demo] {text}", flush=True)


class DemoClient(Node):
    """Talks to the graph like the tablet would, and records what the tractor did."""

    def __init__(self) -> None:
        super().__init__("paddy_demo")
        self.seen = dict.fromkeys(TOPICS, 0)
        self.joints: JointState | None = None
        self.status: TrackingStatus | None = None
        self.recording = False
        self.rows: list[tuple[float, ...]] = []
        self.create_subscription(Odometry, "ins/odometry", self._on_odometry,
                                 qos_profile_sensor_data)
        self.create_subscription(Odometry, "sim/ground_truth", self._on_truth, 100)
        self.create_subscription(JointState, "joint_states", self._on_joints, 100)
        self.create_subscription(TrackingStatus, "tracking_status", self._on_status, 100)
        self.planner = self.create_client(PlanCoverage, "plan_coverage")
        self.start = self.create_client(Trigger, "tracker/start")
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self)

    # --- subscriptions -------------------------------------------------------------------

    def _on_odometry(self, _msg: Odometry) -> None:
        self.seen["ins/odometry"] += 1

    def _on_joints(self, msg: JointState) -> None:
        self.seen["joint_states"] += 1
        self.joints = msg

    def _on_status(self, msg: TrackingStatus) -> None:
        self.seen["tracking_status"] += 1
        self.status = msg

    def _on_truth(self, msg: Odometry) -> None:
        """One trajectory row (TRAJECTORY_COLUMNS) per ground-truth sample while recording."""
        if not self.recording or self.joints is None or self.status is None:
            return
        steer, hitch, wings = self.joints.position
        pose, s = msg.pose.pose, self.status
        self.rows.append((
            stamp_to_s(msg.header.stamp), pose.position.x, pose.position.y,
            quaternion_to_yaw(pose.orientation), math.nan, math.nan, hitch, wings,
            msg.twist.twist.linear.x, steer, math.nan, math.nan, s.sideslip_front,
            s.sideslip_rear, s.waypoint_index, s.state, s.lateral_error, s.lookahead,
        ))

    # --- waiting -------------------------------------------------------------------------

    def spin_until(self, condition: Callable[[], bool], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not condition():
            self._executor.spin_once(timeout_sec=0.05)
        return condition()

    def call(self, client, request, timeout_s: float = 120.0):
        future = client.call_async(request)
        if not self.spin_until(future.done, timeout_s):
            raise PaddyError(f"no answer from {client.srv_name} within {timeout_s:.0f} s")
        return future.result()

    def publishing(self, node: str) -> list[str]:
        """Topics `node` publishes, as discovered so far (ROS internals left out)."""
        return sorted(t for t, _ in self.get_publisher_names_and_types_by_node(node, "/")
                      if t not in ("/rosout", "/parameter_events"))

    def node_names(self) -> set[str]:
        return {name for name, _namespace in self.get_node_names_and_namespaces()}

    def in_state(self, *states: TrackerState) -> bool:
        return self.status is not None and self.status.state in states

    # --- the run -------------------------------------------------------------------------

    def wait_for_graph(self) -> None:
        if not self.spin_until(lambda: set(NODES) <= self.node_names(), 60.0):
            raise PaddyError(f"nodes missing: {sorted(set(NODES) - self.node_names())}")
        say(f"nodes see each other: {', '.join(sorted(self.node_names()))}")
        for node in NODES:
            self.spin_until(lambda node=node: bool(self.publishing(node)), 10.0)
            say(f"  {node:12s} publishes {', '.join(self.publishing(node))}")
        talking = self.spin_until(lambda: all(self.seen.values()), 30.0)
        if not talking or not self.planner.wait_for_service(timeout_sec=30.0):
            raise PaddyError(f"the graph is not talking: messages seen {self.seen}")
        say(f"graph talking: messages seen {self.seen}")

    def plan(self, request: PlanCoverage.Request) -> Route:
        response = self.call(self.planner, request)
        if not response.success:
            raise PaddyError(f"planner refused the field: {response.message}")
        say(f"planner: {response.message}")
        route = route_from_msg(response.route)
        def taken() -> bool:
            return self.in_state(TrackerState.READY) and self.status.waypoint_count == len(route)

        if not self.spin_until(taken, 30.0):
            raise PaddyError("the tracker did not take the route")
        return route

    def drive(self, route: Route, stall_s: float, timeout_s: float | None) -> float:
        """Start the tracker and record until the route ends; returns the wall time, s.

        The drive is given up when the tracker's waypoint has not moved on for `stall_s` of
        wall time, or after `timeout_s` (None: no limit): the graph runs in lockstep, so a
        slower machine takes longer but keeps progressing.
        """
        self.spin_until(lambda: False, 0.5)  # the simulator places the tractor meanwhile
        self.recording = True
        started = self.call(self.start, Trigger.Request())
        if not started.success:
            raise PaddyError(f"the tracker did not start: {started.message}")
        began, reported = time.monotonic(), -1.0
        moved, last_index = began, self.status.waypoint_index

        def ended() -> bool:
            return self.in_state(TrackerState.FINISHED, TrackerState.SAFE_STOP)

        while not ended():
            now = time.monotonic()
            if self.status.waypoint_index != last_index:
                moved, last_index = now, self.status.waypoint_index
            if now - moved > stall_s or (timeout_s is not None and now - began > timeout_s):
                say(f"  giving up: waypoint {last_index} for {now - moved:.0f} s of wall time")
                break
            self.spin_until(ended, 2.0)
            progress = self.status.waypoint_index / max(len(route) - 1, 1)
            if progress - reported >= 0.1 or ended():
                say(f"  waypoint {self.status.waypoint_index:5d}/{len(route)} "
                    f"({100 * progress:3.0f} %), lateral error {self.status.lateral_error:+.3f} m")
                reported = progress
        self.recording = False
        return time.monotonic() - began


def graph_run(args: argparse.Namespace, field: Field, soil: Soil) -> SimResult:
    """Steps 1-5 in the node graph; the recorded run as a `SimResult`."""
    description = load(resolve("paddy_bringup", "sim.launch.yaml"), {
        "rate_factor": f"{args.rate_factor:g}", "soil": soil.value, "seed": str(args.seed),
    })
    domain = int(os.environ.get("ROS_DOMAIN_ID") or random.randint(1, 49))  # tests use 50..99
    logs = args.out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    say(f"starting {', '.join(NODES)} (ROS_DOMAIN_ID {domain}, {args.rate_factor:g}x real time)")
    graph = Graph(description, env={"ROS_DOMAIN_ID": str(domain)}, log_dir=logs)
    rclpy.init(domain_id=domain)
    client = DemoClient()
    try:
        client.wait_for_graph()
        route = client.plan(PlanCoverage.Request(
            field=field_to_msg(field), operation=args.operation, pattern=args.pattern,
            plan_entry_exit=entry_exit(args, field), seed=args.seed,
        ))
        predicted = route.predicted()["time_s"]["total"]
        say(f"driving: {predicted:.0f} s of predicted field time")
        wall = client.drive(route, args.stall_s, args.timeout_s)
        final = TrackerState(client.status.state)
        say(f"tracker {final.name} ({client.status.reason or 'ok'}) after {wall:.0f} s wall time")
    finally:
        client.destroy_node()
        rclpy.try_shutdown()
        codes = graph.stop()
        say(f"graph stopped; exit codes {codes}")
    if any(codes.values()):
        raise PaddyError(f"nodes exited with errors: {codes} (see {logs})")
    vehicle = dataclasses.replace(SimConfig().vehicle, soil=SOILS[soil])
    data = np.array(client.rows, dtype=float).reshape(-1, len(TRAJECTORY_COLUMNS))
    columns = {name: data[:, k] for k, name in enumerate(TRAJECTORY_COLUMNS)}
    offset = vehicle.implement.offset_m  # the implement is a rigid point behind the rear axle
    columns["impl_x"] = columns["x"] - offset * np.cos(columns["heading"])
    columns["impl_y"] = columns["y"] - offset * np.sin(columns["heading"])
    return SimResult(
        route=route, columns=columns, step_s=np.zeros(0), step_cpu_s=np.zeros(0), wall_s=wall,
        final_state=final,
        reason=client.status.reason, vehicle_config=vehicle, field=field,
    )


def entry_exit(args: argparse.Namespace, field: Field) -> bool:
    return field.entrance is not None and not args.no_entry_exit


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.splitlines()[0])
    parser.add_argument("--field", default="default", help=FIELD_SPEC_HELP)
    parser.add_argument("--operation", default="tillage", choices=("tillage", "puddling"))
    parser.add_argument("--pattern", default="C", choices=("X", "C"))
    parser.add_argument("--no-entry-exit", action="store_true", help="coverage route only")
    parser.add_argument("--rate-factor", type=float, default=50.0,
                        help="most simulated seconds per wall-clock second (the graph runs in "
                             "lockstep, so a slower machine slows the simulated time instead)")
    parser.add_argument("--soil", default=Soil.WET.value, choices=[s.value for s in Soil])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--stall-s", type=float, default=120.0,
                        help="give up after this many wall-clock seconds without progress")
    parser.add_argument("--timeout-s", type=float, default=None,
                        help="wall-clock limit of the drive (default: none, see --stall-s)")
    parser.add_argument("--out", type=Path, default=Path("demo_out"))
    args = parser.parse_args(argv)
    if not args.stall_s > 0.0 or (args.timeout_s is not None and not args.timeout_s > 0.0):
        parser.error(f"--stall-s {args.stall_s} and --timeout-s {args.timeout_s} must be > 0")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    soil = Soil(args.soil)
    try:
        field = load_field(args.field)
        graph = graph_run(args, field, soil)
        say("driving the same route in process, same seed, for comparison")
        in_process = simulate(
            graph.route, tracker_config=TrackerConfig(), seed=args.seed, field=field,
            sim_config=dataclasses.replace(SimConfig(), vehicle=graph.vehicle_config),
        )
    except (PaddyError, LaunchError) as exc:
        say(f"error: {exc}")
        return 1
    metrics = {"graph": graph.metrics(), "in_process": in_process.metrics()}
    write_outputs(args.out, graph, metrics, title=f"{field.name}: graph run, {soil.value} soil")
    for key in COMPARED:
        g, p = metrics["graph"][key], metrics["in_process"][key]
        say(f"  {key:20s} graph {g:10.4g}   in process {p:10.4g}")
    finished = metrics["graph"]["finished"]
    say(f"outputs in {args.out}/ ({'finished' if finished else 'NOT finished'})")
    return 0 if finished else 1


def write_outputs(out: Path, result: SimResult, metrics: dict, *, title: str) -> None:
    from paddy.sim.plots import write_run  # matplotlib only when drawing

    out.mkdir(parents=True, exist_ok=True)
    georef = result.field.georef if result.field is not None else None
    write_run(result, out, metrics, title=title, georef=georef)


if __name__ == "__main__":
    sys.exit(main())
