"""The planner node as a process: serves plans, refuses bad requests and keeps serving; a
plan past its time budget, a cancelled goal or a shutdown never delays anyone."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Point
from paddy_bridge.convert import field_to_msg
from paddy_msgs.action import PlanCoverage as PlanCoverageAction
from paddy_msgs.msg import FieldBoundary, Route
from paddy_msgs.srv import PlanCoverage
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
from rclpy.action import ActionClient
from rclpy.action.client import ClientGoalHandle
from rclpy.qos import DurabilityPolicy, QoSProfile

from paddy.field import default_field
from paddy.messages import route_from_msg
from paddy.planning.request import PlanRequest, plan

from .graph import call, node_action, process_gone, result_of, send_goal, spin_until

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


def test_planner_refuses_an_implement_its_machine_lacks_naming_those_it_has(client, planner):
    response = call(client, planner, _request(field_to_msg(default_field()), implement="plank"))
    assert not response.success
    assert "has no implement 'plank'; it has harrow, rotary" in response.message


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

    from paddy.planning.entry_exit.space import entrance_poses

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


# --- the action, the time budget, cancel and shutdown ------------------------------------------

SLOW = {"sequence": "exact"}
"""Minutes in the exact track order of the default field's C pattern (more than 30 s)."""
Result = PlanCoverageAction.Result


def _goal(**fields) -> PlanCoverageAction.Goal:
    goal = PlanCoverageAction.Goal(field=field_to_msg(default_field()))
    for name, value in fields.items():
        setattr(goal, name, value)
    return goal


def _seconds(duration) -> float:
    return duration.sec + 1e-9 * duration.nanosec


def _start_planner(client, start_graph, **params):
    graph = start_graph(node_action("paddy_planner", "planner", params=params or None))
    service = client.create_client(PlanCoverage, "plan_coverage")
    action = ActionClient(client, PlanCoverageAction, "compute_coverage_path")
    assert spin_until(client, lambda: service.service_is_ready() and action.server_is_ready(),
                      timeout_s=20.0)
    return graph, service, action


def _slow_goal_running(client, action) -> tuple[ClientGoalHandle, list]:
    """A SLOW goal sent and planning (its first feedback came): its handle and feedback."""
    feedback: list = []
    handle = send_goal(client, action, _goal(**SLOW), feedback)
    assert spin_until(client, lambda: bool(feedback), timeout_s=10.0), "no feedback"
    assert handle.status in (GoalStatus.STATUS_EXECUTING, GoalStatus.STATUS_ACCEPTED)
    return handle, feedback


def test_a_plan_past_its_budget_aborts_with_the_reason_and_never_delays_the_next_caller(
    client, start_graph
):
    graph, service, action = _start_planner(client, start_graph, plan_time_budget_s=3.0)
    slow, feedback = _slow_goal_running(client, action)
    # a valid request while the slow plan runs is answered while that plan still runs
    good = call(client, service, _request(field_to_msg(default_field())))
    assert good.success, good.message
    assert slow.status in (GoalStatus.STATUS_EXECUTING, GoalStatus.STATUS_ACCEPTED)
    # the slow goal aborts at its budget, saying so
    result = result_of(client, slow, timeout_s=15.0)
    assert result.status == GoalStatus.STATUS_ABORTED
    assert result.result.error_code == Result.TIMEOUT
    assert result.result.message == "planning exceeded its time budget of 3 s"
    assert not result.result.success
    assert feedback[-1].stage and 0.0 <= feedback[-1].progress <= 1.0
    assert _seconds(feedback[-1].elapsed) > 0.0
    # the service says the same of a plan past the budget, and the node keeps serving
    refused = call(client, service, _request(field_to_msg(default_field()), **SLOW))
    assert not refused.success
    assert refused.message == "planning exceeded its time budget of 3 s"
    again = result_of(client, send_goal(client, action, _goal()))
    assert again.status == GoalStatus.STATUS_SUCCEEDED and again.result.success
    assert again.result.error_code == Result.NONE and again.result.route.waypoints
    assert not graph.failed()


