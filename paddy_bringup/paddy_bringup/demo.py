"""The demo: plan the default field and drive it in the node graph, at a rate factor.

1. Starts the graph: the planner, and the lockstep loop (simulator, command watchdog,
   tracker) composed in one process (`sim_composed.launch.yaml`), or with `--processes`
   each node in its own (`sim.launch.yaml`).
2. Waits until the nodes see each other and their topics flow, and says so.
3. Asks the planner for the complete route (coverage, plus entry and exit when the field has
   an entrance), waits for the tracker to take it, and starts the tracker.
   Waits for the simulator to place the tractor at the route's start, and starts the same
   route driven in process with the same seed, for comparison, in a process of its own at
   the lowest CPU priority (`Comparison`).
4. The graph's recorder (`paddy_bag`, a process beside the lockstep loop) records every topic
   into the bag `--out`/bag/ (rosbag2, MCAP) while the tracker drives the route.
5. Stops the graph (SIGINT; every node must exit 0, the recorder closing the bag), reports
   from the bag (`paddy report`'s files in `--out`/report/), waits for the in-process run,
   and writes into `--out`: `route.csv`, `trajectory.csv` and `report.png` (the report's),
   `metrics.json` (`graph`: the report's metrics, `in_process`) and the nodes' `logs/`.
Both runs step the same `paddy.sim.plant.Plant` from the same seed, so their figures agree
(`paddy bench graph` shows both side by side). Ctrl-C or SIGTERM stops the graph and exits
with status 130, without a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import multiprocessing
import multiprocessing.pool
import os
import random
import shutil
import signal
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from paddy_bag.recorder_node import recorded_counts, status_name
from paddy_bridge.convert import field_to_msg, stamp_to_s
from paddy_bridge.node import RECORDED, executor_for, spin_for
from paddy_bringup.launcher import Graph, LaunchDescription, LaunchError, load, resolve
from paddy_msgs.msg import TrackingStatus
from paddy_msgs.srv import PlanCoverage
from paddy_tracker.tracker_node import TrackingProgress
from paddy_tracker.tracker_node import status_name as tracker_status_name
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from paddy.bag.report import REPORT_FILES, write_run_report
from paddy.bag.run import RecordedRun, read_run
from paddy.bench.graph import add_drive_arguments
from paddy.errors import PaddyError
from paddy.field import Field, load_field
from paddy.messages import route_from_msg, stamp_ns
from paddy.outputs import OutputFolder, atomic_path, write_text_atomic
from paddy.planning.request import Operation
from paddy.route import Route
from paddy.sim.scenario import (
    SimConfig,
    SimResult,
    simulate,
    start_state,
)
from paddy.sim.vehicle import SOILS, Soil, VehicleConfig, VehicleState
from paddy.tracking.records import TrackerState
from paddy.tracking.tracker import TrackerConfig

TOPICS = ("ins/odometry", "sim/joint_states", "tracking_status")
"""Topics that must flow before the demo plans."""
RECORDER = "recorder"
"""The graph's recorder node."""
RECORDED_FIRST = ("/sim/ground_truth", "/sim/joint_states", "/tracking_status")
"""Topics of the report that the recorder must be writing before the drive begins (the
latched ones, route, field and machine, reach it whenever it subscribes)."""
CHECK_S = 0.02
"""How often (wall clock) the demo's conditions are checked while its executor spins."""
START_TOLERANCE_M = 0.01
"""How near the route's start the ground truth must put the tractor before the drive."""
COMPARED = ("lateral_rmse_m", "lateral_max_m", "heading_rmse_deg", "skipped_pct",
            "boundary_violations", "time_s", "realtime_factor")
"""Figures printed side by side for the graph and the in-process run."""


def say(text: str) -> None:
    """Progress, on stderr: stdout stays free for what a caller prints (the bench's JSON)."""
    print(f"[demo] {text}", file=sys.stderr, flush=True)


