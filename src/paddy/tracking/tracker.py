"""The path tracker: composes progression, look-ahead, eq. 5.2, the observer and safety.

`Tracker.step(pose, now_s)` takes the GNSS/INS pose of the tractor reference point (rear-axle
centre), computes the implement centre (a rigid point `Implement.offset_m` behind it; the
tractor, the implement and the hitch and wings delays are the `Machine`'s), and
returns the `VehicleCommand` and `TrackerStatus` for this instant. States:
IDLE -load-> READY -start-> FOLLOWING -> FINISHED (end of route) or SAFE_STOP (e-stop, stale
pose, RTK lost, lateral error beyond its limit) -resume-> FOLLOWING.

Per step while following:
- advance the target waypoint (LBO rule, `waypoints`); at a cusp (the end of a forward or
  reverse block) stop, dwell with the steering set for the new block, drive the other way;
  at the start, stand until the hitch and wings have reached the first segment's state;
- errors at the implement against the target segment: status, safety;
- the look-ahead point D ahead of the implement along the course (body yaw + observed
  beta_r, so that a crabbing tractor looks along the line its implement travels), measured
  against the route shifted by D along the waypoints' body yaw (`geometry`): the errors of
  eq. 5.2. With the implement at a behind the rear axle, D - a is the lead of the look-ahead
  point over the rear axle; eq. 5.2's damping comes from it (about K_D + K_P (D - a)), so a D
  below about a at 4.5 km/h makes the loop oscillate or diverge (simulated: D = 2 m fails the
  C turn at 4.5 km/h, D = 3 m holds it);
- the curvature c of Lenain's law from the waypoints' body yaw, `curvature_lead_s` ahead;
- the sideslip observer (eqs. 5.3-5.5) on the rear-axle errors against the target segment;
- speed from the target waypoint, slowed on the approach to a cusp or the end; hitch and
  wings from the route, looked up `delay * speed` ahead so the implement drops and rises
  where the route says.
Reversing uses the same law on the mirrored bicycle: with the direction of travel opposite
the body, the rear axle moves as a forward bicycle's rear axle steered by -delta; the
observer is frozen in reverse (eq. 5.2 gets zero sideslip there) and below its minimum
speed, holding its last forward estimate; across cusps it holds it too, so the forward block
after a corner turn starts compensated instead of drifting (D + K_D/K_P) beta while a 10 s
filter refills; `load` and `resume` zero it.
Driving off from a cusp onto work (hitch down: a headland pass after a corner turn), the
feedback part of the steering (all but the route curvature's
feed-forward atan(L c)) is limited to `cusp_feedback_limit_rad` for `cusp_settle_m` of the
new block: the implement sits a behind the rear axle, so a large standstill steering angle
first swings it the wrong way (about a tan(delta) / L per metre: 14 deg moved a 7 cm cusp
error to 13.7 cm, beyond a 10 cm levee clearance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from paddy.errors import ConfigError, require_numbers
from paddy.geometry.frames import point_ahead, wrap_angle
from paddy.machine import ROTARY, Machine, default_machine
from paddy.route import Route
from paddy.signals import FORWARD, REVERSE, PoseSample, VehicleCommand
from paddy.tracking import safety
from paddy.tracking.geometry import RouteGeometry, segment_errors
from paddy.tracking.lookahead import FixedLookahead, LookaheadInput, LookaheadPolicy
from paddy.tracking.records import TrackerState, TrackerStatus
from paddy.tracking.safety import SafeHitch
from paddy.tracking.sideslip import SideslipObserver
from paddy.tracking.steering import steering_angle
from paddy.tracking.waypoints import advance

CLOCK_TOLERANCE_S = 1e-6
"""A dwell ends at the pose stamped at its end: times within this of it count as reached, so
that float rounding of the stamps (nanosecond integers in a graph, sums of periods in
process) cannot lengthen it by a period, whatever the clock's origin."""


