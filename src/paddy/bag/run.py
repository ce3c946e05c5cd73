"""A field run recorded in a bag, as the `SimResult` that `paddy simulate` gives for a run in
process, so that both report the same figures (`SimResult.metrics`).

Two steps, each usable alone:
- `join_trajectory`: plain arrays (poses, the joints at the same stamps, the tracker's
  statuses) -> `TRAJECTORY_COLUMNS`, one row per pose sample. The status that answered a
  sample is the first stamped at or after it; the rows run from the tracker's first FOLLOWING
  answer to its FINISHED one (included).
- `read_run`: the bag's messages -> those arrays, plus the route (/route), the field
  (/field_boundary), the machine (/machine_description, or given), the final state and its
  reason (the last /tracking_status), and the safety events (SAFE_STOP statuses and the
  drivers' latches on /diagnostics).

The poses are the simulator's ground truth where the bag has it (/sim/ground_truth with
/sim/joint_states, same stamps: `TrajectorySource.GROUND_TRUTH`), else the tractor's own
(/ins/odometry; hitch and wings as /cmd_safe commanded them, the steering angle as
/joint_states measured it, each the latest stamped at or before the pose:
`TrajectorySource.INS`). Rear-axle poses in `map`; the implement is the route's operation's
(`Operation.implement`), its centre a rigid `offset_m` behind the rear axle. The true
sideslip angles are unknown in a bag (NaN columns). The route (the rotary cultivator's
centre, as the planners give it and the tracker follows it) is measured at that implement's
centre: for puddling moved to the harrow's (`SimResult.measured_at`).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import yaml

from paddy.bag.reader import Bag, BagError, Record, open_bag
from paddy.cdr import CdrError, OdometryPose, odometry_pose
from paddy.errors import PaddyError
from paddy.field import Field
from paddy.geo import Georeference
from paddy.geometry.frames import centre_from_rear_axle
from paddy.machine import ROTARY, Machine, load_machine, machine_from_mapping
from paddy.messages import (
    field_from_msg,
    georeference_of,
    route_from_msg,
    stamp_ns,
)
from paddy.planning.request import Operation
from paddy.route import Route
from paddy.sim.scenario import TRAJECTORY_COLUMNS, SimResult
from paddy.sim.vehicle import VehicleConfig
from paddy.tracking.records import TrackerState

T = TypeVar("T")
ODOMETRY = "nav_msgs/msg/Odometry"
"""The type of the pose topics."""
GROUND_TRUTH = "/sim/ground_truth"
SIM_JOINTS = "/sim/joint_states"
INS_ODOMETRY = "/ins/odometry"
COMMANDS = "/cmd_safe"
JOINTS = "/joint_states"
STATUS = "/tracking_status"
ROUTE = "/route"
FIELD = "/field_boundary"
MACHINE = "/machine_description"
DIAGNOSTICS = "/diagnostics"
STEER_JOINT, HITCH_JOINT, WINGS_JOINT = "front_wheel_steer", "hitch", "wings"
"""`JointState` names: front-wheel angle (rad), hitch and wings (0/1), as the simulator and
the drivers publish them."""
ANSWER_TOLERANCE_NS = 1000
"""A status answers a pose stamped up to this much after it (stamps that went through floats)."""
PROGRESS_STEPS = 10
"""`read_run` reports its progress this many times (every 10 % of the messages)."""


class TrajectorySource(enum.Enum):
    """Where a recorded run's poses and joints came from."""

    GROUND_TRUTH = "ground_truth"
    """The simulator's true pose and joints (/sim/ground_truth, /sim/joint_states)."""
    INS = "ins"
    """The GNSS/INS pose (/ins/odometry), hitch and wings commanded (/cmd_safe), steering
    measured (/joint_states)."""

    @property
    def topics(self) -> tuple[str, ...]:
        if self is TrajectorySource.GROUND_TRUTH:
            return GROUND_TRUTH, SIM_JOINTS
        return INS_ODOMETRY, COMMANDS, JOINTS


@dataclass(frozen=True, eq=False)
class Poses:
    """Rear-axle poses in `map` (m, rad ENU, body speed m/s) at their header stamps (ns),
    with the log time (ns) each was recorded at."""

    stamp_ns: np.ndarray
    log_ns: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray


@dataclass(frozen=True, eq=False)
class Joints:
    """Front-wheel angle (rad), hitch and wings (0/1) at their header stamps (ns)."""

    stamp_ns: np.ndarray
    steer: np.ndarray
    hitch: np.ndarray
    wings: np.ndarray


