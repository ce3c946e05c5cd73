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