@dataclass(frozen=True, kw_only=True)
class TrackerConfig:
    """Every tracker setting (SI units); checked when built. The hardware is the machine's."""

    implement: str = field(default=ROTARY, metadata={"read_only": True})
    """The machine's implement whose centre the routes follow (both operations' routes follow
    the rotary cultivator's)."""
    gain_p: float = field(default=0.8, metadata={"range": (0.01, 10.0)})
    """K_P of eq. 5.2 (1/m^2 in the travelled distance)."""
    gain_d: float = field(default=0.3, metadata={"range": (0.01, 10.0)})
    """K_D of eq. 5.2 (1/m)."""
    lookahead_m: float = field(default=5.0, metadata={"range": (0.5, 20.0)})
    """Look-ahead distance D of the default fixed policy, from the implement centre. The
    lead D - a adds damping to eq. 5.2 (module docstring): with the wet soil's sideslip noise
    and RTK noise, D = 3 m leaves the loop underdamped (straight 300 m, 4 km/h, 3 seeds:
    lateral RMSE 3.2 cm, worst excursion 12.6 cm), D = 5 m settles it (2.5 cm, 8.6 cm;
    beyond 5.5 m nothing more is gained), which is what keeps the outermost headland pass
    inside a levee 0.10 m beyond its implement edge."""
    reverse_lookahead_m: float = field(default=3.0, metadata={"range": (0.5, 20.0)})
    """D of the default fixed policy on segments driven in reverse (`FixedLookahead`): the
    observer is frozen there, and a shorter D leaves less of the sideslip as an offset
    (simulated corner turns, wet soil: D = 5 m ends the reverse legs 8-9 cm off, into the
    next headland pass; 1.5-2 m swings the body more and grazes the levee margin; 3 m)."""
    curvature_feedforward: bool = True
    """Use the route's curvature (Lenain's law before eq. 5.2's c = 0 simplification); False
    is eq. 5.2 exactly."""
    curvature_lead_s: float = field(default=0.5, metadata={"range": (0.0, 5.0)})
    """The curvature is taken this far (times the speed) ahead of the look-ahead point's
    projection, to make up for the steering actuator's lag and rate limit."""
    pose_timeout_s: float = field(default=0.3, metadata={"range": (0.01, 5.0)})
    """A pose older than this stops the tractor."""
    require_rtk: bool = True
    """Stop when the GNSS/INS reports no RTK fixed solution."""
    max_lateral_error_m: float = field(default=2.5, metadata={"range": (0.05, 10.0)})
    """Stop when the implement is farther than this from its segment."""
    safe_hitch: SafeHitch = SafeHitch.HOLD
    """Hitch in the safe state (default: held as it is)."""
    initial_hitch: bool = False
    """Hitch command before the first start (False: raised, as the tractor is parked)."""
    observer: bool = True
    """Estimate the sideslip (eqs. 5.3-5.5); False uses beta_f = beta_r = 0 in eq. 5.2."""
    observer_gain: float = field(default=1.0, metadata={"range": (0.01, 10.0)})
    """H = -observer_gain * I (the chapter's H = diag(-1, -1)), 1/s."""
    sideslip_filter_s: float = field(default=10.0, metadata={"range": (0.1, 120.0)})
    """Time constant of the low-pass filter on the observer output, s: eq. 5.5 differentiates
    the measured errors, and with RTK noise of 1-2 cm a shorter filter feeds that noise into
    the steering (simulated: 5.6 cm lateral RMSE at 1.5 s against 3.2 cm at 10 s, wet soil)."""
    max_sideslip_rad: float = field(default=math.radians(10.0), metadata={"range": (0.001, 0.78)})
    """Clamp of the estimated sideslip angles (eq. 5.3 linearises around 0)."""
    observer_min_speed_mps: float = field(default=0.3, metadata={"range": (0.0, 3.0)})
    """Below this forward speed the observer is frozen (it holds its estimate)."""
    stopped_speed_mps: float = field(default=0.05, metadata={"range": (0.001, 0.1)})
    """At a cusp, the tractor counts as stopped below this speed."""
    cusp_dwell_s: float = field(default=1.0, metadata={"range": (0.0, 10.0)})
    """Standstill at a cusp after stopping, steering already for the new direction."""
    cusp_settle_m: float = field(default=2.0, metadata={"range": (0.0, 20.0)})
    """Distance (m, implement travel) after a cusp onto a work segment over which the steering
    feedback is limited (manoeuvres keep it all: their reverse S needs full lock at once)."""
    cusp_feedback_limit_rad: float = field(
        default=math.radians(4.0), metadata={"range": (0.001, 0.7)}
    )
    """Limit of the feedback part of the steering over `cusp_settle_m` after a cusp."""
    creep_speed_mps: float = field(default=0.15, metadata={"range": (0.1, 2.0)})
    """Slowest speed commanded on the approach to a cusp or the route end."""
    approach_gain_per_s: float = field(default=0.5, metadata={"range": (0.01, 10.0)})
    """On the approach, speed <= approach_gain * remaining distance (m/s per m)."""

    def __post_init__(self) -> None:
        positive = (
            "gain_p",
            "gain_d",
            "lookahead_m",
            "reverse_lookahead_m",
            "pose_timeout_s",
            "max_lateral_error_m",
            "observer_gain",
            "sideslip_filter_s",
            "max_sideslip_rad",
            "stopped_speed_mps",
            "creep_speed_mps",
            "cusp_feedback_limit_rad",
            "approach_gain_per_s",
        )
        non_negative = (
            "observer_min_speed_mps",
            "curvature_lead_s",
            "cusp_dwell_s",
            "cusp_settle_m",
        )
        require_numbers(self, "tracker", positive=positive, non_negative=non_negative)
        if self.max_sideslip_rad >= math.pi / 4:
            raise ConfigError(
                f"max_sideslip_rad {self.max_sideslip_rad!r} is beyond the observer's "
                "small-angle linearisation (eq. 5.3); keep it below pi/4"
            )
        if self.creep_speed_mps <= self.stopped_speed_mps:
            raise ConfigError(
                f"creep_speed_mps {self.creep_speed_mps} must exceed stopped_speed_mps "
                f"{self.stopped_speed_mps}, or the tractor could never reach a cusp"
            )