@dataclass(frozen=True, eq=False)
class Statuses:
    """The tracker's answers (`paddy_msgs/TrackingStatus`) at their header stamps (ns): the
    stamp of the pose each answered."""

    stamp_ns: np.ndarray
    state: np.ndarray
    """`TrackerState` values."""
    waypoint: np.ndarray
    lateral_error: np.ndarray
    """m, right of travel positive."""
    lookahead: np.ndarray
    """m."""
    sideslip_front: np.ndarray
    """Observed, rad."""
    sideslip_rear: np.ndarray
    reason: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """`TRAJECTORY_COLUMNS` of a recorded run, with the log time of each row's pose."""

    columns: dict[str, np.ndarray]
    log_ns: np.ndarray

    @property
    def log_span_s(self) -> float:
        """Recorded log time from the first row to the last, s (the recorder's clock)."""
        return float(self.log_ns[-1] - self.log_ns[0]) * 1e-9 if len(self.log_ns) > 1 else 0.0


@dataclass(frozen=True)
class SafetyEvent:
    """The tracker entering SAFE_STOP, or a driver latching its safe state."""

    t_s: float
    """Header stamp, s (the clock of the node that reported it)."""
    source: str
    """`tracker`, or the diagnostic status's name (`eps: steering`)."""
    reason: str


@dataclass(frozen=True, eq=False)
class RecordedRun:
    """What `read_run` found in a bag."""

    result: SimResult
    source: TrajectorySource
    machine_source: str
    """`bag` (/machine_description) or the machine file given."""
    safety_events: tuple[SafetyEvent, ...]
    lookahead_m: float
    """The tracker's look-ahead distance, median over the run, m."""
    georef: Georeference | None
    """Where the `map` frame lies: the field's georeference, or without the field the
    route's."""


def join_trajectory(
    poses: Poses, joints: Joints, statuses: Statuses, *, offset_m: float,
    max_time_s: float | None = None,
) -> Trajectory:
    """One `TRAJECTORY_COLUMNS` row per pose that has joints of its very stamp: the pose at
    t with the status that answered it (the first stamped at or after t), from the
    tracker's first FOLLOWING answer to its FINISHED one, or `max_time_s` after the first.
    The implement centre lies `offset_m` behind the rear axle."""
    pose_order, joint_order = _stamp_order(poses), _stamp_order(joints)
    joint_stamps = joints.stamp_ns[joint_order]
    k = np.searchsorted(joint_stamps, poses.stamp_ns[pose_order])
    k_in = np.minimum(k, max(len(joint_stamps) - 1, 0))
    matched = (k < len(joint_stamps)) & (joint_stamps[k_in] == poses.stamp_ns[pose_order])
    rows, joint_rows = pose_order[matched], joint_order[k_in[matched]]
    status_order = _stamp_order(statuses)
    answers = np.searchsorted(statuses.stamp_ns[status_order],
                              poses.stamp_ns[rows] - ANSWER_TOLERANCE_NS)
    answered = answers < len(status_order)
    rows, joint_rows = rows[answered], joint_rows[answered]
    answer = status_order[answers[answered]]
    state = statuses.state[answer].astype(float)
    t = poses.stamp_ns[rows] * 1e-9
    following = np.flatnonzero(state == TrackerState.FOLLOWING)
    finished = np.flatnonzero(state == TrackerState.FINISHED)
    first = following[0] if following.size else len(t)
    last = finished[0] + 1 if finished.size else len(t)
    if max_time_s is not None and first < len(t):
        last = min(last, first + int(np.count_nonzero(t[first:] - t[first] < max_time_s)))
    heading = poses.heading[rows]
    impl_x, impl_y = centre_from_rear_axle(poses.x[rows], poses.y[rows], heading, offset_m)
    nan = np.full(len(t), math.nan)
    columns = {
        "t": t, "x": poses.x[rows], "y": poses.y[rows], "heading": heading,
        "impl_x": impl_x, "impl_y": impl_y, "hitch": joints.hitch[joint_rows],
        "wings": joints.wings[joint_rows], "speed": poses.speed[rows],
        "steer": joints.steer[joint_rows], "sideslip_front": nan, "sideslip_rear": nan,
        "est_sideslip_front": statuses.sideslip_front[answer],
        "est_sideslip_rear": statuses.sideslip_rear[answer],
        "waypoint": statuses.waypoint[answer].astype(float), "state": state,
        "lateral_error": statuses.lateral_error[answer], "lookahead": statuses.lookahead[answer],
    }
    keep = slice(first, max(last, first))
    return Trajectory({name: columns[name][keep] for name in TRAJECTORY_COLUMNS},
                      poses.log_ns[rows][keep])


