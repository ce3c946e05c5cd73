"""The closed loop in process: the tracker drives the simulated tractor along a route.

Each sensor period (20 Hz) the GNSS/INS measures the true pose; `latency_s` later the sample
reaches the tracker, whose command the vehicle takes from that instant. The tracker runs every
period even when no new sample arrived (a dropout), so that it sees the pose go stale, as the
ROS node's timer does. Nothing is written to disk; `SimResult` holds the true trajectory and
`SimResult.metrics()` the figures of issue 6 (eqs. 3.9-3.12, coverage, boundary).
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely

from paddy.errors import ConfigError
from paddy.field import Field
from paddy.geo import Georeference
from paddy.geometry.frames import centre_from_rear_axle, place
from paddy.machine import ROTARY, default_machine
from paddy.outputs import atomic_open
from paddy.rig import body_points, rig_reach_m, towed_route
from paddy.route import KMH, Route, SegmentKind, Waypoint
from paddy.signals import PoseSample
from paddy.sim.plant import Plant, period_steps
from paddy.sim.sensors import GnssInsConfig
from paddy.sim.vehicle import VehicleConfig, VehicleState
from paddy.tracking.geometry import RouteGeometry, segment_errors, travel_yaw
from paddy.tracking.records import TrackerState, TrackerStatus
from paddy.tracking.tracker import Tracker, TrackerConfig

if TYPE_CHECKING:
    from paddy.coverage import CoverageRaster

WORK_KINDS = (SegmentKind.INNER_TRACK, SegmentKind.HEADLAND_PASS)
"""Straight work segments: where the lateral and heading RMSE are taken (with the hitch down)."""

TRAJECTORY_COLUMNS = (
    "t",
    "x",
    "y",
    "heading",
    "impl_x",
    "impl_y",
    "hitch",
    "wings",
    "speed",
    "steer",
    "sideslip_front",
    "sideslip_rear",
    "est_sideslip_front",
    "est_sideslip_rear",
    "waypoint",
    "state",
    "lateral_error",
    "lookahead",
)
"""trajectory.csv header: true state (SI) then what the tracker reported. x/y and
impl_x/impl_y are in route.csv's frame (`write_trajectory_csv`)."""


FIELD_METRICS = ("covered_pct", "skipped_pct", "overlapped_m2", "outside_m2",
                 "boundary_violations", "boundary_max_depth_m", "traffic")
"""Metrics that need the field; None when the run has none."""
STOP_SPEED_MPS = 0.05
"""Below this true speed (magnitude) the tractor stands still."""
MIN_STOP_S = 2.0
"""A stand this long or longer while following is a stop; the stand at a cusp (the
direction change of a reversing manoeuvre, about 1.2 s below `STOP_SPEED_MPS`) is none."""


@dataclass(frozen=True)
class TrackingErrors:
    """The implement's errors against the segment the tracker was on, at every sample taken
    while FOLLOWING (eqs. 3.9-3.10)."""

    rows: np.ndarray
    """Their row numbers in the trajectory."""
    kind: tuple[SegmentKind, ...]
    """The kind of each one's segment."""
    work: np.ndarray
    """Whether each one is on a straight work segment with the hitch down (`WORK_KINDS`)."""
    lateral_m: np.ndarray
    """Lateral error, m, right of travel positive."""
    heading_rad: np.ndarray
    """Heading error, rad."""


@dataclass(frozen=True, kw_only=True)
class SimConfig:
    """The simulated world and how the run starts and ends."""

    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    sensors: GnssInsConfig = field(default_factory=GnssInsConfig)
    start_lateral_m: float = field(default=0.0, metadata={"range": (-5.0, 5.0)})
    """Implement start offset from waypoint 0, right of travel positive."""
    start_heading_rad: float = field(default=0.0, metadata={"range": (-1.6, 1.6)})
    """Start heading error, right of travel positive (eq. 3.10)."""
    max_time_s: float | None = None
    """End the run here; None: 2 x the route's predicted time + 120 s."""
    settle_after_stop_s: float = field(default=3.0, metadata={"range": (0.0, 60.0)})
    """Keep simulating this long after a safe stop, then end the run."""

    def __post_init__(self) -> None:
        period_steps(self.vehicle, self.sensors)
        if self.max_time_s is not None and not self.max_time_s > 0.0:
            raise ConfigError(f"max_time_s must be positive, got {self.max_time_s!r}")


