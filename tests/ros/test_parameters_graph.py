"""Nodes given bad parameters refuse them, say why (error log and `/diagnostics`), keep the
value in use, and keep serving."""

from __future__ import annotations

import dataclasses
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from paddy_bridge.node import ConfigParameters
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter as RclpyParameter
from std_srvs.srv import Trigger

from paddy.errors import ConfigError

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


def _double(value: float) -> ParameterValue:
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)


class Parameters:
    """A node's parameter services, called from the test's client node."""

    def __init__(self, client, node: str) -> None:
        self._client = client
        self._get = client.create_client(GetParameters, f"{node}/get_parameters")
        self._set = client.create_client(SetParameters, f"{node}/set_parameters")
        self._describe = client.create_client(DescribeParameters, f"{node}/describe_parameters")
        assert spin_until(client, self._set.service_is_ready, timeout_s=20.0)

    def get(self, *names: str) -> list[float]:
        values = call(self._client, self._get, GetParameters.Request(names=list(names))).values
        return [v.double_value for v in values]

    def set(self, name: str, value: float):
        request = SetParameters.Request(parameters=[Parameter(name=name, value=_double(value))])
        return call(self._client, self._set, request).results[0]

    def describe(self, name: str):
        request = DescribeParameters.Request(names=[name])
        return call(self._client, self._describe, request).descriptors[0]


def _parameter_status(client, node: str, config: str, key: str) -> DiagnosticStatus:
    """The next `/diagnostics` status of `node`'s `config` parameters that names `key`."""
    seen: list[DiagnosticStatus] = []
    subscription = client.create_subscription(
        DiagnosticArray, "/diagnostics", lambda msg: seen.extend(msg.status), 10)
    try:
        def found() -> bool:
            return any(s.name == f"{node}: {config} parameters"
                       and key in {v.key for v in s.values} for s in seen)

        assert spin_until(client, found, timeout_s=10.0), [s.name for s in seen]
    finally:
        client.destroy_subscription(subscription)
    return next(s for s in seen if key in {v.key for v in s.values})


def test_a_tracker_started_with_refused_values_runs_on_the_defaults_and_says_why(
    client, start_graph
):
    # lookahead_m outside its range; creep_speed_mps and stopped_speed_mps each in range,
    # impossible together (the creep speed must exceed the stopped speed)
    graph = start_graph(node_action("paddy_tracker", "tracker", params={
        "lookahead_m": -1.0, "creep_speed_mps": 0.1, "stopped_speed_mps": 0.1,
    }))
    tracker = Parameters(client, "tracker")
    text = _wait_for_log(graph, "tracker", "refused creep_speed_mps = 0.1")
    assert "refused lookahead_m: Parameter lookahead_m out of range" in text
    assert "keeps its default 5.0" in text and "keeps its default 0.15" in text
    assert "must exceed stopped_speed_mps 0.1" in text
    # what get shows is what the tracker uses: the defaults, and the override that fits
    # (declared first: stopped_speed_mps)
    assert tracker.get("lookahead_m", "creep_speed_mps", "stopped_speed_mps") == [5.0, 0.15, 0.1]
    status = _parameter_status(client, "tracker", "TrackerConfig", "lookahead_m")
    assert status.level == DiagnosticStatus.WARN
    assert {v.key for v in status.values} == {"lookahead_m", "creep_speed_mps"}
    # still serving: without a pose the tracker will not start, and says why
    start = client.create_client(Trigger, "tracker/start")
    assert spin_until(client, start.service_is_ready)
    response = call(client, start, Trigger.Request())
    assert not response.success and "no pose" in response.message
    # the range rclpy enforces is the one `ros2 param describe` shows
    (bounds,) = tracker.describe("lookahead_m").floating_point_range
    assert (bounds.from_value, bounds.to_value) == (0.5, 20.0)
    # a value that now fits is accepted, and the refusal leaves the diagnostics
    assert tracker.set("lookahead_m", 4.0).successful
    assert tracker.get("lookahead_m") == [4.0]
    status = _parameter_status(client, "tracker", "TrackerConfig", "creep_speed_mps")
    assert {v.key for v in status.values} == {"creep_speed_mps"}
    assert not graph.failed()


def test_setting_a_refused_value_at_run_time_keeps_the_previous_one(client, start_graph):
    graph = start_graph(node_action("paddy_drivers", "cmd_watchdog"))
    watchdog = Parameters(client, "cmd_watchdog")
    # outside the range (rclpy refuses it; the node says so too)
    result = watchdog.set("timeout_s", -0.5)
    assert not result.successful
    assert "timeout_s" in result.reason and "-0.5" in result.reason
    _wait_for_log(graph, "cmd_watchdog", "refused timeout_s = -0.5: outside its range")
    # each in range, but at 4 Hz a timeout of 0.1 s expires between two checks
    assert watchdog.set("rate_hz", 4.0).successful
    result = watchdog.set("timeout_s", 0.1)
    assert not result.successful and "checks less often than the timeout" in result.reason
    assert "keeps timeout_s 0.25" in result.reason
    assert watchdog.get("timeout_s", "rate_hz") == [0.25, 4.0]
    status = _parameter_status(client, "cmd_watchdog", "WatchdogConfig", "timeout_s")
    assert status.level == DiagnosticStatus.WARN
    # a good value is still accepted afterwards: the node kept running
    assert watchdog.set("timeout_s", 0.5).successful
    assert watchdog.get("timeout_s") == [0.5]
    assert not graph.failed()


@dataclasses.dataclass(frozen=True)
class Dial:
    """A config with read-only fields, as a driver's port and baud rate are."""

    port: str = dataclasses.field(default="/dev/ttyUSB0", metadata={"read_only": True})
    baud: int = dataclasses.field(default=57600, metadata={"range": (9600, 4_000_000),
                                                          "read_only": True})

    def __post_init__(self) -> None:
        if not self.port.startswith("/dev/"):
            raise ConfigError(f"port {self.port!r} is no device")


def test_a_read_only_parameter_refused_at_start_up_keeps_its_default_and_stays_read_only(
        client):
    node = Node("dial", context=client.context, parameter_overrides=[
        RclpyParameter("port", value="COM3"), RclpyParameter("baud", value=5)])
    try:
        parameters = ConfigParameters(node, Dial)
        assert parameters.config == Dial()
        assert [node.get_parameter(n).value for n in ("port", "baud")] == ["/dev/ttyUSB0", 57600]
        assert node.describe_parameter("port").read_only
        assert node.describe_parameter("baud").read_only
        assert not node.set_parameters([RclpyParameter("port", value="/dev/ttyS1")])[0].successful
    finally:
        node.destroy_node()