def held(stamps_ns: np.ndarray, values: np.ndarray, at_ns: np.ndarray) -> np.ndarray:
    """`values` (stamps sorted) as they stood at each of `at_ns`: the latest stamped at or
    before it; NaN before the first."""
    k = np.searchsorted(stamps_ns, at_ns, side="right") - 1
    return np.where(k >= 0, values[np.maximum(k, 0)], math.nan)


def _stamp_order(track: Poses | Joints | Statuses) -> np.ndarray:
    """Indices sorting a track by stamp, ties broken by every value it holds, so that the
    order the messages were read in does not matter."""
    keys = [np.asarray(v) for f in dataclasses.fields(track)
            if (v := getattr(track, f.name)) is not None and f.name not in ("stamp_ns", "reason")]
    return np.lexsort([*reversed(keys), track.stamp_ns])


# --- reading a bag -------------------------------------------------------------------------

class _Collector:
    """The messages a report needs, gathered in one pass over the bag."""

    def __init__(self) -> None:
        self.poses: dict[str, list[tuple[float, ...]]] = {GROUND_TRUTH: [], INS_ODOMETRY: []}
        self.joints: dict[str, list[tuple[float, ...]]] = {SIM_JOINTS: [], JOINTS: []}
        self.commands: list[tuple[int, float, float]] = []
        self.statuses: list[tuple[float, ...]] = []
        self.reasons: list[str] = []
        self.latest: dict[str, list[Record]] = {ROUTE: [], FIELD: [], MACHINE: []}
        self.watchdogs: list[tuple[int, str, bool, str]] = []
        """(stamp ns, status name, latched, reason) of each driver's watchdog report."""

    def take_pose(self, topic: str, log_time_ns: int, pose: OdometryPose) -> None:
        """A pose message, read by `paddy.cdr` (a run has one per period on each pose topic:
        decoding them whole was half of reading a bag)."""
        self.poses[topic].append((pose.sec * 1_000_000_000 + pose.nanosec, log_time_ns,
                                  pose.x, pose.y, pose.yaw, pose.speed))

    def take(self, record: Record) -> None:
        topic, msg = record.topic, record.message
        if topic in self.joints:
            position = dict(zip(msg.name, msg.position, strict=False))
            self.joints[topic].append((stamp_ns(msg.header.stamp),
                                       position.get(STEER_JOINT, math.nan),
                                       position.get(HITCH_JOINT, math.nan),
                                       position.get(WINGS_JOINT, math.nan)))
        elif topic == COMMANDS:
            self.commands.append((stamp_ns(msg.header.stamp), float(msg.hitch_down),
                                  float(msg.wings_unfolded)))
        elif topic == STATUS:
            self.statuses.append((stamp_ns(msg.header.stamp), msg.state, msg.waypoint_index,
                                  msg.lateral_error, msg.lookahead, msg.sideslip_front,
                                  msg.sideslip_rear, record.log_time_ns))
            self.reasons.append(msg.reason)
        elif topic == DIAGNOSTICS:
            self._diagnostics(msg)
        else:
            self.latest[topic].append(record)

    def _diagnostics(self, msg: Any) -> None:
        """The statuses of a /diagnostics message that report a driver's watchdog (a
        `latched` value, `paddy_drivers.device.DriverSafety`)."""
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if "latched" in values:
                self.watchdogs.append((stamp_ns(msg.header.stamp), status.name,
                                       values["latched"] == "true",
                                       values.get("safe_reason") or status.message))

    def latches(self) -> list[SafetyEvent]:
        """Each driver latching its safe state: its `latched` turning true, in stamp order."""
        events, latched = [], {}
        for stamp, name, now, reason in sorted(self.watchdogs):
            if now and not latched.get(name, False):
                events.append(SafetyEvent(stamp * 1e-9, name, reason))
            latched[name] = now
        return events

    def statuses_track(self) -> Statuses:
        data = np.array(self.statuses, dtype=float).reshape(-1, 8)
        stamps = np.array([s[0] for s in self.statuses], dtype=np.int64)
        return Statuses(stamps, data[:, 1], data[:, 2], data[:, 3], data[:, 4], data[:, 5],
                        data[:, 6], tuple(self.reasons))

    def poses_track(self, topic: str) -> Poses:
        rows = self.poses[topic]
        data = np.array(rows, dtype=float).reshape(-1, 6)
        ints = np.array([r[:2] for r in rows], dtype=np.int64).reshape(-1, 2)
        return Poses(ints[:, 0], ints[:, 1], data[:, 2], data[:, 3], data[:, 4], data[:, 5])

    def joints_track(self, source: TrajectorySource, poses: Poses) -> Joints:
        if source is TrajectorySource.GROUND_TRUTH:
            rows = self.joints[SIM_JOINTS]
            data = np.array(rows, dtype=float).reshape(-1, 4)
            stamps = np.array([r[0] for r in rows], dtype=np.int64)
            return Joints(stamps, data[:, 1], data[:, 2], data[:, 3])
        at = poses.stamp_ns
        measured = sorted(r for r in self.joints[JOINTS] if not math.isnan(r[1]))  # steering
        commanded = sorted(self.commands)
        steer = held(np.array([r[0] for r in measured], dtype=np.int64),
                     np.array([r[1] for r in measured], dtype=float), at)
        command_stamps = np.array([r[0] for r in commanded], dtype=np.int64)
        hitch, wings = (held(command_stamps, np.array([r[k] for r in commanded], dtype=float), at)
                        for k in (1, 2))
        known = ~(np.isnan(steer) | np.isnan(hitch))
        return Joints(at[known], steer[known], hitch[known], wings[known])

    def route_followed(self, bag: Bag, first_following: int) -> tuple[Route, Georeference | None]:
        """The last route recorded before the tracker's first FOLLOWING status (or the first),
        with the georeference it carries."""
        routes = sorted(self.latest[ROUTE], key=lambda r: r.log_time_ns)
        following_log = self.statuses[first_following][7]
        msg = ([r for r in routes if r.log_time_ns <= following_log] or routes[:1])[-1].message
        try:
            return route_from_msg(msg), georeference_of(msg)
        except PaddyError as exc:
            raise BagError(f"bag {bag.path}: the route on {ROUTE} is unusable ({exc})") from None

    def last(self, topic: str) -> Any | None:
        records = sorted(self.latest[topic], key=lambda r: r.log_time_ns)
        return records[-1].message if records else None


