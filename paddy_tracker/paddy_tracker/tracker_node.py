"""tracker: follows the current route from GNSS/INS pose; commands steering, speed, hitch.

Subscribes
  route            paddy_msgs/Route        (transient local: the planner's latest route)
  ins/odometry     nav_msgs/Odometry       (sensor QoS; rear-axle centre in `map`)
  ins/nav_sat_fix  sensor_msgs/NavSatFix   (sensor QoS; RTK fixed = STATUS_GBAS_FIX)
  estop            std_msgs/Bool           (true engages the e-stop; false releases it)
Publishes
  cmd              paddy_msgs/VehicleCommand   (one per control step)
  tracking_status  paddy_msgs/TrackingStatus
  /diagnostics     diagnostic_msgs/DiagnosticArray (1 Hz): tracking, and the machine
Parameters
  `TrackerConfig`'s, and machine_file (read only; `paddy_bridge.node.NodeMachine`)
Services
  ~/start, ~/resume  std_srvs/Trigger

The control step runs on every pose, and a timer runs it with the last pose once no step has
come for `WATCH_S` (and every `WATCH_S` after), so a stale pose is noticed (the core tracker
then enters SAFE_STOP); while poses come (20 Hz) it steps on them alone, once each, as
`simulate` does.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from paddy_bridge.convert import fill_status_msg, set_stamp
from paddy_bridge.node import LATCHED, RECORDED, ConfigParameters, NodeMachine, NodeMain
from paddy_msgs.msg import Route as RouteMsg
from paddy_msgs.msg import TrackingStatus, VehicleCommand
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import NavSatFix, NavSatStatus
from std_msgs.msg import Bool, Header
from std_srvs.srv import Trigger

from paddy.cdr import CdrError, VehicleCommandWriter, nav_sat_fix_status, odometry_pose
from paddy.errors import PaddyError
from paddy.messages import route_from_msg
from paddy.signals import PoseSample
from paddy.tracking.records import TrackerState, TrackerStatus
from paddy.tracking.tracker import Tracker, TrackerConfig

WATCH_S = 0.1
"""The timer steps with the last pose once no step has come for this long; every step
restarts it, so while poses come (in lockstep, one per /clock period) it never fires."""


def status_name(tracker: str) -> str:
    """The name of the `/diagnostics` status of the tracker node called `tracker`."""
    return f"{tracker}: tracking"


@dataclass(frozen=True)
class TrackingProgress:
    """How far the tracker is, as its 1 Hz `/diagnostics` status says (a follower that
    needs no 20 Hz tracking_status, each of which costs the lockstep loop a delivery)."""

    stamp_s: float
    """The status's time, s (the tracker's clock)."""
    state: TrackerState
    waypoint_index: int
    waypoint_count: int
    lateral_error_m: float
    reason: str

    @classmethod
    def from_status(cls, status: DiagnosticStatus, stamp_s: float) -> TrackingProgress | None:
        """The progress a tracker's `status` gives, None before its first step."""
        values = {kv.key: kv.value for kv in status.values}
        if "waypoint" not in values:
            return None
        index, count = (int(v) for v in values["waypoint"].split("/"))
        state = TrackerState[values["state"]]
        return cls(stamp_s=stamp_s, state=state, waypoint_index=index, waypoint_count=count,
                   lateral_error_m=float(values["lateral_error_m"]),
                   reason="" if status.message == state.name else status.message)


class TrackerNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        """`kwargs`: rclpy `Node`'s (e.g. cli_args, use_global_arguments)."""
        super().__init__("tracker", **kwargs)
        self._machine = NodeMachine(self)
        self._params = ConfigParameters(self, TrackerConfig)
        self._params.on_change(self._reconfigure)
        self._machine.implement(self._params.config.implement)  # (read only) or the node ends
        self._tracker = self._new_tracker(self._params.config)
        self._pose: PoseSample | None = None
        self._rtk_fixed = False
        self._pending_config: TrackerConfig | None = None
        self._last_status: TrackerStatus | None = None
        # the status refilled every step (publishing copies it out); the command serialized
        # by paddy.cdr (published as bytes)
        self._cmd_writer = VehicleCommandWriter("map")
        self._status_msg = TrackingStatus(header=Header(frame_id="map"))
        self._cmd = self.create_publisher(VehicleCommand, "cmd", 10)
        self._status = self.create_publisher(TrackingStatus, "tracking_status", RECORDED)
        self._diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(RouteMsg, "route", self._on_route, LATCHED)
        sensor = qos_profile_sensor_data
        # serialized: the step needs five numbers of the pose (`paddy.cdr`), not rclpy's
        # whole message
        self.create_subscription(Odometry, "ins/odometry", self._on_odometry, sensor, raw=True)
        self.create_subscription(NavSatFix, "ins/nav_sat_fix", self._on_fix, sensor, raw=True)
        self.create_subscription(Bool, "estop", self._on_estop, 10)
        self.create_service(Trigger, "~/start", self._on_start)
        self.create_service(Trigger, "~/resume", self._on_resume)
        self._watch = self.create_timer(WATCH_S, self._on_watch)
        self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(
            f"tracker ready: look-ahead {self._params.config.lookahead_m} m, pose timeout "
            f"{self._params.config.pose_timeout_s} s; waiting for a route"
        )

    def _new_tracker(self, config: TrackerConfig) -> Tracker:
        return Tracker(config, machine=self._machine.machine)

    def _reconfigure(self, config: TrackerConfig) -> None:
        if self._tracker.state == TrackerState.FOLLOWING:
            self.get_logger().warning("new tracker parameters take effect with the next route")
        self._pending_config = config

    # --- inputs --------------------------------------------------------------------------

    def _on_route(self, msg: RouteMsg) -> None:
        try:
            route = route_from_msg(msg)
            if self._pending_config is not None and self._tracker.state != TrackerState.FOLLOWING:
                self._tracker = self._new_tracker(self._pending_config)
                self._pending_config = None
            self._tracker.load(route)
        except PaddyError as exc:
            self.get_logger().error(f"route refused: {exc}")
            return
        self.get_logger().info(f"route loaded: {len(route)} waypoints ({msg.operation})")
        if self._pose is not None:
            self._step()

    def _on_fix(self, data: bytes) -> None:
        try:
            self._rtk_fixed = nav_sat_fix_status(data) == NavSatStatus.STATUS_GBAS_FIX
        except CdrError as exc:
            self.get_logger().error(f"ins/nav_sat_fix ignored: {exc}", throttle_duration_sec=5.0)

    def _on_odometry(self, data: bytes) -> None:
        try:
            pose = odometry_pose(data)
        except CdrError as exc:
            self.get_logger().error(f"ins/odometry ignored: {exc}", throttle_duration_sec=5.0)
            return
        self._pose = PoseSample(x=pose.x, y=pose.y, yaw=pose.yaw, speed=pose.speed,
                                stamp_s=pose.stamp_s, rtk_fixed=self._rtk_fixed)
        self._step()

    def _on_estop(self, msg: Bool) -> None:
        self._tracker.estop(msg.data)
        self.get_logger().warning("e-stop engaged" if msg.data else "e-stop released")
        if self._pose is not None:
            self._step()

    def _on_watch(self) -> None:
        if self._pose is not None:
            self._step()

    # --- services ------------------------------------------------------------------------

    def _on_start(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self._pose is None:
            response.success, response.message = False, "no pose received yet"
        else:
            response.success = self._tracker.start()
            response.message = (
                "following" if response.success
                else f"cannot start in state {self._tracker.state.name}"
            )
        self.get_logger().info(f"start: {response.message}")
        return response

    def _on_resume(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success = self._tracker.resume()
        state = self._tracker.state.name
        response.message = "following" if response.success else f"cannot resume in state {state}"
        self.get_logger().info(f"resume: {response.message}")
        return response

    # --- outputs -------------------------------------------------------------------------

    def _step(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        now = now_ns * 1e-9
        self._watch.reset()
        before = self._tracker.state
        command, status = self._tracker.step(self._pose, now)
        if status.state != before:
            self.get_logger().info(f"{before.name} -> {status.state.name} {status.reason}")
        # The command answers this pose: stamped with the pose's time (VehicleCommand.msg).
        sec, nanosec = divmod(round(self._pose.stamp_s * 1e9), 1_000_000_000)
        self._cmd.publish(self._cmd_writer.write(sec, nanosec, command))
        set_stamp(self._status_msg.header, now_ns)
        fill_status_msg(self._status_msg, status)
        self._status.publish(self._status_msg)
        self._last_status = status

    def _publish_diagnostics(self) -> None:
        status = self._last_status
        state = self._tracker.state
        level = DiagnosticStatus.ERROR if state == TrackerState.SAFE_STOP else DiagnosticStatus.OK
        values = [KeyValue(key="state", value=state.name)]
        if status is not None:
            values += [
                KeyValue(key="lateral_error_m", value=f"{status.lateral_error_m:.3f}"),
                KeyValue(key="waypoint", value=f"{status.waypoint_index}/{status.waypoint_count}"),
            ]
        message = state.name if status is None or not status.reason else status.reason
        diag = DiagnosticStatus(name=status_name(self.get_name()), hardware_id="tractor",
                                level=level, message=message, values=values)
        header = Header(stamp=self.get_clock().now().to_msg())
        self._diagnostics.publish(DiagnosticArray(header=header, status=[diag]))


main = NodeMain(TrackerNode)
"""The `tracker` executable."""


if __name__ == "__main__":
    sys.exit(main())
