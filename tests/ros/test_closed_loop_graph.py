"""Simulator, watchdog and tracker as processes: the tractor drives, and every safety
transition that crosses the graph ends in the safe state until an explicit resume."""

from __future__ import annotations

import pytest
from nav_msgs.msg import Odometry
from paddy_bridge.convert import route_to_msg
from paddy_msgs.msg import Route, TrackingStatus, VehicleCommand
from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
from std_msgs.msg import Bool, Header
from std_srvs.srv import SetBool, Trigger

from paddy.sim.scenario import straight_route
from paddy.tracking.records import TrackerState

from .graph import call, node_action, spin_until

pytestmark = pytest.mark.ros
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Loop:
    """The client's view of the running loop."""

    def __init__(self, client):
        self.client = client
        self.status: TrackingStatus | None = None
        self.command: VehicleCommand | None = None
        client.create_subscription(TrackingStatus, "tracking_status", self._on_status, 10)
        client.create_subscription(VehicleCommand, "cmd_safe", self._on_command, 10)
        self.route = client.create_publisher(Route, "route", LATCHED)
        self.estop = client.create_publisher(Bool, "estop", 10)
        self.start = client.create_client(Trigger, "tracker/start")
        self.resume = client.create_client(Trigger, "tracker/resume")
        self.dropout = client.create_client(SetBool, "simulator/set_dropout")
        self.rtk = client.create_client(SetBool, "simulator/set_rtk_fixed")

    def _on_status(self, msg: TrackingStatus) -> None:
        self.status = msg

    def _on_command(self, msg: VehicleCommand) -> None:
        self.command = msg

    def state_is(self, state: TrackerState, timeout_s: float = 20.0) -> bool:
        return spin_until(
            self.client, lambda: self.status is not None and self.status.state == state, timeout_s
        )

    def driving(self) -> bool:
        return spin_until(
            self.client,
            lambda: self.command is not None and not self.command.safe_stop
            and self.command.speed > 0.5,
        )

    def __repr__(self) -> str:
        """What the client last saw, for a failed assertion's message."""
        status = "no status" if self.status is None else (
            f"state {TrackerState(self.status.state).name} reason {self.status.reason!r}"
        )
        command = "no command" if self.command is None else (
            f"command speed {self.command.speed:.2f} safe_stop {self.command.safe_stop}"
        )
        return f"Loop({status}; {command})"

    def stopped(self) -> bool:
        """The actuators get the safe state: speed 0, neutral, safe_stop set."""
        return spin_until(
            self.client,
            lambda: self.command is not None and self.command.safe_stop
            and self.command.speed == 0.0 and self.command.direction == VehicleCommand.NEUTRAL,
        )


@pytest.fixture
def loop(client, start_graph) -> Loop:
    start_graph(
        node_action("paddy_sim", "simulator", params={"soil": "dry"}, remaps={"cmd": "cmd_safe"}),
        node_action("paddy_drivers", "cmd_watchdog"),
        # A pose timeout well above DDS delays on a loaded 2-core CI machine: this graph tests
        # the transitions; the 0.3 s default is tested against the core tracker.
        node_action("paddy_tracker", "tracker", params={"pose_timeout_s": 1.0}),
    )
    view = Loop(client)
    for service in (view.start, view.resume, view.dropout, view.rtk):
        assert spin_until(client, service.service_is_ready, timeout_s=20.0), service.srv_name
    view.route.publish(route_to_msg(straight_route(60.0), header=Header(frame_id="map")))
    assert view.state_is(TrackerState.READY), view
    assert call(client, view.start, Trigger.Request()).success
    assert view.state_is(TrackerState.FOLLOWING), view
    assert view.driving(), view
    return view


def test_a_gnss_dropout_stops_the_tractor_and_only_resume_restarts_it(client, loop):
    assert call(client, loop.dropout, SetBool.Request(data=True)).success
    assert loop.state_is(TrackerState.SAFE_STOP, timeout_s=5.0), loop
    assert "pose stale" in loop.status.reason
    assert loop.stopped(), loop
    hitch_before = loop.command.hitch_down
    # Poses come back: the tractor stays stopped until resume is asked for.
    assert call(client, loop.dropout, SetBool.Request(data=False)).success
    assert not spin_until(client, lambda: loop.status.state != TrackerState.SAFE_STOP, 2.0)
    assert loop.command.hitch_down == hitch_before  # nothing raised or lowered
    assert call(client, loop.resume, Trigger.Request()).success
    assert loop.state_is(TrackerState.FOLLOWING), loop
    assert loop.driving(), loop


def test_losing_the_rtk_fix_stops_the_tractor(client, loop):
    assert call(client, loop.rtk, SetBool.Request(data=False)).success
    assert loop.state_is(TrackerState.SAFE_STOP, timeout_s=5.0), loop
    assert "RTK" in loop.status.reason
    assert loop.stopped(), loop
    # With RTK still lost, a resume is tried and stops again at once.
    call(client, loop.resume, Trigger.Request())
    assert loop.state_is(TrackerState.SAFE_STOP, timeout_s=5.0), loop


def test_the_estop_topic_stops_the_tractor_and_blocks_resume_while_engaged(client, loop):
    loop.estop.publish(Bool(data=True))
    assert loop.state_is(TrackerState.SAFE_STOP, timeout_s=5.0), loop
    assert loop.status.reason == "e-stop"
    assert loop.stopped(), loop
    assert not call(client, loop.resume, Trigger.Request()).success
    loop.estop.publish(Bool(data=False))
    assert spin_until(client, lambda: call(client, loop.resume, Trigger.Request()).success, 5.0)
    assert loop.driving(), loop


def test_a_corrupt_pose_message_is_ignored_and_the_tractor_drives_on(client, loop):
    corrupt = client.create_publisher(Odometry, "ins/odometry", qos_profile_sensor_data)
    for data in (b"", b"\x00\x01\x00\x00\x07", b"\x00\x09" + bytes(200)):
        for _ in range(5):
            corrupt.publish(data)  # serialized: what a broken driver or link might send
    assert not loop.state_is(TrackerState.SAFE_STOP, timeout_s=2.0), loop
    assert loop.status.state == TrackerState.FOLLOWING, loop
    assert loop.driving(), loop