@dataclass(frozen=True, eq=False)
class SimResult:
    """The true trajectory at the sensor rate, plus what the tracker said (arrays, SI)."""

    route: Route
    columns: dict[str, np.ndarray]
    """One array per `TRAJECTORY_COLUMNS` name."""
    step_s: np.ndarray
    """Wall time of each tracker step, s (includes preemption by other processes)."""
    step_cpu_s: np.ndarray
    """CPU time of each tracker step, s (this thread only)."""
    wall_s: float
    final_state: TrackerState
    reason: str
    vehicle_config: VehicleConfig
    field: Field | None = None

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self.__dict__["columns"][name]
        except KeyError:
            raise AttributeError(name) from None

    def measured_at(self, implement: str) -> SimResult:
        """This drive of a planned route (the rotary cultivator's centre, the implement this
        result records) measured at the centre of the machine's `implement` on the same
        hitch, as a graph's report measures it: its centres from the rear-axle poses, the
        route moved back to it (`paddy.rig.towed_route`). The drive itself is unchanged."""
        recorded = self.vehicle_config.implement.name
        if recorded != ROTARY:
            raise ConfigError(f"a run recorded at the {recorded}'s centre cannot be measured "
                              f"at another implement's; run it at the {ROTARY}'s")
        if implement == recorded:
            return self
        machine = self.vehicle_config.machine
        part = machine.implement(implement)
        c = self.columns
        impl_x, impl_y = centre_from_rear_axle(c["x"], c["y"], c["heading"], part.offset_m)
        return replace(self, route=towed_route(self.route, machine, implement),
                       columns={**c, "impl_x": impl_x, "impl_y": impl_y},
                       vehicle_config=replace(self.vehicle_config, implement=part))

    def work_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Implement lateral (m) and heading (rad) errors on straight work segments (eq. 3.9)."""
        errors = self.tracking_errors()
        return errors.lateral_m[errors.work], errors.heading_rad[errors.work]

    def tracking_errors(self) -> TrackingErrors:
        """The implement's errors at every sample taken while FOLLOWING, against the segment
        the tracker was on (the waypoint it reported, `RouteGeometry.error_segment`)."""
        geometry = RouteGeometry.of(self.route)
        index = geometry.error_segment[self.columns["waypoint"].astype(int)]
        rows = np.flatnonzero(self.columns["state"] == TrackerState.FOLLOWING)
        index = index[rows]
        waypoints = self.route.waypoints
        work = np.array([w.kind in WORK_KINDS and w.hitch for w in waypoints], dtype=bool)
        xy = self.route.xy
        reverse = self.route.column("reverse").astype(bool)[index]
        yaw = travel_yaw(self.columns["heading"][rows], reverse)
        lateral, heading = segment_errors(
            xy[index - 1], xy[index], self.columns["impl_x"][rows], self.columns["impl_y"][rows],
            yaw,
        )
        return TrackingErrors(rows=rows, kind=tuple(waypoints[i].kind for i in index),
                              work=work[index], lateral_m=lateral, heading_rad=heading)

    def errors_by_kind(self) -> dict[str, dict[str, float | int]]:
        """Per segment kind driven while FOLLOWING (hitch up or down): the implement's lateral
        and heading RMSE (eqs. 3.9-3.10) and the number of samples."""
        errors = self.tracking_errors()
        kinds = np.array([k.value for k in errors.kind], dtype=object)
        out: dict[str, dict[str, float | int]] = {}
        for kind in SegmentKind:
            mask = kinds == kind.value
            if mask.any():
                out[kind.value] = {
                    "lateral_rmse_m": _rmse(errors.lateral_m[mask]),
                    "heading_rmse_deg": math.degrees(_rmse(errors.heading_rad[mask])),
                    "samples": int(np.count_nonzero(mask)),
                }
        return out

    def stops(self) -> list[tuple[float, float]]:
        """(start t, duration s) of each stop while FOLLOWING: true speed below
        `STOP_SPEED_MPS` over `MIN_STOP_S` or longer (first to last sample standing)."""
        c = self.columns
        standing = (np.abs(c["speed"]) < STOP_SPEED_MPS) & (c["state"] == TrackerState.FOLLOWING)
        edges = np.diff(np.concatenate([[0], standing.astype(np.int8), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
        t = c["t"]
        return [(float(t[a]), float(t[b] - t[a])) for a, b in zip(starts, ends, strict=True)
                if t[b] - t[a] >= MIN_STOP_S]

    def metrics(self) -> dict[str, Any]:
        """Figures of the run: tracking RMSE/max (eqs. 3.9-3.10), time, efficiency, coverage.

        Tracker step times come on two clocks: `step_p99_ms` = `step_wall_p99_ms` and
        `step_mean_ms` are wall-clock (they include the process being preempted on a busy
        machine), `step_cpu_p99_ms` and `step_cpu_mean_ms` the CPU time of the tracker's
        thread (the tracker's own cost).
        """
        c = self.columns
        lateral, heading = self.work_errors()
        t = c["t"]
        duration = float(t[-1] - t[0]) if len(t) > 1 else 0.0
        step = np.hypot(np.diff(c["x"]), np.diff(c["y"]))
        working = c["hitch"][1:].astype(bool)
        dt = np.diff(t)
        stops = self.stops()
        out: dict[str, Any] = {
            "lateral_rmse_m": _rmse(lateral),
            "lateral_max_m": float(np.max(np.abs(lateral))) if lateral.size else 0.0,
            "heading_rmse_deg": math.degrees(_rmse(heading)),
            "heading_max_deg": math.degrees(float(np.max(np.abs(heading))))
            if heading.size
            else 0.0,
            "work_samples": int(lateral.size),
            "errors_by_kind": self.errors_by_kind(),
            "time_s": duration,
            "distance_m": float(step.sum()),
            "field_efficiency_time_pct": _percent(float(dt[working].sum()), duration),
            "field_efficiency_distance_pct": _percent(
                float(step[working].sum()), float(step.sum())
            ),
            "predicted_time_s": self.route.predicted()["time_s"]["total"],
            "stops": len(stops),
            "stopped_s": float(sum(duration for _, duration in stops)),
            "finished": self.final_state == TrackerState.FINISHED,
            "final_state": self.final_state.name,
            "reason": self.reason,
            "realtime_factor": duration / self.wall_s if self.wall_s > 0 else math.inf,
            "step_p99_ms": _p99_ms(self.step_s),
            "step_wall_p99_ms": _p99_ms(self.step_s),
            "step_mean_ms": float(self.step_s.mean() * 1e3) if self.step_s.size else 0.0,
            "step_cpu_p99_ms": _p99_ms(self.step_cpu_s),
            "step_cpu_mean_ms": float(self.step_cpu_s.mean() * 1e3) if self.step_cpu_s.size
            else 0.0,
        }
        if self.field is not None:
            out.update(self._field_metrics())
        else:
            out.update(dict.fromkeys(FIELD_METRICS))
        return out

    @cached_property
    def coverage(self) -> CoverageRaster:
        """The field's raster swept by the implement along the recorded trajectory (hitch down,
        working width as the wings were); needs the field."""
        from paddy.coverage import CoverageRaster

        if self.field is None:
            raise ValueError("a run without its field has no coverage")
        c, implement = self.columns, self.vehicle_config.implement
        wings = c["wings"].astype(bool)
        widths = np.where(wings, implement.working_width(True), implement.working_width(False))
        raster = CoverageRaster(self.field)
        raster.sweep(
            np.column_stack([c["impl_x"], c["impl_y"]]),
            c["heading"],
            widths,
            c["hitch"].astype(bool),
        )
        return raster

    def _field_metrics(self) -> dict[str, Any]:
        report = self.coverage.report()
        depth = self.outline_depth()
        return {
            "covered_pct": report.covered_pct,
            "skipped_pct": report.skipped_pct,
            "overlapped_m2": report.overlapped_m2,
            "outside_m2": report.outside_m2,
            "boundary_violations": int(np.count_nonzero(depth > 0.0)),
            "boundary_max_depth_m": float(depth.max(initial=0.0)),
            "traffic": {"max_intensity": report.max_intensity,
                        "histogram_m2": {str(k): v for k, v in report.histogram.items()}},
        }

    def boundary_violations(self) -> int:
        """Recorded poses at which a corner of the tractor or implement outline is off the field
        (driving through the entrance gap on the entry or exit path does not count)."""
        return int(np.count_nonzero(self.outline_depth() > 0.0))

    def outline_depth(self) -> np.ndarray:
        """Per recorded pose, how far (m) the outline's farthest corner is beyond the levee
        (0 inside); zeros without a field. On the entry and exit paths the corners within
        one rig length of the entrance are in the gap in the levee and count as inside
        (the planner's `entrance_zone` rule)."""
        c, cfg = self.columns, self.vehicle_config
        if self.field is None:
            return np.zeros(len(c["t"]))
        folded, unfolded = (body_points(cfg.machine.tractor, cfg.implement, wings=w)
                            for w in (False, True))
        wings = c["wings"].astype(bool)[:, None, None]
        poses = np.column_stack([c["x"], c["y"], c["heading"]])
        corners = np.where(wings, place(unfolded, poses), place(folded, poses))
        xs, ys = corners[..., 0].ravel(), corners[..., 1].ravel()
        outside = ~shapely.contains_xy(self.field.boundary, xs, ys)
        entrance = self.field.entrance
        if entrance is not None:
            on_path = self.route.of_kind(SegmentKind.ENTRY, SegmentKind.EXIT)
            passing = np.repeat(on_path[self.columns["waypoint"].astype(int)], 8)
            in_gap = np.hypot(xs - entrance.x, ys - entrance.y) < rig_reach_m(
                cfg.machine.tractor, cfg.implement
            )
            outside &= ~(passing & in_gap)
        depth = np.zeros(len(xs))
        if outside.any():
            points = shapely.points(xs[outside], ys[outside])
            depth[outside] = shapely.distance(self.field.boundary.exterior, points)
        return depth.reshape(-1, 8).max(axis=1)


def _p99_ms(seconds: np.ndarray) -> float:
    return float(np.percentile(seconds, 99) * 1e3) if seconds.size else 0.0


def _rmse(errors: np.ndarray) -> float:
    """Eqs. 3.9-3.10: sqrt(sum e^2 / (n - 1)) against a desired value of zero."""
    if errors.size < 2:
        return 0.0
    return float(math.sqrt(np.sum(errors * errors) / (errors.size - 1)))


def _percent(part: float, whole: float) -> float:
    return 100.0 * part / whole if whole > 0 else 0.0


def start_state(route: Route, config: SimConfig) -> VehicleState:
    """Rear-axle pose that puts the implement at waypoint 0, offset as the config says."""
    w = route[0]
    reverse = route[1].reverse
    yaw = w.heading - config.start_heading_rad
    travel = w.heading + (math.pi if reverse else 0.0)
    ix = w.x + config.start_lateral_m * math.sin(travel)
    iy = w.y - config.start_lateral_m * math.cos(travel)
    x, y = config.vehicle.implement.rear_axle_from_centre(ix, iy, yaw)
    return VehicleState(x=x, y=y, heading=yaw, hitch=False)


def trajectory_row(plant: Plant, truth: VehicleState, status: TrackerStatus) -> tuple[float, ...]:
    """One `TRAJECTORY_COLUMNS` row: the true state at the measurement, what the tracker
    answered to it."""
    ix, iy = plant.implement_centre(truth)
    return (
        truth.t, truth.x, truth.y, truth.heading, ix, iy, float(truth.hitch),
        float(truth.wings), truth.speed, truth.steer, truth.sideslip_front, truth.sideslip_rear,
        status.sideslip_front_rad, status.sideslip_rear_rad, status.waypoint_index,
        int(status.state), status.lateral_error_m, status.lookahead_m,
    )


def simulate(
    route: Route,
    *,
    tracker_config: TrackerConfig | None = None,
    sim_config: SimConfig | None = None,
    seed: int = 0,
    field: Field | None = None,
    tracker: Tracker | None = None,
) -> SimResult:
    """Drive `route` with the tracker against the simulator; returns the true trajectory.

    `tracker` overrides `tracker_config` (e.g. a tracker with a learned look-ahead policy).
    """
    sim_config = sim_config or SimConfig()
    tracker = tracker or Tracker(tracker_config, machine=sim_config.vehicle.machine)
    plant = Plant(sim_config.vehicle, sim_config.sensors, start_state(route, sim_config),
                  seed=seed)
    limit = sim_config.max_time_s or 2.0 * route.predicted()["time_s"]["total"] + 120.0
    tracker.load(route)
    tracker.start()
    pose: PoseSample | None = None
    rows: list[tuple[float, ...]] = []
    timings: list[int] = []
    cpu_timings: list[int] = []
    stopped_at: float | None = None
    wall = time.perf_counter()
    while plant.now_s < limit:
        truth, sample = plant.sense()
        pose = sample or pose
        command = None
        if pose is not None:
            now = plant.now_s
            began, began_cpu = time.perf_counter_ns(), time.thread_time_ns()
            command, status = tracker.step(pose, now)
            timings.append(time.perf_counter_ns() - began)
            cpu_timings.append(time.thread_time_ns() - began_cpu)
            rows.append(trajectory_row(plant, truth, status))
            if status.state == TrackerState.FINISHED:
                break
            if status.state == TrackerState.SAFE_STOP:
                stopped_at = now if stopped_at is None else stopped_at
                if now - stopped_at >= sim_config.settle_after_stop_s:
                    break
            else:
                stopped_at = None
        plant.act(command)
    wall = time.perf_counter() - wall
    data = np.array(rows, dtype=float).reshape(-1, len(TRAJECTORY_COLUMNS))
    return SimResult(
        route=route,
        columns={name: data[:, k] for k, name in enumerate(TRAJECTORY_COLUMNS)},
        step_s=np.array(timings, dtype=float) * 1e-9,
        step_cpu_s=np.array(cpu_timings, dtype=float) * 1e-9,
        wall_s=wall,
        final_state=tracker.state,
        reason=tracker.status.reason if tracker.state != TrackerState.FOLLOWING else "time limit",
        vehicle_config=sim_config.vehicle,
        field=field,
    )


def straight_route(
    length_m: float = 25.0,
    *,
    speed_kmh: float = 4.5,
    spacing_m: float = 1.0,
    heading: float = 0.0,
    reverse: bool = False,
) -> Route:
    """A straight work line from the origin along `heading` (Fig. 69 (a): 25 m).

    With `reverse` the implement still moves along `heading`, the tractor backing up (its
    body yaw is `heading` + pi).
    """
    n = max(1, round(length_m / spacing_m))
    yaw = math.remainder(heading + (math.pi if reverse else 0.0), 2 * math.pi)
    return Route(
        tuple(
            Waypoint(
                x=length_m * k / n * math.cos(heading),
                y=length_m * k / n * math.sin(heading),
                heading=yaw,
                kind=SegmentKind.INNER_TRACK,
                speed_mps=speed_kmh * KMH,
                hitch=True,
                reverse=reverse and k > 0,
            )
            for k in range(n + 1)
        )
    )


def c_turn_route(
    *,
    track_m: float = 25.0,
    track_spacing_m: float = 8.8,
    radius_m: float | None = None,
    work_kmh: float = 4.5,
    turn_kmh: float | None = None,
    spacing_m: float = 1.0,
    turn_spacing_m: float = 0.5,
    left: bool = True,
    offset_m: float | None = None,
) -> Route:
    """Two straight work tracks joined by a C-type headland turn (Fig. 69 (b)); `radius_m`
    and `offset_m` default to the default machine's R and rotary offset.

    Planned like `paddy.planning.turns`: the rear axle drives the first track east from
    (`offset_m`, 0), a quarter circle of `radius_m`, a straight of `track_spacing_m` - 2 R, a
    second quarter circle, and back west until the implement has covered the second track
    from x = `track_m` to 0; the waypoints are the implement centre `offset_m` behind the rear
    axle (rigid hitch), with the hitch down on the two tracks only.
    """
    machine = default_machine()
    radius_m = machine.tractor.min_turn_radius_m if radius_m is None else radius_m
    offset_m = machine.implement(ROTARY).offset_m if offset_m is None else offset_m
    if track_spacing_m < 2.0 * radius_m - 1e-9:
        raise ConfigError(
            f"track spacing {track_spacing_m} m is below 2 R = {2 * radius_m} m; a C turn "
            "needs at least twice its radius"
        )
    turn_kmh = work_kmh if turn_kmh is None else turn_kmh
    side = 1.0 if left else -1.0
    poses: list[tuple[float, float, float, SegmentKind]] = []
    n_track = max(1, round(track_m / spacing_m))
    poses += [
        (offset_m + track_m * k / n_track, 0.0, 0.0, SegmentKind.INNER_TRACK)
        for k in range(n_track + 1)
    ]
    end = offset_m + track_m
    n_arc = max(2, math.ceil(0.5 * math.pi * radius_m / turn_spacing_m))
    gap = track_spacing_m - 2.0 * radius_m
    n_gap = round(gap / turn_spacing_m)
    for k in range(1, n_arc + 1):
        a = 0.5 * math.pi * k / n_arc
        poses.append(
            (
                end + radius_m * math.sin(a),
                side * radius_m * (1 - math.cos(a)),
                side * a,
                SegmentKind.HEADLAND_TURN,
            )
        )
    poses += [
        (
            end + radius_m,
            side * (radius_m + gap * k / n_gap),
            side * 0.5 * math.pi,
            SegmentKind.HEADLAND_TURN,
        )
        for k in range(1, n_gap + 1)
    ]
    for k in range(1, n_arc + 1):
        a = 0.5 * math.pi * (1 + k / n_arc)
        poses.append(
            (
                end + radius_m * math.sin(a),
                side * (gap + radius_m * (1 - math.cos(a))),
                side * a,
                SegmentKind.HEADLAND_TURN,
            )
        )
    # back west: the implement trails 2 offsets behind where it left the first track and
    # works from x = track_m down to 0
    lead = 2.0 * offset_m
    n_lead = max(1, math.ceil(lead / spacing_m))
    back = [(end - lead * k / n_lead, SegmentKind.HEADLAND_TURN) for k in range(1, n_lead + 1)]
    back += [(end - lead - track_m * k / n_track, SegmentKind.INNER_TRACK)
             for k in range(1, n_track + 1)]
    poses += [(x, side * track_spacing_m, side * math.pi, kind) for x, kind in back]
    x, y, yaw = np.array([pose[:3] for pose in poses]).T
    ix, iy = centre_from_rear_axle(x, y, yaw, offset_m)
    return Route(
        tuple(
            Waypoint(
                x=float(ix[k]), y=float(iy[k]), heading=math.remainder(yaw[k], 2 * math.pi),
                kind=kind,
                speed_mps=(work_kmh if kind == SegmentKind.INNER_TRACK else turn_kmh) * KMH,
                hitch=kind == SegmentKind.INNER_TRACK,
            )
            for k, (*_, kind) in enumerate(poses)
        )
    )


def write_trajectory_csv(
    result: SimResult, path: Path, *, georef: Georeference | None = None
) -> None:
    """trajectory.csv: one row per sensor period, `TRAJECTORY_COLUMNS`; the file appears
    whole or not at all (`paddy.outputs.atomic_open`). Positions (x/y, impl_x/impl_y) are in
    the frame `paddy.route.write_csv` writes route.csv in: `georef`'s projected coordinates
    (its offset added back) when given, else the local `map` frame."""
    integer = {"hitch", "wings", "waypoint", "state"}
    columns = dict(result.columns)
    if georef is not None:
        for x, y in (("x", "y"), ("impl_x", "impl_y")):
            projected = georef.to_projected(np.column_stack([columns[x], columns[y]]))
            columns[x], columns[y] = projected[:, 0], projected[:, 1]
    with atomic_open(path, newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(TRAJECTORY_COLUMNS)
        for row in zip(*(columns[name] for name in TRAJECTORY_COLUMNS), strict=True):
            writer.writerow(
                [
                    str(int(v)) if name in integer else f"{v:.5f}"
                    for name, v in zip(TRAJECTORY_COLUMNS, row, strict=True)
                ]
            )
