"""paddy_msgs builds and its types survive CDR serialisation unchanged."""

from __future__ import annotations

import math

import pytest
from paddy_msgs.action import PlanCoverage as PlanCoverageAction
from paddy_msgs.msg import (
    FieldBoundary,
    Route,
    RouteSummary,
    RouteWaypoint,
    TrackingStatus,
    VehicleCommand,
)
from paddy_msgs.srv import PlanCoverage, PlanEntryExit
from rclpy.serialization import deserialize_message, serialize_message

pytestmark = pytest.mark.ros


def _filled(msg_type):
    """An instance with every plain field set to a non-default value."""
    msg = msg_type()
    for i, (name, kind) in enumerate(msg_type.get_fields_and_field_types().items()):
        if kind in ("double", "float"):
            setattr(msg, name, 0.5 + i)
        elif kind.startswith(("uint", "int")):
            setattr(msg, name, i % 7 + 1)
        elif kind == "boolean":
            setattr(msg, name, True)
        elif kind == "string":
            setattr(msg, name, f"{name}-ü")
    return msg


MESSAGES = [
    FieldBoundary, Route, RouteSummary, RouteWaypoint, TrackingStatus, VehicleCommand,
    PlanCoverage.Request, PlanCoverage.Response, PlanEntryExit.Request, PlanEntryExit.Response,
    PlanCoverageAction.Goal, PlanCoverageAction.Result, PlanCoverageAction.Feedback,
]


@pytest.mark.parametrize("msg_type", MESSAGES, ids=lambda t: t.__name__)
def test_every_interface_round_trips_through_cdr(msg_type):
    msg = _filled(msg_type)
    assert deserialize_message(serialize_message(msg), msg_type) == msg


def test_a_route_with_waypoints_round_trips():
    waypoints = [
        RouteWaypoint(heading=0.1 * k, latitude=37.45 + k * 1e-6, longitude=math.nan,
                      lbo=0.1, speed=1.11, hitch_down=k % 2 == 0, reverse=k == 3,
                      segment=RouteWaypoint.CORNER_TURN)
        for k in range(5)
    ]
    route = Route(operation="tillage", pattern="C", waypoints=waypoints)
    back = deserialize_message(serialize_message(route), Route)
    assert [w.reverse for w in back.waypoints] == [False, False, False, True, False]
    assert back.waypoints[2].latitude == pytest.approx(37.450002)
    assert math.isnan(back.waypoints[0].longitude)


def test_segment_constants_match_the_core_segment_kinds():
    from paddy.route import SegmentKind

    for kind in SegmentKind:
        assert getattr(RouteWaypoint, kind.name) == kind.code


def test_the_coverage_action_carries_the_service_request_and_response_fields():
    # the goal is the request, field for field; the result is the response, then its extras
    goal = PlanCoverageAction.Goal.get_fields_and_field_types()
    assert goal == PlanCoverage.Request.get_fields_and_field_types()
    result = PlanCoverageAction.Result.get_fields_and_field_types()
    response = PlanCoverage.Response.get_fields_and_field_types()
    assert list(result.items())[: len(response)] == list(response.items())
    assert list(result)[len(response):] == ["planning_time", "error_code"]
    assert PlanCoverageAction.Feedback.get_fields_and_field_types() == {
        "stage": "string", "progress": "float", "elapsed": "builtin_interfaces/Duration",
    }


@pytest.mark.parametrize("request_type", [PlanCoverage.Request, PlanEntryExit.Request],
                         ids=lambda t: t.__name__)
def test_a_plan_request_names_the_implement_and_carries_no_machine_geometry(request_type):
    # widths, offsets and R are the planner's machine (its machine_file), never a request's
    fields = request_type.get_fields_and_field_types()
    assert fields["implement"] == "string"
    assert not {"implement_width", "wings_width", "min_turn_radius"} & set(fields)
