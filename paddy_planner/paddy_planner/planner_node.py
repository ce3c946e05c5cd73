"""planner: plans routes for the tablet and publishes the one to drive.

Services
  plan_coverage    paddy_msgs/PlanCoverage   complete-coverage route (tillage | puddling),
                                             with entry and exit when asked
  plan_entry_exit  paddy_msgs/PlanEntryExit  a path between two poses inside the field
Publishes (transient local: late subscribers get the last one)
  route            paddy_msgs/Route          the last successful coverage plan
  route_path       nav_msgs/Path             the same, for RViz and generic tools
  field_boundary   paddy_msgs/FieldBoundary  the field it was planned for

A bad request gets success=false and a message saying what is wrong; the node keeps serving.
Request numbers left 0 (or NaN) take this node's parameters, which default to the
dissertation's machine (TX853, rotary 2.2 m, harrow 2.4/5.64 m, R 4 m, 4/2 km/h).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
import traceback

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from nav_msgs.msg import Path
from paddy_bridge.convert import (
    field_from_msg,
    field_to_msg,
    pose_to_xy_yaw,
    route_to_msg,
    route_to_path,
)
from paddy_bridge.node import ConfigParameters, run
from paddy_msgs.msg import FieldBoundary
from paddy_msgs.msg import Route as RouteMsg
from paddy_msgs.srv import PlanCoverage, PlanEntryExit
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from std_msgs.msg import Header

from paddy.errors import PaddyError
from paddy.planning.entry_exit import Pose2D, plan_path
from paddy.planning.request import PlanRequest, plan
from paddy.route import Route, SegmentKind

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _given(value: float) -> bool:
    """A request number that overrides the default: non-zero and not NaN."""
    return value != 0.0 and not math.isnan(value)


def request_from_msg(msg: PlanCoverage.Request, defaults: PlanRequest) -> PlanRequest:
    """The core planning request; zero/NaN/empty fields keep `defaults`."""
    changes: dict = {}
    if msg.operation:
        changes["operation"] = msg.operation
    if msg.pattern:
        changes["pattern"] = msg.pattern
    if msg.sequence:
        changes["sequence"] = msg.sequence
    for name in ("implement_width", "wings_width", "min_turn_radius", "overlap_init",
                 "overlap_min", "work_speed", "turn_speed", "lbo", "start_weight",
                 "end_weight"):
        value = getattr(msg, name)
        if _given(value):
            changes[PlanRequest.FIELD_OF_SERVICE[name]] = value
    if msg.use_driving_angle:
        changes["driving_angle_rad"] = msg.driving_angle
    if msg.search_driving_angle:
        changes["search_driving_angle"] = True
    if msg.headland_passes:
        changes["headland_passes"] = int(msg.headland_passes)
    if msg.plan_entry_exit:
        changes["entry_exit"] = True
    if msg.seed:
        changes["seed"] = int(msg.seed)
    return defaults.replace(**changes)


class PlannerNode(Node):
    def __init__(self) -> None:
        super().__init__("planner")
        self._defaults = ConfigParameters(self, PlanRequest)
        self._route_pub = self.create_publisher(RouteMsg, "route", LATCHED)
        self._path_pub = self.create_publisher(Path, "route_path", LATCHED)
        self._field_pub = self.create_publisher(FieldBoundary, "field_boundary", LATCHED)
        self.create_service(PlanCoverage, "plan_coverage", self._on_plan_coverage)
        self.create_service(PlanEntryExit, "plan_entry_exit", self._on_plan_entry_exit)
        self.get_logger().info("planner ready: services plan_coverage, plan_entry_exit")

    def _header(self) -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id="map")

    def _on_plan_coverage(
        self, request: PlanCoverage.Request, response: PlanCoverage.Response
    ) -> PlanCoverage.Response:
        began = time.perf_counter()
        try:
            field = field_from_msg(request.field)
            route = plan(field, request_from_msg(request, self._defaults.config))
        except PaddyError as exc:
            return self._refuse(response, str(exc))
        except Exception as exc:  # a planner bug must not take the service down
            self.get_logger().error(f"planner failed: {exc}\n{traceback.format_exc()}")
            return self._refuse(response, f"internal planner error: {exc!r}")
        header = self._header()
        response.success = True
        response.message = (
            f"{route.info.get('operation', '')} route: {len(route)} waypoints, "
            f"{route.predicted()['distance_m']['total']:.1f} m"
        )
        response.route = route_to_msg(route, header=header, georef=field.georef)
        response.diagnostics = [self._diagnostic(route, time.perf_counter() - began)]
        self._route_pub.publish(response.route)
        self._path_pub.publish(route_to_path(route, header=header))
        self._field_pub.publish(field_to_msg(field, header=header))
        self.get_logger().info(f"planned {field.name}: {response.message}")
        return response

    def _on_plan_entry_exit(
        self, request: PlanEntryExit.Request, response: PlanEntryExit.Response
    ) -> PlanEntryExit.Response:
        defaults = self._defaults.config
        try:
            field = field_from_msg(request.field)
            kind = SegmentKind.from_code(request.segment)
            if kind not in (SegmentKind.ENTRY, SegmentKind.EXIT):
                raise PaddyError(f"segment must be ENTRY or EXIT, got {kind.value}")
            machine = defaults.replace(**{
                attribute: value for attribute, value in (
                    ("implement_width_m", request.implement_width),
                    ("min_turn_radius_m", request.min_turn_radius),
                    ("work_speed_mps", request.speed), ("turn_speed_mps", request.turn_speed),
                ) if _given(value)
            })
            config = dataclasses.replace(
                machine.entry_exit_config(), u_obstacles=not request.disable_u_obstacles,
                **{attribute: value for attribute, value in (
                    ("lookahead_m", request.lookahead), ("grid_m", request.grid_resolution),
                ) if _given(value)},
            )
            start = Pose2D(*pose_to_xy_yaw(request.start))
            goal = Pose2D(*pose_to_xy_yaw(request.goal))
            # leaving a work line may need a short reverse first, as the exit path does
            result = plan_path(field, start, goal, config, kind=kind,
                               reverse_at_start=kind is SegmentKind.EXIT)
        except PaddyError as exc:
            response.success, response.message = False, str(exc)
            self.get_logger().warning(f"entry-exit request refused: {exc}")
            return response
        except Exception as exc:  # a planner bug must not take the service down
            self.get_logger().error(f"entry-exit planner failed: {exc}\n{traceback.format_exc()}")
            response.success, response.message = False, f"internal planner error: {exc!r}"
            return response
        response.success = True
        response.message = f"{kind.value} path: {len(result.route)} waypoints"
        response.route = route_to_msg(result.route, header=self._header(), georef=field.georef)
        return response

    def _refuse(self, response: PlanCoverage.Response, message: str) -> PlanCoverage.Response:
        self.get_logger().warning(f"coverage request refused: {message}")
        response.success, response.message = False, message
        response.diagnostics = [DiagnosticStatus(
            level=DiagnosticStatus.ERROR, name="planner", message=message,
        )]
        return response

    @staticmethod
    def _diagnostic(route: Route, seconds: float) -> DiagnosticStatus:
        info = route.info
        values = [KeyValue(key="service_s", value=f"{seconds:.3f}")]
        values += [
            KeyValue(key=key, value=str(info[key]))
            for key in ("n_h", "n_i", "w_o_m", "plan_ms", "pattern", "sequence")
            if key in info
        ]
        return DiagnosticStatus(level=DiagnosticStatus.OK, name="planner", message="planned",
                                values=values)


def main(args: list[str] | None = None) -> int:
    return run(PlannerNode, args)


if __name__ == "__main__":
    sys.exit(main())