def test_a_cancelled_goal_ends_canceled_at_once_and_the_next_goal_is_served(client, start_graph):
    graph, _, action = _start_planner(client, start_graph)
    slow, _ = _slow_goal_running(client, action)
    cancel = slow.cancel_goal_async()
    assert spin_until(client, cancel.done)
    assert len(cancel.result().goals_canceling) == 1
    # the plan, minutes long without a budget, ends as cancelled, not as planned
    result = result_of(client, slow, timeout_s=10.0)
    assert result.status == GoalStatus.STATUS_CANCELED
    assert result.result.error_code == Result.CANCELED and not result.result.success
    served = result_of(client, send_goal(client, action, _goal(pattern="X")))
    assert served.status == GoalStatus.STATUS_SUCCEEDED, served.result.message
    assert route_from_msg(served.result.route).info["pattern"] == "X"
    assert not graph.failed()


def _children(pid: int) -> list[int]:
    """Processes whose parent is `pid` (from /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def test_sigterm_while_a_plan_runs_exits_0_at_once_and_kills_the_worker(client, start_graph):
    graph, _, action = _start_planner(client, start_graph)
    _slow_goal_running(client, action)
    node = graph.processes["planner"]
    workers = [w for server in _children(node.pid) for w in _children(server)]
    assert workers, "no worker process under the planner's fork server"
    node.send_signal(signal.SIGTERM)
    assert node.wait(10.0) == 0  # the plan, minutes long, is not waited for
    deadline = time.monotonic() + 2.0
    while not all(process_gone(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert all(process_gone(w) for w in workers), f"worker processes {workers} outlived the node"
    assert "Traceback" not in graph.logs["planner"].read_text()


def _set(client, name: str, value: ParameterValue):
    service = client.create_client(SetParameters, "planner/set_parameters")
    assert spin_until(client, service.service_is_ready)
    request = SetParameters.Request(parameters=[Parameter(name=name, value=value)])
    return call(client, service, request).results[0]


def _double(value: float) -> ParameterValue:
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)


def test_an_invalid_time_budget_is_refused_with_the_reason_and_the_old_one_kept(
    client, start_graph
):
    graph, _, _ = _start_planner(client, start_graph)
    describe = client.create_client(DescribeParameters, "planner/describe_parameters")
    assert spin_until(client, describe.service_is_ready)
    described = call(client, describe, DescribeParameters.Request(
        names=["plan_time_budget_s", "max_parallel_plans"])).descriptors
    budget_range = described[0].floating_point_range[0]
    assert (budget_range.from_value, budget_range.to_value) == (0.1, 3600.0)
    assert "time budget" in described[0].description and described[1].read_only
    for value, words in [
        (_double(-1.0), "out of range"),  # rclpy, from the descriptor's range
        (_double(1e5), "out of range"),
        (ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=0),
         "0 lies outside its range [0.1, 3600.0]"),  # an integer passes rclpy's range: ours
        (ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="soon"), "soon"),
    ]:
        result = _set(client, "plan_time_budget_s", value)
        assert not result.successful and "plan_time_budget_s" in result.reason, value
        assert words in result.reason
    get = client.create_client(GetParameters, "planner/get_parameters")
    kept = call(client, get, GetParameters.Request(names=["plan_time_budget_s"])).values[0]
    assert kept.double_value == 60.0  # refused, not replaced
    assert not _set(client, "max_parallel_plans", ParameterValue(
        type=ParameterType.PARAMETER_INTEGER, integer_value=4)).successful  # read only
    assert _set(client, "plan_time_budget_s", _double(30.0)).successful
    assert not graph.failed()


def test_a_planner_started_with_an_impossible_budget_logs_why_and_plans_on_the_default(
    client, start_graph
):
    graph, service, _ = _start_planner(client, start_graph, plan_time_budget_s=-5.0)
    text = graph.logs["planner"].read_text()
    assert "plan_time_budget_s" in text and "keeps its default 60.0" in text
    assert "time budget 60 s" in text
    assert call(client, service, _request(field_to_msg(default_field()))).success
