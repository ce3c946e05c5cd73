"""planner: plans routes for the tablet and publishes the one to drive.

Action
  compute_coverage_path  paddy_msgs/PlanCoverage  the coverage route as a goal (the name
                         opennav_coverage uses): feedback (stage, progress 0..1, elapsed),
                         cancel; aborts with TIMEOUT past the time budget
Services (quick calls; same planners, same budget)
  plan_coverage    paddy_msgs/PlanCoverage   complete-coverage route (tillage | puddling),
                                             with entry and exit when asked
  plan_entry_exit  paddy_msgs/PlanEntryExit  a path between two poses inside the field
Publishes (transient local: late subscribers get the last one)
  route            paddy_msgs/Route          the last successful coverage plan
  route_path       nav_msgs/Path             the same, for RViz and generic tools
  field_boundary   paddy_msgs/FieldBoundary  the field it was planned for
  /diagnostics     diagnostic_msgs/DiagnosticArray (1 Hz): the machine planned for
Parameters
  the request defaults (`PlanRequest` fields), `PlannerLimits`: plan_time_budget_s,
  max_parallel_plans, and machine_file (read only; `paddy_bridge.node.NodeMachine`)

A bad request gets success=false and a message saying what is wrong; the node keeps serving.
Request numbers left 0 (or NaN) take this node's parameters (the dissertation's 4/2 km/h).
The tractor and implement geometry is the machine's: a request picks an implement by name.

No plan runs on the executor: each one runs in a worker process (`paddy_planner.workers`)
that is killed at its time budget, on cancel and at shutdown. The node spins a
multi-threaded executor with the planning callbacks in one reentrant group, so a slow plan
holds one thread, waiting, while the others answer the next caller; SIGINT and SIGTERM
end the node at once, whatever its plans are doing.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from nav_msgs.msg import Path
from paddy_bridge.convert import (
    field_to_msg,
    pose_to_xy_yaw,
    route_to_msg,
    route_to_path,
)
from paddy_bridge.node import LATCHED, ConfigParameters, NodeMachine, NodeMain
from paddy_msgs.action import PlanCoverage as PlanCoverageAction
from paddy_msgs.msg import FieldBoundary
from paddy_msgs.msg import Route as RouteMsg
from paddy_msgs.srv import PlanCoverage, PlanEntryExit
from rclpy.action import ActionServer, CancelResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.duration import Duration
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Header

from paddy.errors import PaddyError
from paddy.field import Field
from paddy.messages import field_from_msg
from paddy.planning.entry_exit.config import Pose2D
from paddy.planning.request import PlanRequest
from paddy.route import Route, SegmentKind
from paddy_planner import workers
from paddy_planner.workers import Done, Failed, Outcome, PlanWorkers, Progress


def _given(value: float) -> bool:
    """A request number that overrides the default: non-zero and not NaN."""
    return value != 0.0 and not math.isnan(value)


def request_from_msg(
    msg: PlanCoverage.Request | PlanCoverageAction.Goal, defaults: PlanRequest
) -> PlanRequest:
    """The core planning request of a service request or action goal (the same fields);
    zero/NaN/empty fields keep `defaults`."""
    changes: dict = {}
    if msg.operation:
        changes["operation"] = msg.operation
    if msg.pattern:
        changes["pattern"] = msg.pattern
    if msg.sequence:
        changes["sequence"] = msg.sequence
    if msg.implement:
        changes["implement"] = msg.implement
    for name in ("overlap_init", "overlap_min", "work_speed", "turn_speed", "lbo",
                 "start_weight", "end_weight"):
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


@dataclass(frozen=True, kw_only=True)
class PlannerLimits:
    """How long and how many plans the planner node runs (its own parameters)."""

    plan_time_budget_s: float = field(default=60.0, metadata={"range": (0.1, 3600.0)})
    """Longest one plan may take, seconds: past it the service answers success=false and the
    action aborts, both with 'planning exceeded its time budget of ... s'."""
    max_parallel_plans: int = field(default=2, metadata={"range": (1, 16), "read_only": True})
    """Plans running at once, each in a worker process; a request beyond that is refused as
    busy at once (read only: the executor's threads are sized for it at start)."""


SPARE_THREADS = 4
"""Executor threads besides one per parallel plan: goals, cancels, parameters, topics."""
ERROR_CODES = {
    "refused": PlanCoverageAction.Result.INVALID_REQUEST,
    "no_plan": PlanCoverageAction.Result.NO_VALID_PLAN,
    "timeout": PlanCoverageAction.Result.TIMEOUT,
    "cancelled": PlanCoverageAction.Result.CANCELED,
    "busy": PlanCoverageAction.Result.BUSY,
}
"""`workers.Failed.reason` -> the action result's error code (else INTERNAL_ERROR)."""


class PlannerNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        """`kwargs`: rclpy `Node`'s (e.g. cli_args, use_global_arguments)."""
        super().__init__("planner", **kwargs)
        self._machine = NodeMachine(self)
        self._machine.publish_description()
        self._defaults = ConfigParameters(self, PlanRequest)
        self._limits = ConfigParameters(self, PlannerLimits)
        self._closing = threading.Event()
        self._workers = PlanWorkers(max_jobs=self._limits.config.max_parallel_plans)
        self._workers.warm_up()
        self._route_pub = self.create_publisher(RouteMsg, "route", LATCHED)
        self._path_pub = self.create_publisher(Path, "route_path", LATCHED)
        self._field_pub = self.create_publisher(FieldBoundary, "field_boundary", LATCHED)
        planning = ReentrantCallbackGroup()  # a waiting plan must not hold the next caller
        self.create_service(PlanCoverage, "plan_coverage", self._on_plan_coverage,
                            callback_group=planning)
        self.create_service(PlanEntryExit, "plan_entry_exit", self._on_plan_entry_exit,
                            callback_group=planning)
        self._action = ActionServer(
            self, PlanCoverageAction, "compute_coverage_path", self._execute_plan_coverage,
            cancel_callback=lambda _: CancelResponse.ACCEPT, callback_group=planning,
        )
        self.get_logger().info(
            "planner ready: action compute_coverage_path, services plan_coverage, "
            f"plan_entry_exit (time budget {self._limits.config.plan_time_budget_s:g} s, "
            f"{self._limits.config.max_parallel_plans} plans at once)"
        )

    @property
    def executor_threads(self) -> int:
        """Threads the executor needs: one per parallel plan, waiting, and the spares."""
        return self._limits.config.max_parallel_plans + SPARE_THREADS

    def destroy_node(self) -> None:
        self._closing.set()
        self._workers.close()  # kills the plans: their callbacks return at once
        self._action.destroy()
        super().destroy_node()

    def _stopping(self) -> bool:
        return self._closing.is_set() or not self.context.ok()

    def _header(self) -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id="map")

    # --- the plans, in worker processes -------------------------------------------------

    def _run(self, what: str, job, *args, stop=lambda: False, on_progress=None) -> Outcome:
        """`job(*args)` in a worker under the time budget; logs what went wrong."""
        budget_s = self._limits.config.plan_time_budget_s
        outcome = self._workers.run(
            job, *args, budget_s=budget_s, stop=lambda: stop() or self._stopping(),
            on_progress=on_progress,
        )
        if isinstance(outcome, Failed):
            if self._stopping():
                outcome = Failed("shutdown", "the planner is shutting down", "", outcome.seconds)
            elif outcome.reason == "internal":
                self.get_logger().error(f"{what} failed: {outcome.message}\n{outcome.detail}")
            else:
                self.get_logger().warning(f"{what} refused: {outcome.message}")
        return outcome

    def _plan_coverage(self, msg, *, stop=lambda: False, on_progress=None,
                       ) -> tuple[Field | None, Outcome]:
        try:
            field_ = field_from_msg(msg.field)
            request = request_from_msg(msg, self._defaults.config)
        except PaddyError as exc:
            self.get_logger().warning(f"coverage request refused: {exc}")
            return None, Failed("refused", str(exc))
        return field_, self._run("coverage plan", workers.plan_coverage, field_, request,
                                 self._machine.machine, stop=stop, on_progress=on_progress)

    def _planned(self, field_: Field, outcome: Done, answer, began: float) -> bool:
        """Fill `answer` (service response or action result) with the route and publish it;
        False (and `answer` a refusal) when that fails: a bug, logged, must not end the node."""
        try:
            self._fill(field_, outcome, answer, began)
        except Exception as exc:
            if self._stopping():  # publishing into a context that is gone: the shutdown
                self._refuse(answer, "the planner is shutting down")
                return False
            self.get_logger().error(f"answering a plan failed: {exc!r}\n{traceback.format_exc()}")
            self._refuse(answer, f"internal planner error: {exc!r}")
            return False
        return True

    def _fill(self, field_: Field, outcome: Done, answer, began: float) -> None:
        route: Route = outcome.value
        header = self._header()
        answer.success = True
        answer.message = (
            f"{route.info.get('operation', '')} route: {len(route)} waypoints, "
            f"{route.predicted()['distance_m']['total']:.1f} m"
        )
        answer.route = route_to_msg(route, header=header, georef=field_.georef)
        answer.diagnostics = [self._diagnostic(route, time.perf_counter() - began, outcome)]
        self._route_pub.publish(answer.route)
        self._path_pub.publish(route_to_path(route, header=header))
        self._field_pub.publish(field_to_msg(field_, header=header))
        self.get_logger().info(f"planned {field_.name}: {answer.message}")

    def _on_plan_coverage(
        self, request: PlanCoverage.Request, response: PlanCoverage.Response
    ) -> PlanCoverage.Response:
        began = time.perf_counter()
        field_, outcome = self._plan_coverage(request)
        if isinstance(outcome, Failed):
            return self._refuse(response, outcome.message)
        self._planned(field_, outcome, response, began)
        return response

    def _execute_plan_coverage(self, goal: ServerGoalHandle) -> PlanCoverageAction.Result:
        began = time.perf_counter()
        result = PlanCoverageAction.Result()
        feedback = PlanCoverageAction.Feedback()

        def publish(report: Progress, elapsed_s: float) -> None:
            feedback.stage, feedback.progress = report.stage, report.fraction
            feedback.elapsed = Duration(seconds=elapsed_s).to_msg()
            goal.publish_feedback(feedback)

        field_, outcome = self._plan_coverage(
            goal.request, stop=lambda: goal.is_cancel_requested, on_progress=publish
        )
        result.planning_time = Duration(seconds=time.perf_counter() - began).to_msg()
        if isinstance(outcome, Done) and self._planned(field_, outcome, result, began):
            result.error_code = PlanCoverageAction.Result.NONE
            goal.succeed()
            return result
        if isinstance(outcome, Done):  # planned, but answering failed (logged)
            outcome = Failed("internal", result.message)
        self._refuse(result, outcome.message)
        result.error_code = ERROR_CODES.get(
            outcome.reason, PlanCoverageAction.Result.INTERNAL_ERROR
        )
        try:
            if outcome.reason == "cancelled" and goal.is_cancel_requested:
                goal.canceled()
            else:
                goal.abort()
        except Exception:  # the context is gone (shutting down): nobody waits for this result
            if not self._stopping():
                raise
        return result

    def _on_plan_entry_exit(
        self, request: PlanEntryExit.Request, response: PlanEntryExit.Response
    ) -> PlanEntryExit.Response:
        defaults = self._defaults.config
        try:
            field_ = field_from_msg(request.field)
            kind = SegmentKind.from_code(request.segment)
            if kind not in (SegmentKind.ENTRY, SegmentKind.EXIT):
                raise PaddyError(f"segment must be ENTRY or EXIT, got {kind.value}")
            asked = defaults.replace(
                **({"implement": request.implement} if request.implement else {}),
                **{attribute: value for attribute, value in (
                    ("work_speed_mps", request.speed), ("turn_speed_mps", request.turn_speed),
                ) if _given(value)},
            )
            config = dataclasses.replace(
                asked.entry_exit_config(self._machine.machine),
                u_obstacles=not request.disable_u_obstacles,
                **{attribute: value for attribute, value in (
                    ("lookahead_m", request.lookahead), ("grid_m", request.grid_resolution),
                ) if _given(value)},
            )
            start = Pose2D(*pose_to_xy_yaw(request.start))
            goal = Pose2D(*pose_to_xy_yaw(request.goal))
        except PaddyError as exc:
            response.success, response.message = False, str(exc)
            self.get_logger().warning(f"entry-exit request refused: {exc}")
            return response
        outcome = self._run("entry-exit plan", workers.plan_entry_exit, field_, start, goal,
                            config, kind)
        if isinstance(outcome, Failed):
            response.success, response.message = False, outcome.message
            return response
        try:
            response.route = route_to_msg(outcome.value, header=self._header(),
                                          georef=field_.georef)
        except Exception as exc:  # a bug, logged: the node keeps serving
            self.get_logger().error(f"answering a plan failed: {exc!r}\n{traceback.format_exc()}")
            response.success, response.message = False, f"internal planner error: {exc!r}"
            return response
        response.success = True
        response.message = f"{kind.value} path: {len(outcome.value)} waypoints"
        return response

    def _refuse(self, answer, message: str):
        """`answer` (service response or action result) as a refusal with `message`."""
        answer.success, answer.message = False, message
        answer.diagnostics = [DiagnosticStatus(
            level=DiagnosticStatus.ERROR, name="planner", message=message,
        )]
        return answer

    def _diagnostic(self, route: Route, seconds: float, outcome: Done) -> DiagnosticStatus:
        info = route.info
        values = [
            KeyValue(key="service_s", value=f"{seconds:.3f}"),
            KeyValue(key="worker_s", value=f"{outcome.seconds:.3f}"),
            KeyValue(key="budget_s", value=f"{self._limits.config.plan_time_budget_s:g}"),
        ]
        values += [
            KeyValue(key=key, value=str(info[key]))
            for key in ("n_h", "n_i", "w_o_m", "plan_ms", "pattern", "sequence")
            if key in info
        ]
        return DiagnosticStatus(level=DiagnosticStatus.OK, name="planner", message="planned",
                                values=values)


main = NodeMain(
    PlannerNode, executor=lambda node: MultiThreadedExecutor(num_threads=node.executor_threads)
)
"""The `planner` executable (its own multi-threaded executor: a process of its own)."""


if __name__ == "__main__":
    sys.exit(main())