def read_run(
    path: str | Path, *, machine_file: str | Path | None = None,
    max_time_s: float | None = None, progress: Callable[[int, int], None] | None = None,
) -> RecordedRun:
    """The run recorded in the bag at `path` (see the module docstring). `machine_file`: the
    machine description to use instead of the bag's /machine_description (needed when the bag
    has none); `max_time_s`: the run ends this long after the tracker's first FOLLOWING
    answer (`join_trajectory`). `progress(read, total)` is called every 10 % of the messages
    read.

    BagError: the bag cannot be read, lacks a topic the report needs (named), or the tracker
    never followed a route in it."""
    machine = None if machine_file is None else (load_machine(machine_file), str(machine_file))
    with open_bag(path) as bag:
        source = (TrajectorySource.GROUND_TRUTH if GROUND_TRUTH in bag.topics
                  else TrajectorySource.INS)
        needed = (ROUTE, STATUS, *source.topics, *(() if machine else (MACHINE,)))
        try:
            bag.require(*needed)
        except BagError as exc:
            hint = "" if machine or MACHINE in bag.topics else " (give --machine FILE)"
            raise BagError(f"{exc}{hint}") from None
        optional = [t for t in (FIELD, DIAGNOSTICS) if t in bag.topics]
        topics = (*needed, *optional)
        collector = _Collector()
        poses = [t for t in collector.poses if t in bag.topics]
        for topic in poses:
            if bag.topics[topic].type != ODOMETRY:
                raise BagError(f"bag {bag.path}: {topic} is {bag.topics[topic].type}, "
                               f"not {ODOMETRY}")
        for topic, log_ns, data in _reporting(bag.raw(topics),
                                              sum(bag.topics[t].count for t in topics), progress):
            if topic in poses:
                try:
                    collector.take_pose(topic, log_ns, odometry_pose(data))
                except CdrError as exc:
                    raise BagError(f"bag {bag.path}: a message on {topic} at {log_ns} ns does "
                                   f"not decode ({exc})") from None
            else:
                collector.take(bag.decode(topic, log_ns, data))
        return _recorded_run(bag, collector, source, machine, max_time_s)


