"""Messages -> core types, for a message of either library: rclpy's generated classes (the
nodes, `paddy_bridge.convert`) or rosbags' decoded dataclasses (a bag, `paddy.bag.run`).
Both name their fields as the .msg files do, so one mapping serves both; nothing here
imports ROS.

Frames: positions in `map` (ENU, metres) unless the message says WGS84; yaw is REP 103
(0 = east, counter-clockwise positive).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from paddy import route as core_route
from paddy.errors import FieldError, RouteError
from paddy.field import Field
from paddy.geo import Georeference
from paddy.geometry.frames import quaternion_yaw

FRAME_MAP = 0
"""`paddy_msgs/FieldBoundary` FRAME_MAP: vertices are x/y metres in `map`."""
FRAME_WGS84 = 1
"""`paddy_msgs/FieldBoundary` FRAME_WGS84: vertices are x = longitude, y = latitude, degrees."""


def stamp_ns(stamp: Any) -> int:
    """A `builtin_interfaces/Time` in integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def quaternion_to_yaw(q: Any) -> float:
    """Yaw (rad) of a `geometry_msgs/Quaternion`, ignoring roll and pitch."""
    return quaternion_yaw(q.x, q.y, q.z, q.w)


def georeference_of(msg: Any) -> Georeference | None:
    """The georeference of the `map` frame a `paddy_msgs/Route` or a FRAME_MAP
    `FieldBoundary` carries (its crs and origin); None when it has neither."""
    if not (msg.crs or msg.origin_easting or msg.origin_northing):
        return None
    return Georeference(msg.origin_easting, msg.origin_northing, msg.crs or None)


def field_from_msg(msg: Any) -> Field:
    """The core field of a `paddy_msgs/FieldBoundary`: in FRAME_MAP georeferenced by its crs
    and origin (none when it has neither), in FRAME_WGS84 by a projection centred on its
    vertices; FieldError on unusable content."""
    xy = np.array([(p.x, p.y) for p in msg.vertices], dtype=float).reshape(-1, 2)
    if len(xy) < 3:
        raise FieldError(f"a field needs at least 3 vertices, got {len(xy)}")
    entrance = (msg.entrance.x, msg.entrance.y) if msg.has_entrance else None
    name = msg.name or "field"
    if msg.frame == FRAME_WGS84:
        lon, lat = xy[:, 0], xy[:, 1]
        if not (np.all(np.abs(lat) <= 90.0) and np.all(np.abs(lon) <= 180.0)):
            raise FieldError("FRAME_WGS84 vertices must be x = longitude, y = latitude in degrees")
        georef = Georeference.centred_on(float(np.mean(lon)), float(np.mean(lat)))
        local = georef.from_lonlat(lon, lat)
        if entrance is not None:
            entrance = tuple(georef.from_lonlat(np.array(entrance[:1]), np.array(entrance[1:]))[0])
        return Field.from_vertices(local, entrance=entrance, georef=georef, name=name)
    if msg.frame != FRAME_MAP:
        raise FieldError(f"unknown FieldBoundary frame {msg.frame}")
    return Field.from_vertices(xy, entrance=entrance, georef=georeference_of(msg), name=name)


def route_from_msg(msg: Any) -> core_route.Route:
    """The core route of a `paddy_msgs/Route` (implement-centre waypoints in `map`, info
    operation and pattern); RouteError naming the waypoint when malformed."""
    waypoints = []
    for i, w in enumerate(msg.waypoints):
        try:
            waypoints.append(core_route.Waypoint(
                x=w.position.x, y=w.position.y, heading=w.heading,
                kind=core_route.SegmentKind.from_code(w.segment), speed_mps=w.speed,
                lbo_m=w.lbo, hitch=w.hitch_down, wings=w.wings_unfolded, reverse=w.reverse,
            ))
        except RouteError as exc:
            raise RouteError(f"waypoint {i}: {exc}") from exc
    info = {"operation": msg.operation, "pattern": msg.pattern}
    return core_route.Route(tuple(waypoints), info)