class Tracker:
    """Keeps the implement centre on a route; see the module docstring. `machine` (default:
    the default machine) gives the tractor, the implement named by `config.implement` and the
    hitch and wings delays; ConfigError when it has no such implement."""

    def __init__(
        self, config: TrackerConfig | None = None, *, machine: Machine | None = None,
        lookahead: LookaheadPolicy | None = None,
    ):
        self.config = config or TrackerConfig()
        self.machine = machine or default_machine()
        self.implement = self.machine.implement(self.config.implement)
        self.lookahead: LookaheadPolicy = lookahead or FixedLookahead(
            self.config.lookahead_m, self.config.reverse_lookahead_m
        )
        self._observer = SideslipObserver(
            wheelbase_m=self.machine.tractor.wheelbase_m,
            hurwitz=-self.config.observer_gain * np.eye(2),
            filter_s=self.config.sideslip_filter_s,
            max_sideslip_rad=self.config.max_sideslip_rad,
            min_speed_mps=self.config.observer_min_speed_mps,
        )
        self._route: Route | None = None
        self._geometry: RouteGeometry | None = None
        self._state = TrackerState.IDLE
        self._estop = False
        self._target = 1
        self._at_cusp = False
        self._dwell_until = -math.inf
        self._settle_until_arc = -math.inf
        self._starting = False
        self._observer_segment = 0
        self._command = VehicleCommand(hitch=self.config.initial_hitch)
        self._status = TrackerStatus(state=TrackerState.IDLE, reason="no route")

    # --- commands ------------------------------------------------------------------------

    @property
    def state(self) -> TrackerState:
        return self._state

    @property
    def status(self) -> TrackerStatus:
        """The status of the latest step or command."""
        return self._status

    @property
    def route(self) -> Route | None:
        return self._route

    def load(self, route: Route) -> None:
        """Take a new route (any state but FOLLOWING); the tracker is then READY."""
        if self._state == TrackerState.FOLLOWING:
            raise ConfigError("cannot load a route while following one; stop or finish first")
        self._route = route
        self._geometry = RouteGeometry.of(route, offset_m=self.implement.offset_m)
        self._lbo = [w.lbo_m for w in route.waypoints]
        self._target = 1
        self._at_cusp = False
        self._dwell_until = -math.inf
        self._settle_until_arc = -math.inf
        self._observer.reset()
        self._set(TrackerState.READY, "waiting for start")

    def start(self) -> bool:
        """READY -> FOLLOWING; False (and nothing changes) in any other state or under e-stop."""
        if self._state != TrackerState.READY or self._estop:
            return False
        self._starting = True
        self._set(TrackerState.FOLLOWING, "")
        return True

    def resume(self) -> bool:
        """SAFE_STOP -> FOLLOWING; False while the e-stop is engaged or in any other state.

        The stop's cause is checked again at the next step: a pose still stale, RTK still lost
        or the error still too large stops the tractor again at once.
        """
        if self._state != TrackerState.SAFE_STOP or self._estop:
            return False
        self._observer.reset()
        self._set(TrackerState.FOLLOWING, "")
        return True

    def estop(self, engaged: bool) -> None:
        """Engage or release the e-stop; engaging stops at once, releasing does not resume."""
        self._estop = bool(engaged)
        if self._estop and self._state == TrackerState.FOLLOWING:
            self._stop(safety.ESTOP)

    # --- the step ------------------------------------------------------------------------

    def step(self, pose: PoseSample, now_s: float) -> tuple[VehicleCommand, TrackerStatus]:
        """Command and status for the latest pose at time `now_s` (s, the pose's clock)."""
        if self._state != TrackerState.FOLLOWING:
            return self._command, self._status
        cfg, g, machine = self.config, self._geometry, self.machine
        assert g is not None and self._route is not None
        ix, iy = self.implement.centre_from_rear_axle(pose.x, pose.y, pose.yaw)
        if not self._at_cusp:
            self._target, self._at_cusp = advance(g, self._lbo, self._target, ix, iy)
            if self._at_cusp and self._target == g.count - 1:
                return self._finish()
        i = self._target
        reverse = bool(g.reverse[i])
        yaw = float(wrap_angle(pose.yaw + (math.pi if reverse else 0.0)))
        start, end = g.segment_ends(int(g.error_segment[i]))
        lateral, heading = (float(e) for e in segment_errors(start, end, ix, iy, yaw))
        reason = safety.stop_reason(
            estop=self._estop,
            pose_age_s=now_s - pose.stamp_s,
            pose_timeout_s=cfg.pose_timeout_s,
            rtk_fixed=pose.rtk_fixed,
            require_rtk=cfg.require_rtk,
            lateral_m=lateral,
            max_lateral_m=cfg.max_lateral_error_m,
        )
        if reason is not None:
            return self._stop(reason, lateral=lateral, heading=heading)
        if self._at_cusp:
            return self._turn_round(pose, now_s, lateral, heading)
        speed = abs(pose.speed)
        view = LookaheadInput(
            geometry=g,
            segment=i,
            x=ix,
            y=iy,
            yaw=yaw,
            speed_mps=speed,
            lateral_m=lateral,
            heading_rad=heading,
        )
        distance = self.lookahead.lookahead_m(view)
        beta_f, beta_r = self._sideslip(pose, start, end, yaw, reverse)
        # Along the course (yaw + beta_r), so that a crabbing tractor's look-ahead point
        # lies on the line its implement travels.
        px, py = point_ahead(ix, iy, yaw + beta_r, distance)
        first, last = g.window(i, g.arc_m[i] - g.arc_m[i - 1] + distance + 1.0)
        la_lateral, la_heading, la_segment, la_t = (
            float(v[0]) for v in g.errors_ahead(px, py, yaw, distance, first, last)
        )
        curvature = 0.0
        if cfg.curvature_feedforward:
            j = int(la_segment)
            arc_ahead = g.arc_m[j - 1] + la_t * (g.arc_m[j] - g.arc_m[j - 1])
            curvature = g.curvature_along(arc_ahead + cfg.curvature_lead_s * speed, first, last)
        steer = steering_angle(
            la_lateral,
            la_heading,
            wheelbase_m=machine.tractor.wheelbase_m,
            gain_p=cfg.gain_p,
            gain_d=cfg.gain_d,
            sideslip_front_rad=beta_f,
            sideslip_rear_rad=beta_r,
            curvature_per_m=curvature,
            max_steer_rad=machine.tractor.max_steer_rad,
        )
        arc = g.arc_of(i, ix, iy)
        if arc < self._settle_until_arc:
            feedforward = math.atan(machine.tractor.wheelbase_m * curvature)
            limit = cfg.cusp_feedback_limit_rad
            steer = feedforward + min(max(steer - feedforward, -limit), limit)
        if reverse:
            steer = -steer
        target_speed = self._route[i].speed_mps
        remaining = g.arc_m[g.block_end[i]] - arc
        target_speed = min(
            target_speed, max(cfg.creep_speed_mps, cfg.approach_gain_per_s * remaining)
        )
        hitch = self._route[g.segment_at(arc + machine.hitch_delay_s * speed)].hitch
        wings = self._route[g.segment_at(arc + machine.wings_delay_s * speed)].wings
        if self._starting:
            # stand until the implement is where the first segment wants it
            self._starting = False
            waits = [machine.hitch_delay_s] if hitch != self._command.hitch else []
            waits += [machine.wings_delay_s] if wings != self._command.wings else []
            self._dwell_until = now_s + max(waits, default=0.0)
        if now_s < self._dwell_until - CLOCK_TOLERANCE_S:
            target_speed = 0.0
        self._command = VehicleCommand(
            steering_rad=steer,
            speed_mps=target_speed,
            throttle=self.machine.throttle.throttle_for(target_speed),
            direction=REVERSE if reverse else FORWARD,
            hitch=hitch,
            wings=wings,
            safe_stop=False,
        )
        self._status = self._report(lateral, heading, distance, (beta_f, beta_r))
        return self._command, self._status

    # --- parts of the step ---------------------------------------------------------------

    def _sideslip(
        self, pose: PoseSample, start: np.ndarray, end: np.ndarray, yaw: float, reverse: bool
    ) -> tuple[float, float]:
        if not self.config.observer:
            return 0.0, 0.0
        if reverse:
            # frozen, holding the forward estimate for the next forward block (not used in
            # reverse: after a curved forward leg it holds cornering slip of either sign)
            self._observer.restart()
            return 0.0, 0.0
        if self._observer_segment != self._target:
            self._observer.restart()
            self._observer_segment = self._target
        lateral, heading = segment_errors(start, end, pose.x, pose.y, yaw)
        beta = self._observer.update(
            -float(lateral),
            -float(heading),
            pose.stamp_s,
            steer=self._command.steering_rad,
            speed=pose.speed,
        )
        return float(beta[0]), float(beta[1])

    def _turn_round(
        self, pose: PoseSample, now_s: float, lateral: float, heading: float
    ) -> tuple[VehicleCommand, TrackerStatus]:
        """At a cusp: brake to a stop in the old direction, then switch to the next block and
        wait `cusp_dwell_s` (steering already for the new block) before driving off."""
        if abs(pose.speed) < self.config.stopped_speed_mps:
            self._target += 1
            self._at_cusp = False
            self._observer.restart()
            self._dwell_until = now_s + self.config.cusp_dwell_s
            assert self._geometry is not None and self._route is not None
            if self._route[self._target].hitch:
                self._settle_until_arc = (
                    float(self._geometry.arc_m[self._target - 1]) + self.config.cusp_settle_m
                )
            return self.step(pose, now_s)
        self._command = replace(self._command, speed_mps=0.0, throttle=0.0)
        self._status = self._report(lateral, heading, self._status.lookahead_m, (0.0, 0.0))
        return self._command, self._status

    def _report(
        self,
        lateral: float,
        heading: float,
        lookahead: float,
        sideslip: tuple[float, float],
        reason: str = "",
    ) -> TrackerStatus:
        route = self._route
        return TrackerStatus(
            state=self._state,
            reason=reason,
            lateral_error_m=lateral,
            heading_error_rad=heading,
            lookahead_m=lookahead,
            waypoint_index=self._target,
            waypoint_count=0 if route is None else len(route),
            segment=None if route is None else route[self._target].kind,
            sideslip_front_rad=sideslip[0],
            sideslip_rear_rad=sideslip[1],
        )

    def _set(self, state: TrackerState, reason: str) -> None:
        self._state = state
        if state != TrackerState.FOLLOWING:
            self._command = safety.safe_command(self._command, hitch=SafeHitch.HOLD)
        self._status = self._report(
            self._status.lateral_error_m,
            self._status.heading_error_rad,
            self._status.lookahead_m,
            (0.0, 0.0),
            reason,
        )

    def _stop(
        self, reason: str, *, lateral: float | None = None, heading: float | None = None
    ) -> tuple[VehicleCommand, TrackerStatus]:
        return self._halt(TrackerState.SAFE_STOP, reason, lateral=lateral, heading=heading)

    def _finish(self) -> tuple[VehicleCommand, TrackerStatus]:
        return self._halt(TrackerState.FINISHED, safety.END_OF_ROUTE)

    def _halt(
        self,
        state: TrackerState,
        reason: str,
        *,
        lateral: float | None = None,
        heading: float | None = None,
    ) -> tuple[VehicleCommand, TrackerStatus]:
        """Enter SAFE_STOP or FINISHED: the safe command, the configured hitch, the reason."""
        self._state = state
        self._command = safety.safe_command(self._command, hitch=self.config.safe_hitch)
        self._status = self._report(
            self._status.lateral_error_m if lateral is None else lateral,
            self._status.heading_error_rad if heading is None else heading,
            self._status.lookahead_m,
            (0.0, 0.0),
            reason,
        )
        return self._command, self._status