def _reporting(records: Iterable[T], total: int,
               progress: Callable[[int, int], None] | None) -> Iterable[T]:
    """`records`, calling `progress(read, total)` after each tenth of `total`."""
    marks = iter(sorted({max(total * k // PROGRESS_STEPS, 1)
                         for k in range(1, PROGRESS_STEPS + 1)}))
    mark = next(marks)
    for read, record in enumerate(records, start=1):
        yield record
        if progress is not None and read == mark:
            progress(read, total)
            mark = next(marks, -1)


def _recorded_run(bag: Bag, collector: _Collector, source: TrajectorySource,
                  machine: tuple[Machine, str] | None, max_time_s: float | None) -> RecordedRun:
    statuses = collector.statuses_track()
    following = np.flatnonzero(statuses.state == TrackerState.FOLLOWING)
    if not following.size:
        raise BagError(f"bag {bag.path}: the tracker never followed a route (no FOLLOWING "
                       f"state among its {len(statuses.state)} messages on {STATUS})")
    route, route_georef = collector.route_followed(bag, int(following[0]))
    if machine is None:
        machine = (_machine_of(bag, collector.last(MACHINE)), "bag")
    field = _field_of(bag, collector.last(FIELD))
    operation = route.info.get("operation", "")
    try:
        implement_name = Operation(operation).implement
    except ValueError:
        raise BagError(f"bag {bag.path}: the route's operation {operation!r} is neither "
                       f"{' nor '.join(o.value for o in Operation)}") from None
    rotary = machine[0].implement(ROTARY)  # whose centre the route is, as planned
    poses = collector.poses_track(source.topics[0])
    trajectory = join_trajectory(poses, collector.joints_track(source, poses), statuses,
                                 offset_m=rotary.offset_m, max_time_s=max_time_s)
    if not len(trajectory.log_ns):
        raise BagError(f"bag {bag.path}: no pose on {source.topics[0]} was answered while "
                       f"the tracker followed the route")
    last = int(_stamp_order(statuses)[-1])
    final = TrackerState(int(statuses.state[last]))
    reason = statuses.reason[last] if final != TrackerState.FOLLOWING else "recording ended"
    result = SimResult(
        route=route, columns=trajectory.columns, step_s=np.zeros(0), step_cpu_s=np.zeros(0),
        wall_s=trajectory.log_span_s, final_state=final, reason=reason,
        vehicle_config=VehicleConfig(machine=machine[0], implement=rotary), field=field,
    ).measured_at(implement_name)
    lookahead = trajectory.columns["lookahead"][trajectory.columns["state"]
                                                == TrackerState.FOLLOWING]
    return RecordedRun(
        result=result, source=source, machine_source=machine[1],
        safety_events=_safety_events(statuses, collector.latches()),
        lookahead_m=float(np.median(lookahead)) if lookahead.size else math.nan,
        georef=route_georef if field is None else field.georef,
    )


def _safety_events(statuses: Statuses, latches: list[SafetyEvent]) -> tuple[SafetyEvent, ...]:
    """The tracker entering SAFE_STOP (in stamp order) and the drivers' latches, by time."""
    order = _stamp_order(statuses)
    state = statuses.state[order]
    entered = np.flatnonzero((state == TrackerState.SAFE_STOP)
                             & (np.concatenate([[math.nan], state[:-1]]) != TrackerState.SAFE_STOP))
    stops = [SafetyEvent(float(statuses.stamp_ns[order[k]]) * 1e-9, "tracker",
                         statuses.reason[order[k]]) for k in entered]
    return tuple(sorted(stops + latches, key=lambda e: (e.t_s, e.source, e.reason)))


def _machine_of(bag: Bag, msg: Any | None) -> Machine:
    try:
        return machine_from_mapping(yaml.safe_load(msg.data))
    except (PaddyError, yaml.YAMLError, AttributeError) as exc:
        message = " ".join(str(exc).split())
        raise BagError(f"bag {bag.path}: the machine on {MACHINE} is unusable ({message}); "
                       f"give one with --machine FILE") from None


def _field_of(bag: Bag, msg: Any | None) -> Field | None:
    if msg is None:
        return None
    try:
        return field_from_msg(msg)
    except PaddyError as exc:
        raise BagError(f"bag {bag.path}: the field on {FIELD} is unusable ({exc})") from None
