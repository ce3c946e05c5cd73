"""Builders of bags for the bag tests: a run simulated in process (`paddy.sim.scenario`)
turned into the messages the graph publishes, written with rosbags' writer (rosbag2 version
9, MCAP) with paddy_msgs' types from the repository's .msg files."""

from __future__ import annotations

import functools
import math
import random
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from builders import planned_c_turn, rectangle
from rosbags.interfaces import Nodetype
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from paddy.field import Field
from paddy.geo import Georeference
from paddy.machine import DEFAULT_MACHINE_FILE
from paddy.planning.request import Operation
from paddy.route import Route
from paddy.sim.scenario import SimConfig, SimResult, simulate
from paddy.sim.sensors import GnssInsConfig
from paddy.tracking.records import TrackerState

MSG_DIR = Path(__file__).resolve().parents[2] / "paddy_msgs" / "msg"
TYPES = {
    "/sim/ground_truth": "nav_msgs/msg/Odometry",
    "/sim/joint_states": "sensor_msgs/msg/JointState",
    "/ins/odometry": "nav_msgs/msg/Odometry",
    "/cmd_safe": "paddy_msgs/msg/VehicleCommand",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tracking_status": "paddy_msgs/msg/TrackingStatus",
    "/route": "paddy_msgs/msg/Route",
    "/field_boundary": "paddy_msgs/msg/FieldBoundary",
    "/machine_description": "std_msgs/msg/String",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/chatter": "std_msgs/msg/String",
}
"""Topic -> message type, as the graph publishes them."""
JOINTS = ["front_wheel_steer", "hitch", "wings"]
GEOREF = Georeference(212911.0, 410115.0, "EPSG:5186")
"""Where the test paddy lies: the default field's map origin (Korea 2000 central belt)."""
START_NS = 1_800_000_000_000_000_000
"""Log time of the bag's first message (the recorder's system clock), ns."""