class DemoClient(Node):
    """Talks to the graph like the tablet would, and follows the drive."""

    def __init__(self, nodes: Sequence[str]) -> None:
        super().__init__("paddy_demo")
        self.nodes = tuple(nodes)
        """The graph's nodes (those of the launch file)."""
        self.seen = dict.fromkeys(TOPICS, 0)
        self.status: TrackingStatus | None = None
        """The latest tracking status, until the drive starts."""
        self.progress: TrackingProgress | None = None
        """The tracker's progress as its latest /diagnostics said (the drive is followed by
        these, 1 Hz of its clock, not by tracking_status: one delivery fewer per period)."""
        self.latest_truth: bytes | None = None
        """The latest ground-truth sample (serialized Odometry), until the drive starts."""
        self._watching = [
            self.create_subscription(Odometry, "ins/odometry", self._on_odometry,
                                     qos_profile_sensor_data),
            self.create_subscription(JointState, "sim/joint_states", self._on_joints, RECORDED,
                                     raw=True),
        ]
        self._truth = self.create_subscription(Odometry, "sim/ground_truth", self._on_truth,
                                               RECORDED, raw=True)
        self._status = self.create_subscription(TrackingStatus, "tracking_status",
                                                self._on_status, RECORDED)
        self.recorded: dict[str, int] = {}
        """Messages the recorder has written per topic, as its /diagnostics last said."""
        self.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 50)
        self.planner = self.create_client(PlanCoverage, "plan_coverage")
        self.start = self.create_client(Trigger, "tracker/start")
        self._executor = executor_for(self.context)
        self._executor.add_node(self)

    # --- subscriptions -------------------------------------------------------------------

    def _on_odometry(self, _msg: Odometry) -> None:
        self.seen["ins/odometry"] += 1

    def _on_joints(self, _data: bytes) -> None:
        self.seen["sim/joint_states"] += 1

    def _on_status(self, msg: TrackingStatus) -> None:
        self.seen["tracking_status"] += 1
        self.status = msg

    def _on_truth(self, data: bytes) -> None:
        self.latest_truth = data

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == status_name(RECORDER):
                self.recorded = recorded_counts(status)
            elif status.name == tracker_status_name("tracker"):
                self.progress = TrackingProgress.from_status(status, stamp_to_s(msg.header.stamp))

    # --- waiting -------------------------------------------------------------------------

    def spin_until(self, condition: Callable[[], bool], timeout_s: float) -> bool:
        """Spin until `condition()` (checked every `CHECK_S`) or `timeout_s`; a Ctrl-C or
        SIGTERM meanwhile raises KeyboardInterrupt here, once the executor has returned
        (`INTERRUPT`)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not condition():
            with INTERRUPT.deferred():
                spin_for(self._executor, min(CHECK_S, max(deadline - time.monotonic(), 0.0)))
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

    def at_start(self, start: VehicleState) -> Callable[[], bool]:
        """A condition: the ground truth has put the tractor at `start` on two samples (in
        lockstep the second comes only after the tracker answered a pose from there)."""
        stamps: set[int] = set()

        def there() -> bool:
            if self.latest_truth is None:
                return False
            msg = deserialize_message(self.latest_truth, Odometry)
            position = msg.pose.pose.position
            if math.hypot(position.x - start.x, position.y - start.y) < START_TOLERANCE_M:
                stamps.add(stamp_ns(msg.header.stamp))
            return len(stamps) >= 2

        return there

    # --- the run -------------------------------------------------------------------------

    def wait_for_graph(self) -> None:
        if not self.spin_until(lambda: set(self.nodes) <= self.node_names(), 60.0):
            raise PaddyError(f"nodes missing: {sorted(set(self.nodes) - self.node_names())}")
        say(f"nodes see each other: {', '.join(sorted(self.node_names()))}")
        for node in self.nodes:
            self.spin_until(lambda node=node: bool(self.publishing(node)), 10.0)
            say(f"  {node:12s} publishes {', '.join(self.publishing(node))}")
        talking = self.spin_until(lambda: all(self.seen.values()), 30.0)
        if not talking or not self.planner.wait_for_service(timeout_sec=30.0):
            raise PaddyError(f"the graph is not talking: messages seen {self.seen}")
        say(f"graph talking: messages seen {self.seen}")
        for subscription in self._watching:  # seen: the recorder takes them from here on
            self.destroy_subscription(subscription)
        if RECORDER in self.nodes:
            def recording() -> bool:
                return all(self.recorded.get(topic, 0) for topic in RECORDED_FIRST)

            if not self.spin_until(recording, 30.0):
                raise PaddyError(f"the recorder is not recording {', '.join(RECORDED_FIRST)}: "
                                 f"it has written {self.recorded}")
            say(f"recorder writing {len(self.recorded)} topics")

    def plan(self, request: PlanCoverage.Request, sim_config: SimConfig) -> Route:
        response = self.call(self.planner, request)
        if not response.success:
            raise PaddyError(f"planner refused the field: {response.message}")
        say(f"planner: {response.message}")
        route = route_from_msg(response.route)
        def taken() -> bool:
            return self.in_state(TrackerState.READY) and self.status.waypoint_count == len(route)

        if not self.spin_until(taken, 30.0):
            raise PaddyError("the tracker did not take the route")
        if not self.spin_until(self.at_start(start_state(route, sim_config)), 30.0):
            raise PaddyError("the simulator did not place the tractor at the route's start")
        return route

    def enable_drivers(self) -> None:
        """Enable every driver that waits to be (`~/enable`, std_srvs/Trigger): as the
        operator does before the tractor may move (a driver's watchdog latches its safe
        state at start-up and whenever commands stop)."""
        services = dict(self.get_service_names_and_types())
        for node in self.nodes:
            name = f"/{node}/enable"
            if name not in services:
                continue
            response = self.call(self.create_client(Trigger, name), Trigger.Request())
            if not response.success:
                raise PaddyError(f"{node} could not be enabled: {response.message}")
            say(f"  {node}: {response.message}")

    def drive(self, route: Route, drive: Drive) -> float:
        """Start the tracker and follow it until the route ends; returns the wall time, s.

        The drive is given up when the tracker's waypoint has not moved on for `stall_s` of
        wall time, or after `timeout_s` (None: no limit): the graph runs in lockstep, so a
        slower machine takes longer but keeps progressing. With `max_time_s` it ends after
        that much simulated time.
        """
        self.enable_drivers()
        self.destroy_subscription(self._truth)  # at the start: the bag has the rest
        started = self.call(self.start, Trigger.Request())
        if not started.success:
            raise PaddyError(f"the tracker did not start: {started.message}")
        self.destroy_subscription(self._status)  # from here on the tracker's diagnostics
        began, reported, t0 = time.monotonic(), -1.0, stamp_to_s(self.status.header.stamp)
        moved, last_index = began, self.status.waypoint_index
        limit = math.inf if drive.max_time_s is None else drive.max_time_s

        def ended() -> bool:
            p = self.progress
            return p is not None and p.stamp_s > t0 and (
                p.state in (TrackerState.FINISHED, TrackerState.SAFE_STOP)
                or p.stamp_s - t0 > limit)

        while not ended():
            now = time.monotonic()
            index = last_index if self.progress is None else self.progress.waypoint_index
            if index != last_index:
                moved, last_index = now, index
            if now - moved > drive.stall_s or (drive.timeout_s is not None
                                               and now - began > drive.timeout_s):
                say(f"  giving up: waypoint {last_index} for {now - moved:.0f} s of wall time")
                break
            self.spin_until(ended, 2.0)
            if self.progress is None:
                continue
            progress = self.progress.waypoint_index / max(len(route) - 1, 1)
            if progress - reported >= 0.1 or ended():
                say(f"  waypoint {self.progress.waypoint_index:5d}/{len(route)} "
                    f"({100 * progress:3.0f} %), lateral error "
                    f"{self.progress.lateral_error_m:+.3f} m")
                reported = progress
        self.spin_until(lambda: False, 0.2)  # the last samples in flight
        return time.monotonic() - began


@dataclass(frozen=True, kw_only=True)
class Drive:
    """One field driven in the graph and, for comparison, in process."""

    field: Field
    logs: Path
    """Where the nodes' logs go."""
    bag: Path
    """Where the graph's recorder writes the bag (a folder that must not exist)."""
    operation: str = "tillage"
    pattern: str = "C"
    entry_exit: bool = True
    """Plan the entry and exit paths (where the field has an entrance)."""
    rate_factor: float = 1000.0
    """Most simulated seconds per wall-clock second (the lockstep graph runs slower)."""
    soil: Soil = Soil.WET
    seed: int = 0
    launch: str | None = None
    """A launch file of paddy_bringup to start the graph with instead of the simulator's
    (`composed`): hil.launch.yaml runs the drivers against emulated devices."""
    launch_args: Mapping[str, str] = dataclasses.field(default_factory=dict)
    """Launch arguments besides rate_factor, soil and seed."""
    stall_s: float = 120.0
    """Give up after this many wall-clock seconds without progress."""
    timeout_s: float | None = None
    """Wall-clock limit of the graph's drive (None: none)."""
    max_time_s: float | None = None
    """End both runs after this much simulated time (None: at the end of the route)."""
    composed: bool = True
    """Run the lockstep loop's nodes in one process (`sim_composed.launch.yaml`) rather than
    each node in its own (`sim.launch.yaml`)."""

    @property
    def launch_file(self) -> str:
        if self.launch is not None:
            return self.launch
        return "sim_composed.launch.yaml" if self.composed else "sim.launch.yaml"

    @property
    def mode(self) -> str:
        """How the graph runs, as the demo and the bench say it: composed or processes."""
        return "composed" if self.composed and self.launch is None else "processes"

    @property
    def vehicle(self) -> VehicleConfig:
        return dataclasses.replace(SimConfig().vehicle, soil=SOILS[self.soil])


