"""The planner node as a process: serves plans, refuses bad requests and keeps serving."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import Point
from paddy_bridge.convert import field_to_msg, route_from_msg
from paddy_msgs.msg import FieldBoundary, Route
from paddy_msgs.srv import PlanCoverage
from rclpy.qos import DurabilityPolicy, QoSProfile

from paddy.field import default_field
from paddy.planning.request import PlanRequest, plan

from .graph import call, node_action, spin_until

pytestmark = pytest.mark.ros
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


@pytest.fixture
def planner(client, start_graph):
    start_graph(node_action("paddy_planner", "planner"))
    service = client.create_client(PlanCoverage, "plan_coverage")
    assert spin_until(client, lambda: service.service_is_ready(), timeout_s=20.0)
    return service


def _request(field_msg: FieldBoundary, **fields) -> PlanCoverage.Request:
    request = PlanCoverage.Request(field=field_msg)
    for name, value in fields.items():
        setattr(request, name, value)
    return request


BAD_REQUESTS = [
    # (what is wrong, request fields, words the message must contain)
    ("two vertices", {"vertices": [Point(x=0.0), Point(x=50.0)]}, "at least 3"),
    ("a bow-tie", {"vertices": [Point(x=0.0, y=0.0), Point(x=60.0, y=60.0),
                                Point(x=60.0, y=0.0), Point(x=0.0, y=60.0)]}, "simple polygon"),
]


@pytest.mark.parametrize(
    ("case", "field_fields", "words"), BAD_REQUESTS, ids=[c[0] for c in BAD_REQUESTS]
)
def test_planner_refuses_a_bad_field_and_keeps_serving(client, planner, case, field_fields, words):
    bad = FieldBoundary(**field_fields)
    response = call(client, planner, _request(bad))
    assert not response.success
    assert words in response.message
    # Still serving: the default field plans.
    good = call(client, planner, _request(field_to_msg(default_field())))
    assert good.success, good.message


def test_planner_refuses_an_unknown_operation_with_its_name(client, planner):
    response = call(client, planner, _request(field_to_msg(default_field()), operation="ploughing"))
    assert not response.success and "ploughing" in response.message


def test_service_round_trip_returns_the_route_the_core_plans(client, planner):
    received: list[Route] = []
    client.create_subscription(Route, "route", received.append, LATCHED)
    response = call(client, planner, _request(field_to_msg(default_field()), pattern="C"))
    assert response.success, response.message
    served = route_from_msg(response.route)
    local = plan(default_field(), PlanRequest(pattern="C"))
    assert len(served) == len(local)
    assert served.xy == pytest.approx(local.xy, abs=1e-9)
    assert [w.kind for w in served] == [w.kind for w in local]
    assert spin_until(client, lambda: bool(received))
    assert len(received[-1].waypoints) == len(local)



def _pose(x: float, y: float, yaw: float):
    from geometry_msgs.msg import Pose
    from paddy_bridge.convert import yaw_to_quaternion

    pose = Pose()
    pose.position.x, pose.position.y = x, y
    pose.orientation = yaw_to_quaternion(yaw)
    return pose


def test_entry_exit_service_replans_from_a_pose_to_the_entrance_and_refuses_nonsense(
    client, planner
):
    from paddy_msgs.msg import RouteWaypoint
    from paddy_msgs.srv import PlanEntryExit

    from paddy.planning.entry_exit import entrance_poses

    service = client.create_client(PlanEntryExit, "plan_entry_exit")
    assert spin_until(client, service.service_is_ready)
    field = default_field()
    _, out = entrance_poses(field)
    request = PlanEntryExit.Request(
        field=field_to_msg(field), start=_pose(45.0, 40.0, 0.0), goal=_pose(out.x, out.y, out.yaw),
        segment=RouteWaypoint.EXIT,
    )
    response = call(client, service, request)
    assert response.success, response.message
    route = route_from_msg(response.route)
    assert route[0].x == pytest.approx(45.0, abs=0.15)
    assert route[-1].x == pytest.approx(out.x, abs=0.15)
    assert route[-1].y == pytest.approx(out.y, abs=0.15)
    assert {w.kind.value for w in route} == {"exit"}
    # a segment kind that is not entry or exit is refused with the reason
    request.segment = RouteWaypoint.INNER_TRACK
    refused = call(client, service, request)
    assert not refused.success and "ENTRY or EXIT" in refused.message