@functools.cache
def typestore() -> Any:
    """Jazzy's types plus paddy_msgs' (from paddy_msgs/msg/*.msg)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(MSG_DIR.glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"paddy_msgs/msg/{path.stem}"))
    store.register(types)
    return store


def blank(msgtype: str) -> Any:
    """A message of `msgtype` with every field zero, empty or false."""
    store = typestore()
    _, fields = store.fielddefs[msgtype]
    return store.types[msgtype](**{name: _blank_field(kind, detail) for name, (kind, detail)
                                   in fields})


def _blank_field(kind: Nodetype, detail: Any) -> Any:
    if kind == Nodetype.NAME:
        return blank(detail)
    if kind == Nodetype.BASE:
        name = detail[0]
        return "" if name == "string" else False if name == "bool" else 0
    (inner, inner_detail), size = detail
    if inner == Nodetype.BASE and inner_detail[0] not in ("string", "bool"):
        return np.zeros(size if kind == Nodetype.ARRAY else 0, dtype=np.float64
                        if inner_detail[0].startswith("float") else np.int64)
    return [_blank_field(inner, inner_detail) for _ in range(size if kind == Nodetype.ARRAY
                                                              else 0)]


def set_stamp(msg: Any, stamp_ns: int) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)


@dataclass(frozen=True)
class Message:
    """One message of a bag: topic, log time (ns) and serialized CDR."""

    topic: str
    log_ns: int
    data: bytes


def serialize(topic: str, msg: Any) -> bytes:
    return bytes(typestore().serialize_cdr(msg, TYPES[topic]))


def route_message(route: Route, field_: Field | None) -> bytes:
    msg = blank(TYPES["/route"])
    msg.operation = str(route.info.get("operation", ""))
    msg.pattern = str(route.info.get("pattern", ""))
    if field_ is not None and field_.georef is not None:
        msg.crs = field_.georef.crs or ""
        msg.origin_easting, msg.origin_northing = field_.georef.origin_e, field_.georef.origin_n
    for w in route.waypoints:
        wp = blank("paddy_msgs/msg/RouteWaypoint")
        wp.position.x, wp.position.y, wp.heading = w.x, w.y, w.heading
        wp.latitude = wp.longitude = math.nan
        wp.lbo, wp.speed, wp.segment = w.lbo_m, w.speed_mps, w.kind.code
        wp.hitch_down, wp.wings_unfolded, wp.reverse = w.hitch, w.wings, w.reverse
        msg.waypoints.append(wp)
    return serialize("/route", msg)


def field_message(field_: Field) -> bytes:
    msg = blank(TYPES["/field_boundary"])
    msg.name, msg.frame = field_.name, 0
    for x, y in field_.vertices:
        point = blank("geometry_msgs/msg/Point")
        point.x, point.y = float(x), float(y)
        msg.vertices.append(point)
    if field_.entrance is not None:
        msg.has_entrance = True
        msg.entrance.x, msg.entrance.y = field_.entrance.x, field_.entrance.y
    if field_.georef is not None:
        msg.crs = field_.georef.crs or ""
        msg.origin_easting, msg.origin_northing = field_.georef.origin_e, field_.georef.origin_n
    return serialize("/field_boundary", msg)


def text_message(topic: str, text: str) -> bytes:
    msg = blank(TYPES[topic])
    msg.data = text
    return serialize(topic, msg)


def latch_message(stamp_ns: int, name: str, latched: bool, reason: str) -> bytes:
    """A driver's /diagnostics status with its watchdog's `latched` and `safe_reason`."""
    msg = blank(TYPES["/diagnostics"])
    set_stamp(msg, stamp_ns)
    status = blank("diagnostic_msgs/msg/DiagnosticStatus")
    status.name, status.level = name, 1 if latched else 0
    status.message = f"safe state: {reason}" if latched else "ok"
    for key, value in (("latched", str(latched).lower()), ("safe_reason", reason)):
        item = blank("diagnostic_msgs/msg/KeyValue")
        item.key, item.value = key, value
        status.values.append(item)
    msg.status.append(status)
    return serialize("/diagnostics", msg)


@dataclass
class RunBag:
    """The messages a graph run of `result` would leave in a bag: the latched route, field
    and machine first, then per recorded sample the pose, the joints and the tracker's
    answer (two READY samples before the drive and two FINISHED ones after it, as the graph
    publishes them), logged `rate_factor` times faster than the simulated time.

    `ins`: the tractor's topics (/ins/odometry, /cmd_safe, /joint_states) instead of the
    simulator's ground truth; `route`: the /route published, when it is not the run's (a
    planned route the run drove at another implement's centre); `omit`: topics left out;
    `extra`: more messages."""

    result: SimResult
    route: Route | None = None
    ins: bool = False
    rate_factor: float = 100.0
    omit: frozenset[str] = frozenset()
    extra: list[Message] = field(default_factory=list)
    log_quantum_ns: int = 1
    """Log times rounded down to multiples of this (a coarse recorder clock)."""

    def messages(self) -> list[Message]:
        route = self.result.route if self.route is None else self.route
        latched = [("/route", route_message(route, self.result.field)),
                   ("/machine_description", text_message(
                       "/machine_description", DEFAULT_MACHINE_FILE.read_text()))]
        if self.result.field is not None:
            latched.append(("/field_boundary", field_message(self.result.field)))
        out = [Message(topic, START_NS, data) for topic, data in latched]
        out += self._samples()
        out += self.extra
        out = [m for m in out if m.topic not in self.omit]
        return sorted(out, key=lambda m: m.log_ns)

    def _log_ns(self, t_s: float) -> int:
        t0 = self.result.columns["t"][0]
        log = START_NS + 1_000_000 + round((t_s - t0 + 0.1) * 1e9 / self.rate_factor)
        return log - log % self.log_quantum_ns

    def _samples(self) -> Iterator[Message]:
        c, reason = self.result.columns, self.result.reason
        n, period = len(c["t"]), 0.05
        rows = [(0, c["t"][0] - 2 * period, TrackerState.READY),
                (0, c["t"][0] - period, TrackerState.READY)]
        rows += [(k, c["t"][k], TrackerState(int(c["state"][k]))) for k in range(n)]
        if rows[-1][2] == TrackerState.FINISHED:
            rows += [(n - 1, c["t"][-1] + period, TrackerState.FINISHED),
                     (n - 1, c["t"][-1] + 2 * period, TrackerState.FINISHED)]
        pose_topic = "/ins/odometry" if self.ins else "/sim/ground_truth"
        joint_topic = "/joint_states" if self.ins else "/sim/joint_states"
        odometry, joints = blank(TYPES[pose_topic]), blank(TYPES[joint_topic])
        status, command = blank(TYPES["/tracking_status"]), blank(TYPES["/cmd_safe"])
        joints.name = JOINTS
        for k, t, state in rows:
            stamp, log = round(t * 1e9), self._log_ns(t)
            for msg in (odometry, joints, status, command):
                set_stamp(msg, stamp)
            pose = odometry.pose.pose
            pose.position.x, pose.position.y = c["x"][k], c["y"][k]
            pose.orientation.z = math.sin(0.5 * c["heading"][k])
            pose.orientation.w = math.cos(0.5 * c["heading"][k])
            odometry.twist.twist.linear.x = c["speed"][k]
            yield Message(pose_topic, log, serialize(pose_topic, odometry))
            joints.position = np.array([c["steer"][k], c["hitch"][k], c["wings"][k]])
            if self.ins:
                command.hitch_down = bool(c["hitch"][k])
                command.wings_unfolded = bool(c["wings"][k])
                command.steering_angle = c["steer"][k]
                yield Message("/cmd_safe", log, serialize("/cmd_safe", command))
                joints.position = np.array([c["steer"][k]])
                joints.name = JOINTS[:1]
            yield Message(joint_topic, log, serialize(joint_topic, joints))
            status.state, status.waypoint_index = int(state), int(c["waypoint"][k])
            status.waypoint_count = len(self.result.route)
            status.lateral_error, status.lookahead = c["lateral_error"][k], c["lookahead"][k]
            status.sideslip_front = c["est_sideslip_front"][k]
            status.sideslip_rear = c["est_sideslip_rear"][k]
            status.reason = "" if state in (TrackerState.FOLLOWING, TrackerState.READY) else reason
            yield Message("/tracking_status", log, serialize("/tracking_status", status))

    def write(self, folder: Path, *, shuffle: random.Random | None = None) -> Path:
        """The bag at `folder`; with `shuffle`, the messages of each log time in a random
        order."""
        return write_bag(folder, self.messages(), shuffle=shuffle)


def write_bag(folder: Path, messages: Iterable[Message], *,
              shuffle: random.Random | None = None) -> Path:
    """A rosbag2 bag (version 9, MCAP) of `messages`, in log-time order (within one log time
    shuffled by `shuffle` when given)."""
    messages = sorted(messages, key=lambda m: m.log_ns)
    if shuffle is not None:
        groups: dict[int, list[Message]] = {}
        for m in messages:
            groups.setdefault(m.log_ns, []).append(m)
        messages = []
        for log in sorted(groups):
            group = groups[log]
            shuffle.shuffle(group)
            messages += group
    with Writer(folder, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {}
        for m in messages:
            if m.topic not in connections:
                connections[m.topic] = writer.add_connection(m.topic, TYPES[m.topic],
                                                             typestore=typestore())
            writer.write(connections[m.topic], m.log_ns, m.data)
    return folder


def run_in_field(operation: Operation = Operation.TILLAGE, **sim: Any) -> SimResult:
    """Two 25 m inner tracks joined by a C turn (`planned_c_turn`) driven in a 46 x 17 m
    paddy around them (at `GEOREF`), dry soil, seed 0, as the graph drives them (the tracker
    on the rotary's centre), measured at the operation's implement
    (`SimResult.measured_at`); `sim` changes the `SimConfig`."""
    paddy = rectangle(46.0, 17.0, x0=-7.0, y0=-4.0, name="small paddy", georef=GEOREF)
    result = simulate(planned_c_turn(operation), field=paddy, sim_config=SimConfig(**sim),
                      seed=0)
    return result.measured_at(operation.implement)


class Bags:
    """Writes bags under one folder, each in a folder of its own (`bag_1`, `bag_2`, ...)."""

    start_ns = START_NS
    """Log time of a run bag's first messages (its latched topics), ns."""

    def __init__(self, folder: Path) -> None:
        self._folder = folder
        self._count = 0

    def _next(self) -> Path:
        self._count += 1
        return self._folder / f"bag_{self._count}"

    def of_run(self, result: SimResult, *, shuffle: random.Random | None = None,
               **options: Any) -> Path:
        """The bag of a graph run of `result` (`RunBag`'s `options`)."""
        return RunBag(result, **options).write(self._next(), shuffle=shuffle)

    def of(self, messages: Iterable[Message]) -> Path:
        """A bag of just `messages`."""
        return write_bag(self._next(), messages)

    @staticmethod
    def text(topic: str, text: str, log_ns: int = START_NS) -> Message:
        """A std_msgs/String on `topic`."""
        return Message(topic, log_ns, text_message(topic, text))

    @staticmethod
    def latch(log_ns: int, stamp_s: float, name: str, *, latched: bool,
              reason: str = "") -> Message:
        """A driver's /diagnostics status (`latch_message`) logged at `log_ns`."""
        return Message("/diagnostics", log_ns,
                       latch_message(round(stamp_s * 1e9), name, latched, reason))

    @staticmethod
    def joints(log_ns: int, stamp_s: float, **positions: float) -> Message:
        """A /joint_states message of `positions` (joint name -> position)."""
        msg = blank(TYPES["/joint_states"])
        set_stamp(msg, round(stamp_s * 1e9))
        msg.name = list(positions)
        msg.position = np.array(list(positions.values()), dtype=float)
        return Message("/joint_states", log_ns, serialize("/joint_states", msg))

    @staticmethod
    def route(route: Route, field_: Field | None = None) -> Message:
        """/route of `route`, with `field_`'s georeference."""
        return Message("/route", START_NS, route_message(route, field_))

    @staticmethod
    def field(field_: Field) -> Message:
        """/field_boundary of `field_` (FRAME_MAP)."""
        return Message("/field_boundary", START_NS, field_message(field_))

    @staticmethod
    def run_messages(result: SimResult, **options: Any) -> list[Message]:
        """The messages of `RunBag(result, **options)`, in log-time order."""
        return RunBag(result, **options).messages()


@pytest.fixture
def message() -> Any:
    """`message(msgtype)`: a blank rosbags message (`blank`)."""
    return blank


@pytest.fixture
def bags(tmp_path) -> Bags:
    """Bags written under tmp_path."""
    return Bags(tmp_path)


@pytest.fixture(scope="session")
def field_run() -> SimResult:
    """`run_in_field()`: it finishes the route."""
    return run_in_field()


@pytest.fixture(scope="session")
def puddling_run() -> SimResult:
    """`run_in_field(Operation.PUDDLING)`: the harrow's run of the planned route."""
    return run_in_field(Operation.PUDDLING)


@pytest.fixture(scope="session")
def stopped_run() -> SimResult:
    """`run_in_field()` with RTK lost from t = 20 s: the tracker stops (SAFE_STOP) and the
    run ends 3 s later."""
    return run_in_field(sensors=GnssInsConfig(rtk_outages=((20.0, 60.0),)))
