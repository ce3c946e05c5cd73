"""`paddy.messages`: a message's route and field, here for messages decoded from a bag (the
nodes give the same functions rclpy's messages)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from builders import rectangle

from paddy.bag.reader import open_bag
from paddy.errors import FieldError, RouteError
from paddy.geo import Georeference
from paddy.messages import FRAME_WGS84, field_from_msg, quaternion_to_yaw, route_from_msg
from paddy.route import Route, SegmentKind, Waypoint

GEOREF = Georeference(212911.0, 410115.0, "EPSG:5186")


def decoded(bags, *messages):
    """`messages` written to a bag and read back, decoded."""
    with open_bag(bags.of(messages)) as bag:
        return [record.message for record in bag.records()]


def test_a_route_reads_back_with_every_waypoint_attribute(bags):
    route = Route((
        Waypoint(x=0.0, y=0.0, heading=0.0, kind=SegmentKind.ENTRY, speed_mps=0.5),
        Waypoint(x=1.0, y=0.5, heading=0.3, kind=SegmentKind.CORNER_TURN, speed_mps=0.4,
                 lbo_m=0.2, reverse=True),
        Waypoint(x=2.0, y=1.0, heading=0.3, kind=SegmentKind.HEADLAND_PASS, speed_mps=1.1,
                 hitch=True, wings=True),
    ), {"operation": "puddling", "pattern": "C"})

    (msg,) = decoded(bags, bags.route(route))

    assert route_from_msg(msg) == route


def test_a_route_with_an_unknown_segment_names_the_waypoint(message):
    msg = message("paddy_msgs/msg/Route")
    for segment in (0, 99):
        waypoint = message("paddy_msgs/msg/RouteWaypoint")
        waypoint.segment, waypoint.speed, waypoint.lbo = segment, 1.0, 0.1
        msg.waypoints.append(waypoint)

    with pytest.raises(RouteError, match="waypoint 1: unknown segment code 99"):
        route_from_msg(msg)


def test_a_field_reads_back_with_its_entrance_and_georeference(bags):
    paddy = rectangle(40.0, 20.0, entrance=(0.0, 10.0), georef=GEOREF, name="north paddy")

    (msg,) = decoded(bags, bags.field(paddy))
    field = field_from_msg(msg)

    np.testing.assert_allclose(field.vertices, paddy.vertices)
    assert (field.entrance.x, field.entrance.y) == (0.0, 10.0)
    assert field.georef == GEOREF and field.name == "north paddy"


def test_a_field_without_crs_or_origin_has_no_georeference(bags):
    (msg,) = decoded(bags, bags.field(rectangle(40.0, 20.0)))

    assert field_from_msg(msg).georef is None


def test_a_wgs84_field_is_projected_about_its_vertices(message):
    msg = message("paddy_msgs/msg/FieldBoundary")
    msg.frame = FRAME_WGS84
    for lon, lat in ((127.0, 36.0), (127.0005, 36.0), (127.0005, 36.0002)):
        point = message("geometry_msgs/msg/Point")
        point.x, point.y = lon, lat
        msg.vertices.append(point)

    field = field_from_msg(msg)

    # 0.0005 deg of longitude at 36 N: 111.32 km * cos 36 deg * 0.0005 = 45.0 m
    assert np.ptp(field.vertices[:, 0]) == pytest.approx(45.0, rel=0.01)
    assert field.georef.has_crs


@pytest.mark.parametrize(("frame", "vertices", "message_"), [
    (0, [(0, 0), (1, 0)], "at least 3 vertices, got 2"),
    (7, [(0, 0), (1, 0), (1, 1)], "unknown FieldBoundary frame 7"),
    (FRAME_WGS84, [(0, 0), (1, 0), (1, 95)], "x = longitude, y = latitude"),
])
def test_an_unusable_field_is_refused(message, frame, vertices, message_):
    msg = message("paddy_msgs/msg/FieldBoundary")
    msg.frame = frame
    for x, y in vertices:
        point = message("geometry_msgs/msg/Point")
        point.x, point.y = float(x), float(y)
        msg.vertices.append(point)

    with pytest.raises(FieldError, match=message_):
        field_from_msg(msg)


@pytest.mark.parametrize("yaw", [0.0, 0.5, -2.0, math.pi - 1e-9])
def test_a_yaw_quaternion_gives_its_yaw(message, yaw):
    q = message("geometry_msgs/msg/Quaternion")
    q.z, q.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)

    assert quaternion_to_yaw(q) == pytest.approx(yaw)