def ros_nodes(description: LaunchDescription) -> list[str]:
    """The ROS nodes a launch description starts: its nodes' names, a container's own
    (`--nodes NAME ...`, `paddy_bringup.container`) in place of its process name."""
    names: list[str] = []
    for node in description.nodes:
        if (node.pkg, node.executable) == ("paddy_bringup", "container"):
            args = list(node.extra_args)
            names += args[args.index("--nodes") + 1:]
        else:
            names.append(node.name)
    return names


def graph_run(drive: Drive, on_route: Callable[[Route], None] | None = None) -> RecordedRun:
    """Steps 1-5 in the node graph; the run as its bag records it (`paddy.bag.run.read_run`),
    with the drive's wall time (the bag's log times are simulated). `on_route(route)` is
    called with the planned route before the drive begins."""
    description = load(resolve("paddy_bringup", drive.launch_file), {
        "rate_factor": f"{drive.rate_factor:g}", "soil": drive.soil.value,
        "seed": str(drive.seed), "record": "true", "bag": str(drive.bag), **drive.launch_args,
    })
    nodes = ros_nodes(description)
    domain = int(os.environ.get("ROS_DOMAIN_ID") or random.randint(1, 49))  # tests use 50..99
    drive.logs.mkdir(parents=True, exist_ok=True)
    say(f"starting {', '.join(nodes)} from {drive.launch_file} (ROS_DOMAIN_ID {domain}, "
        f"{drive.rate_factor:g}x real time)")
    graph = Graph(description, env={"ROS_DOMAIN_ID": str(domain)}, log_dir=drive.logs)
    codes: dict[str, int] = {}
    client: DemoClient | None = None
    try:
        rclpy.init(domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
        client = DemoClient(nodes)
        client.wait_for_graph()
        route = client.plan(PlanCoverage.Request(
            field=field_to_msg(drive.field), operation=drive.operation, pattern=drive.pattern,
            plan_entry_exit=drive.entry_exit and drive.field.entrance is not None,
            seed=drive.seed,
        ), dataclasses.replace(SimConfig(), vehicle=drive.vehicle))
        if on_route is not None:
            on_route(route)
        predicted = route.predicted()["time_s"]["total"]
        say(f"driving: {predicted:.0f} s of predicted field time, recorded into {drive.bag}")
        wall = client.drive(route, drive)
        final = client.progress
        say(f"tracker {final.state.name if final else 'silent'} "
            f"({final.reason if final and final.reason else 'ok'}) after {wall:.0f} s wall time")
    finally:
        if client is not None:
            client.destroy_node()
        rclpy.try_shutdown()
        codes = graph.stop()
        say(f"graph stopped; exit codes {codes}")
    if any(codes.values()):
        raise PaddyError(f"nodes exited with errors: {codes} (see {drive.logs})")

    def progress(read: int, total: int) -> None:
        say(f"  reading the bag: {read}/{total} messages ({100 * read / total:.0f} %)")

    say(f"reporting from the bag {drive.bag}")
    run = read_run(drive.bag, max_time_s=drive.max_time_s, progress=progress)
    # the bag logs simulated time: the drive's wall time is the demo's to tell
    return dataclasses.replace(run, result=dataclasses.replace(run.result, wall_s=wall))


class Comparison:
    """The in-process run of `in_process_run`, driven in a process of its own while the graph
    drives (`start`), at the lowest CPU priority (nice 19), so that the graph, which keeps
    about one core busy, loses next to nothing to it on two cores. Its realtime_factor is
    then that of a shared machine; `paddy bench graph` runs the two one after the other."""

    def __init__(self, drive: Drive) -> None:
        self._drive = drive
        self._pool: multiprocessing.pool.Pool | None = None
        self._metrics: multiprocessing.pool.AsyncResult | None = None

    def start(self, route: Route) -> None:
        say("driving the same route in process, same seed, for comparison (nice 19, meanwhile)")
        self._pool = multiprocessing.get_context("spawn").Pool(1, initializer=_low_priority)
        self._metrics = self._pool.apply_async(in_process_metrics, (self._drive, route))

    def metrics(self) -> dict:
        """The in-process run's metrics, once it has ended."""
        assert self._metrics is not None, "start() first"
        return self._metrics.get()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()


def _low_priority() -> None:
    """A comparison worker: nice 19; Ctrl-C is for the demo, which ends the worker."""
    os.nice(19)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def in_process_metrics(drive: Drive, route: Route) -> dict:
    return in_process_run(drive, route).metrics()


def in_process_run(drive: Drive, route: Route) -> SimResult:
    """The same route with the same seed and soil, driven by `paddy.sim.scenario.simulate`
    as the graph drives it (the tracker on the rotary's centre) and measured as its report
    measures it (at the operation's implement, `SimResult.measured_at`)."""
    sim_config = dataclasses.replace(SimConfig(), vehicle=drive.vehicle,
                                     max_time_s=drive.max_time_s)
    result = simulate(route, tracker_config=TrackerConfig(), seed=drive.seed, field=drive.field,
                      sim_config=sim_config)
    return result.measured_at(Operation(drive.operation).implement)


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.splitlines()[0])
    add_drive_arguments(parser)
    parser.add_argument("--no-entry-exit", action="store_true", help="coverage route only")
    parser.add_argument("--stall-s", type=float, default=120.0,
                        help="give up after this many wall-clock seconds without progress")
    parser.add_argument("--timeout-s", type=float, default=None,
                        help="wall-clock limit of the drive (default: none, see --stall-s)")
    parser.add_argument("--out", type=Path, default=Path("demo_out"))
    args = parser.parse_args(argv)
    limits = [("--stall-s", args.stall_s), ("--timeout-s", args.timeout_s),
              ("--max-time-s", args.max_time_s)]
    for flag, value in limits:
        if value is not None and not value > 0.0:
            parser.error(f"{flag} {value} must be > 0")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    INTERRUPT.install()  # Ctrl-C and SIGTERM: stop the graph, then leave
    try:
        drive = Drive(
            field=load_field(args.field), logs=args.out / "logs", bag=args.out / "bag",
            operation=args.operation, pattern=args.pattern, entry_exit=not args.no_entry_exit,
            rate_factor=args.rate_factor, soil=Soil(args.soil), seed=args.seed,
            stall_s=args.stall_s, timeout_s=args.timeout_s, max_time_s=args.max_time_s,
            composed=not args.processes,
        )
        shutil.rmtree(drive.bag, ignore_errors=True)  # the last demo's
        comparison = Comparison(drive)
        try:
            run = graph_run(drive, on_route=comparison.start)
            with OutputFolder(args.out / "report", REPORT_FILES) as report:
                graph = write_run_report(run, drive.bag, report.path)
            say(f"report from the bag in {args.out / 'report'}/")
            say("waiting for the in-process run")
            in_process = comparison.metrics()
        finally:
            comparison.close()
        write_outputs(args.out, {"graph": graph, "in_process": in_process})
    except (PaddyError, LaunchError) as exc:
        say(f"error: {exc}")
        return 1
    except KeyboardInterrupt:
        say("interrupted; the graph is stopped")
        return 130
    for key in COMPARED:
        g, p = graph[key], in_process[key]
        say(f"  {key:20s} graph {g:10.4g}   in process {p:10.4g}")
    finished = graph["finished"] or args.max_time_s is not None  # its time limit: ended
    say(f"outputs in {args.out}/ ({graph['final_state']}: {graph['reason']})")
    return 0 if finished else 1


