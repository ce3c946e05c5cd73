"""Message <-> core conversions. Pure functions; no node state. Those that read a message
without needing rclpy's classes (routes, fields, quaternions) live in the core,
`paddy.messages`, so that a bag's decoded messages take the same mapping.

Frames: every position is in `map` (ENU, metres) unless the message says WGS84; yaw is
REP 103 (0 = east, counter-clockwise positive).
"""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from nav_msgs.msg import Path
from paddy_msgs.msg import FieldBoundary, Route, RouteSummary, RouteWaypoint, TrackingStatus
from std_msgs.msg import Header

from paddy import route as core_route
from paddy.field import Field
from paddy.geo import Georeference
from paddy.machine import Machine
from paddy.messages import quaternion_to_yaw
from paddy.tracking.records import TrackerStatus


def yaw_to_quaternion(yaw: float) -> Quaternion:
    """A rotation of `yaw` radians about z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def set_yaw(quaternion: Quaternion, yaw: float) -> None:
    """Make `quaternion` (x and y left at 0) a rotation of `yaw` radians about z, in place: a
    publisher reuses one message."""
    quaternion.z, quaternion.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def pose_to_xy_yaw(pose: Pose) -> tuple[float, float, float]:
    return pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation)


# --- field ---------------------------------------------------------------------------------

def field_to_msg(field: Field, *, header: Header | None = None) -> FieldBoundary:
    """A `FieldBoundary` in FRAME_MAP carrying the field's georeference."""
    msg = FieldBoundary(header=header or Header(frame_id="map"), name=field.name)
    msg.frame = FieldBoundary.FRAME_MAP
    msg.vertices = [Point(x=float(x), y=float(y)) for x, y in field.vertices]
    if field.entrance is not None:
        msg.has_entrance = True
        msg.entrance = Point(x=field.entrance.x, y=field.entrance.y)
    if field.georef is not None:
        msg.crs = field.georef.crs or ""
        msg.origin_easting = field.georef.origin_e
        msg.origin_northing = field.georef.origin_n
    return msg


# --- route ---------------------------------------------------------------------------------

def route_to_msg(
    route: core_route.Route, *, header: Header, georef: Georeference | None = None
) -> Route:
    """A `paddy_msgs/Route` with lat/lon filled where the georeference has a CRS."""
    xy = route.xy
    if georef is not None and georef.has_crs:
        lon, lat = georef.to_lonlat(xy)
    else:
        lon = lat = np.full(len(route), math.nan)
    msg = Route(header=header)
    msg.operation = str(route.info.get("operation", ""))
    msg.pattern = str(route.info.get("pattern", ""))
    if georef is not None:
        msg.crs = georef.crs or ""
        msg.origin_easting, msg.origin_northing = georef.origin_e, georef.origin_n
    msg.waypoints = [
        RouteWaypoint(
            position=Point(x=float(x), y=float(y)), heading=w.heading,
            latitude=float(la), longitude=float(lo), lbo=w.lbo_m, speed=w.speed_mps,
            hitch_down=w.hitch, wings_unfolded=w.wings, reverse=w.reverse, segment=w.kind.code,
        )
        for w, (x, y), la, lo in zip(route.waypoints, xy, lat, lon, strict=True)
    ]
    msg.summary = summary_to_msg(route)
    return msg


def summary_to_msg(route: core_route.Route) -> RouteSummary:
    predicted = route.predicted()
    info = route.info
    msg = RouteSummary()
    for group in (*core_route.GROUPS, "total"):
        setattr(msg, f"{group}_distance", predicted["distance_m"][group])
        setattr(msg, f"{group}_time", predicted["time_s"][group])
    msg.headland_passes = int(info.get("n_h", 0))
    msg.inner_tracks = int(info.get("n_i", 0))
    msg.overlap = float(info.get("w_o_m", 0.0))
    msg.field_area = float(info.get("field_area_m2", 0.0))
    msg.field_efficiency_distance = float(info.get("field_efficiency_distance", 0.0))
    msg.field_efficiency_time = float(info.get("field_efficiency_time", 0.0))
    msg.plan_time = float(info.get("plan_ms", 0.0)) / 1000.0
    return msg


def route_to_path(route: core_route.Route, *, header: Header) -> Path:
    """The route as `nav_msgs/Path` (implement-centre poses, body yaw) for RViz and Nav2 tools."""
    path = Path(header=header)
    for w in route.waypoints:
        pose = PoseStamped(header=header)
        pose.pose.position = Point(x=w.x, y=w.y)
        pose.pose.orientation = yaw_to_quaternion(w.heading)
        path.poses.append(pose)
    return path


# --- machine -------------------------------------------------------------------------------

def machine_status(machine: Machine, *, node: str, source: str) -> DiagnosticStatus:
    """The `/diagnostics` status naming the machine `node` was given: its name, its digest
    (sha256 of the canonical description, `Machine.digest`) and the file it came from."""
    return DiagnosticStatus(
        level=DiagnosticStatus.OK, name=f"{node}: machine", hardware_id="tractor",
        message=f"{machine.name} ({machine.short_digest})",
        values=[
            KeyValue(key="machine", value=machine.name),
            KeyValue(key="machine_digest", value=machine.digest),
            KeyValue(key="machine_file", value=source),
        ],
    )


# --- tracking ------------------------------------------------------------------------------

def fill_status_msg(msg: TrackingStatus, status: TrackerStatus) -> None:
    """Write `status` into `msg` (its header left as it is): a publisher reuses one message."""
    msg.state, msg.reason = int(status.state), status.reason
    msg.lateral_error, msg.heading_error = status.lateral_error_m, status.heading_error_rad
    msg.lookahead = status.lookahead_m
    msg.waypoint_index, msg.waypoint_count = status.waypoint_index, status.waypoint_count
    msg.segment = 0 if status.segment is None else status.segment.code
    msg.sideslip_front, msg.sideslip_rear = status.sideslip_front_rad, status.sideslip_rear_rad


def set_stamp(header: Header, stamp_ns: int) -> None:
    """Stamp `header` with `stamp_ns` (integer nanoseconds)."""
    header.stamp.sec, header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)


def stamp_to_s(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9
