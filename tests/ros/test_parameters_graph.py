"""Nodes given bad parameters say so clearly and keep running."""

from __future__ import annotations

import time

import pytest
from paddy_msgs.msg import TrackingStatus
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from std_srvs.srv import Trigger

from .graph import call, node_action, spin_until

pytestmark = pytest.mark.ros


def _wait_for_log(graph, name: str, words: str, timeout_s: float = 15.0) -> str:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        text = graph.logs[name].read_text(errors="replace")
        if words in text:
            return text
        time.sleep(0.1)
    raise AssertionError(f"{name} never logged {words!r}; it logged:\n{text}")


def test_a_tracker_started_with_an_impossible_lookahead_logs_why_and_runs_on_defaults(
    client, start_graph
):
    graph = start_graph(node_action("paddy_tracker", "tracker", params={"lookahead_m": -1.0}))
    text = _wait_for_log(graph, "tracker", "using the defaults")
    assert "lookahead_m" in text
    statuses: list[TrackingStatus] = []
    client.create_subscription(TrackingStatus, "tracking_status", statuses.append, 10)
    start = client.create_client(Trigger, "tracker/start")
    assert spin_until(client, start.service_is_ready)  # alive and serving
    # Without a pose the tracker will not start, and says why.
    response = call(client, start, Trigger.Request())
    assert not response.success and "no pose" in response.message
    assert not graph.failed()


def test_setting_an_impossible_parameter_is_rejected_with_the_reason(client, start_graph):
    graph = start_graph(node_action("paddy_drivers", "cmd_watchdog"))
    service = client.create_client(SetParameters, "cmd_watchdog/set_parameters")
    assert spin_until(client, service.service_is_ready, timeout_s=20.0)
    request = SetParameters.Request(parameters=[Parameter(
        name="timeout_s",
        value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=-0.5),
    )])
    result = call(client, service, request).results[0]
    assert not result.successful
    assert "timeout_s" in result.reason and "-0.5" in result.reason
    # A good value is still accepted afterwards: the node kept running.
    request.parameters[0].value.double_value = 0.5
    assert call(client, service, request).results[0].successful
    assert not graph.failed()