class Interrupt:
    """Ctrl-C and SIGTERM as KeyboardInterrupt, deferred while the executor spins: raised
    inside a callback that rclpy's C++ executor called, it would surface as a RuntimeError."""

    def __init__(self) -> None:
        self._deferring = False
        self._pending = False

    def install(self) -> None:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    @contextlib.contextmanager
    def deferred(self) -> Iterator[None]:
        self._deferring = True
        try:
            yield
        finally:
            self._deferring = False
        if self._pending:
            raise KeyboardInterrupt

    def _on_signal(self, signum: int, frame: object) -> None:
        self._pending = True
        if not self._deferring:
            raise KeyboardInterrupt


INTERRUPT = Interrupt()
"""The demo's signal handling (`Interrupt`)."""


DEMO_FILES = ("route.csv", "trajectory.csv", "report.png")
"""The report's files the demo also puts in `--out` itself, beside its metrics.json."""


def write_outputs(out: Path, metrics: dict) -> None:
    """`out`/metrics.json (`graph`: the report's, `in_process`, and the report's `frame`),
    and the report's route.csv, trajectory.csv and report.png beside it, each whole or not at
    all."""
    report = out / "report"
    frame = json.loads((report / "metrics.json").read_text())["frame"]
    for name in DEMO_FILES:
        with atomic_path(out / name) as temp:
            shutil.copyfile(report / name, temp)
    write_text_atomic(out / "metrics.json", json.dumps({**metrics, "frame": frame}, indent=1))


if __name__ == "__main__":
    sys.exit(main())
