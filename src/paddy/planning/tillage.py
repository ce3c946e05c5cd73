"""The tillage coverage planner (dissertation ch. 3, Fig. 7): inner work, then outer work.

`plan_tillage(field, config)` plans in five stages, at a number of headland passes n_h, a
driving angle and a rounding (`_plan_stages`):

1. **layout**: the inner tracks (eq. 3.1, Fig. 9) inside the n_h passes (`_layout`);
2. **order**: one way for X; for C gathering, or the sequence optimiser's with
   `TillageConfig.orderer`, ch. 4 (`_order`);
3. **connect**: the tracks joined by headland turns, `XTurn` / `CTurn` (`connect_tracks`);
4. **headland**: the connection path (Fig. 14) onto the headland passes (eq. 3.4)
   (`_outer_work`);
5. **corners**: the passes joined by corner turns, eqs. 3.5-3.8 (`headland_legs`).

The driver around them (`_search`) picks n_h, the rounding and the driving angle.
Diagnostics (sec. 3.2) run on every manoeuvre as it is built; when one does
not fit, n_h grows by one and the field is replanned (reported as `n_h`). The outer work
goes round the way the last inner track points to (Fig. 14: the connection path turns
towards the nearer end of the edge ahead; the clockwise round is planned as the mirror
image), the other way where that one does not plan; the angle search plans both and keeps the
quicker, at the longest edge's angle and at the candidates a screen of their track layouts
ranks quickest (`TillageConfig.search_full_plans`). Frames: `map` (ENU, metres); the
route's x/y is the implement centre.

A field whose core the fewest passes that hold a headland turn already cover (the 586.7 m2
trapezoid) has no room for inner tracks: it is worked in concentric headland rounds with
corner turns only (`_plan_rounds_only`, as in the dissertation's trapezoid test, sec. 3.3),
and X and C give the same route. Forward work leaves a notch at every corner of the
outermost round (the tractor's front stops the implement some 4.8 m short of the levee
ahead; the next pass starts its implement centre 0.5 w from it); a corner clean-up
(`paddy.planning.headland`: the pass driven back out of that corner) tills it. The
trapezoid reaches 97.9 % (TillageConfig defaults) where no route could pass 99.08 %
(`paddy.planning.reach`: 5.4 m2 in its acute corners and along its levee are out of reach
of any implement pose with its centre 0.5 w inside); the rest is lost where a pass or
clean-up must be moved in (0.05-0.25 m) to be reversed onto along a short edge, and along
the passes too short for the shift out to the levee (`TillageConfig.shift_out`).

Concave fields are refused: the half-plane clearance tests and the corner turns assume
every interior angle is below 180 deg.

The pieces are public so the puddling planner reuses them: `inner_tracks`,
`connect_tracks` (any track order with any turn), `headland_passes` / `headland_legs`
(any subset of rounds), `connection_start`.
"""

from __future__ import annotations

import enum
import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from shapely import Polygon

from paddy.errors import ConfigError, PlanningError
from paddy.field import Field
from paddy.geometry.clearance import ConvexField
from paddy.geometry.frames import to_frame
from paddy.machine import ROTARY, Implement, Tractor, default_machine
from paddy.planning import budget
from paddy.planning.diagnostics import check_route
from paddy.planning.figures import route_figures
from paddy.planning.headland import (
    ManoeuvreLimits,
    connection_start,
    edge_ahead,
    fits,
    headland_legs,
    headland_offsets,
    headland_passes,
    round_change_overruns,
)
from paddy.planning.sequence.built_turns import inner_track_problem
from paddy.planning.sequence.patterns import gathering_tracks, one_way_tracks
from paddy.planning.sequence.problem import TrackOrderer
from paddy.planning.tracks import InnerTrack, TrackLayout, inner_border_distance_m, inner_tracks
from paddy.planning.turns import (
    CTurn,
    HeadlandTurn,
    Leg,
    XTurn,
    legs_to_waypoints,
    turn_legs,
)
from paddy.rig import body_points
from paddy.route import KMH, Route, SegmentKind

ANGLE_SWEEP_STEP_DEG = 15.0
"""Coarse sweep step of the driving-angle search, besides every edge direction."""
FALLBACK_ANGLES = 3
"""Driving angles (best-screened, `_screened_angles`) tried where the default angle plans at
no n_h, before a plan of headland rounds only."""
ROUNDS_ONLY_START_EDGES = 6
"""Start edges a plan of headland rounds only tries, per rounding and round count: each
failing try is a slow corner-turn search, and a field of many short edges (a curved levee)
would otherwise try them all."""


HEADLAND_ONLY_NOTE = (
    "field too small for inner tracks: outer work only (concentric headland rounds with "
    "corner turns); X and C give the same route, they differ only in headland turns"
)
"""`route.info['note']` of a plan without inner tracks."""


class TurnPattern(enum.Enum):
    """Headland-turn pattern: X (one-way order) or C (gathering order)."""

    X = "X"
    C = "C"


@dataclass(frozen=True, kw_only=True)
class TillageConfig:
    """Everything the tillage planner needs besides the field (SI units)."""

    implement: Implement = field(default_factory=lambda: default_machine().implement(ROTARY))
    tractor: Tractor = field(default_factory=lambda: default_machine().tractor)
    pattern: TurnPattern = TurnPattern.C
    headland_passes: int | None = None
    """n_h; None lets the planner start at 1 and add passes until the diagnostics pass."""
    overlap_init_m: float = 0.1
    """w_o-init of eqs. 3.1-3.4 and Fig. 9."""
    overlap_min_m: float = 0.07
    """Lower limit of the adaptive overlap (Fig. 9)."""
    driving_angle_rad: float | None = None
    """Track direction (ENU); None: along the longest edge."""
    search_driving_angle: bool = False
    """Search the driving angle among every edge direction and a coarse sweep
    (`candidate_angles`): the default angle and the `search_full_plans` candidates that a
    screen of their track layouts ranks quickest are planned in full, both roundings at
    each; the quickest plan is kept."""
    search_full_plans: int = 1
    """Candidates besides the default that the angle search plans in full; as many as
    there are candidates (e.g. 99) plans every one (exhaustive search)."""
    work_speed_mps: float = 4.0 * KMH
    turn_speed_mps: float = 2.0 * KMH
    lbo_m: float = 0.1
    lookahead_m: float = 3.0
    """Shortest alignment straight before reversing in a corner turn (eq. 3.7)."""
    levee_clearance_m: float = 0.05
    """Added to every headland offset (eq. 3.4), see `paddy.planning.headland`."""
    levee_margin_m: float = 0.01
    """Distance the tractor and implement outlines keep from the levee in manoeuvres."""
    max_headland_passes: int = 8
    orderer: TrackOrderer | None = None
    """Track order of the C pattern (`paddy.planning.sequence`: GA, exact, ...); None: the
    gathering pattern (Fig. 10 (b)). The X pattern drives the tracks one way."""
    shift_out: bool = True
    """The outermost round's passes, reversed onto `levee_clearance_m` from the levee, shift
    out by a forward S to work `levee_margin_m` from it (`paddy.planning.headland.ShiftOut`)."""
    corner_clean_ups: bool = True
    """In a plan of headland rounds only, till the notch each outermost pass leaves in the
    corner ahead (`paddy.planning.headland`): on the trapezoid 95.5 -> 97.9 % coverage for
    a route some 50 % longer in time."""

    def __post_init__(self) -> None:
        if not isinstance(self.pattern, TurnPattern):
            raise ConfigError(f"pattern must be a TurnPattern (X or C), got {self.pattern!r}")
        w = self.implement.width_m
        if not 0.0 <= self.overlap_min_m <= self.overlap_init_m < w:
            raise ConfigError(
                f"overlaps must satisfy 0 <= overlap_min_m {self.overlap_min_m} <= "
                f"overlap_init_m {self.overlap_init_m} < implement width {w}"
            )
        if not (self.work_speed_mps > 0.0 and self.turn_speed_mps > 0.0):
            raise ConfigError(
                f"speeds must be positive, got work {self.work_speed_mps} and turn "
                f"{self.turn_speed_mps} m/s"
            )
        if not self.lbo_m > 0.0 or not self.lookahead_m >= 0.0:
            raise ConfigError(
                f"lbo_m {self.lbo_m} must be > 0 and lookahead_m {self.lookahead_m} >= 0"
            )
        if not 0.0 <= self.levee_margin_m <= self.levee_clearance_m:
            raise ConfigError(
                f"levee_margin_m {self.levee_margin_m} must lie in [0, levee_clearance_m "
                f"{self.levee_clearance_m}]: the outermost pass keeps only the clearance"
            )
        if not self.search_full_plans >= 0:
            raise ConfigError(f"search_full_plans must be >= 0, got {self.search_full_plans}")
        if not self.max_headland_passes >= 1:
            raise ConfigError(f"max_headland_passes must be >= 1, got {self.max_headland_passes}")
        if (
            self.headland_passes is not None
            and not 1 <= self.headland_passes <= self.max_headland_passes
        ):
            raise ConfigError(
                f"headland_passes {self.headland_passes} must lie in 1..{self.max_headland_passes}"
            )
        if self.orderer is not None and self.pattern is TurnPattern.X:
            raise ConfigError("a track order is for the C pattern; X drives the tracks one way")
        if self.search_driving_angle and self.driving_angle_rad is not None:
            raise ConfigError("give either driving_angle_rad or search_driving_angle, not both")
        if self.driving_angle_rad is not None and not math.isfinite(self.driving_angle_rad):
            raise ConfigError(f"driving_angle_rad must be finite, got {self.driving_angle_rad!r}")

    @property
    def outermost_work_offset_m(self) -> float | None:
        """Where the outermost passes work (implement centre from the levee), None: at their
        eq. 3.4 offsets (`shift_out`)."""
        return 0.5 * self.implement.width_m + self.levee_margin_m if self.shift_out else None

    def limits(self) -> ManoeuvreLimits:
        return ManoeuvreLimits(
            radius_m=self.tractor.min_turn_radius_m,
            lookahead_m=self.lookahead_m,
            margin_m=self.levee_margin_m,
            body=body_points(self.tractor, self.implement),
            offset_m=self.implement.offset_m,
            centre_margin_m=0.5 * self.implement.width_m,
        )


@dataclass(frozen=True)
class _Plan:
    legs: list[Leg]
    n_h: int
    layout: TrackLayout
    angle_rad: float
    clockwise: bool
    time_s: float


def plan_tillage(field: Field, config: TillageConfig) -> Route:
    """Complete-coverage tillage route for a convex field (see module docstring).

    The driver (`_search`) plans the five stages (`_plan_stages`: layout -> order ->
    connect -> headland -> corners) at each n_h, rounding and driving angle it tries and
    keeps the quickest plan, whose waypoints are then checked (`check_route`).
    `route.info`: operation, pattern, n_h, n_i, w_o_m, driving_angle_deg, rounding
    (ccw/cw), headland_only (and a note when true: `_plan_rounds_only`), plan_ms
    (planning alone), field_area_m2, predicted time/distance, field efficiencies
    (eqs. 3.11-3.12). A field whose core the fewest passes holding a headland turn already
    cover (or, without a fixed n_h, where no n_h plans) is worked in headland rounds only.
    Raises PlanningError for concave fields, an implement too wide for the field, or when
    no n_h up to `max_headland_passes` passes the diagnostics.
    """
    started = time.perf_counter()
    _refuse_unplannable(field, config)
    best = _search(field, config)
    waypoints = legs_to_waypoints(
        best.legs,
        config.implement,
        work_speed_mps=config.work_speed_mps,
        turn_speed_mps=config.turn_speed_mps,
        lbo_m=config.lbo_m,
    )
    route = Route(tuple(waypoints))
    plan_ms = 1000.0 * (time.perf_counter() - started)
    problems = check_route(field, route, config.tractor, config.implement)
    if problems:
        raise PlanningError(f"tillage route fails its diagnostics: {problems[0].message}")
    return _with_figures(route, field, config, best, plan_ms)


def _refuse_unplannable(field: Field, config: TillageConfig) -> None:
    """Raise PlanningError for a concave field or one the implement does not fit."""
    if not field.is_convex():
        worst = float(np.degrees(field.interior_angles().max()))
        raise PlanningError(
            f"field {field.name!r} is concave (interior angle {worst:.1f} deg > 180): concave "
            "fields are not supported by the tillage planner; split it into convex parts"
        )
    half = 0.5 * config.implement.width_m + config.levee_clearance_m
    if field.inset(half).is_empty:
        raise PlanningError(
            f"implement width {config.implement.width_m} m does not fit field {field.name!r}: "
            "no line keeps the implement inside the levee"
        )


# --- the stages of one plan: layout -> order -> connect -> headland -> corners ----------


def _plan_stages(
    field: Field,
    config: TillageConfig,
    angle: float,
    n_h: int,
    *,
    clockwise: bool,
    inner: tuple[list[Leg], TrackLayout] | None = None,
) -> _Plan:
    """One candidate of the search: the five stages at `angle` and n_h, the outer work going
    round counter-clockwise, or clockwise (planned in the mirror image); `inner` is the inner
    work (stages 1-3) already planned in the planning frame, if it is."""
    frame_field = _mirrored(field) if clockwise else field
    frame_angle = math.pi - angle if clockwise else angle
    if inner is None:
        inner = _inner_work(frame_field, config, frame_angle, n_h)  # layout, order, connect
    legs, layout = inner
    legs = legs + _outer_work(frame_field, config, n_h, legs)  # headland, corners
    if not legs:
        raise PlanningError(f"field {field.name!r} leaves no room for any pass")
    if clockwise:
        legs = [replace(leg, poses=_mirror_poses(leg.poses)) for leg in legs]
    return _Plan(legs, n_h, layout, angle, clockwise, _duration(legs, config))


def _inner_work(
    field: Field, config: TillageConfig, angle: float, n_h: int
) -> tuple[list[Leg], TrackLayout]:
    """Stages 1-3, the inner work: the track layout, its order, the tracks connected by
    headland turns."""
    layout = _layout(field, config, angle, n_h)
    if not layout.tracks:
        return [], layout
    order, first_forward = _order(field, config, layout)
    turn, fallback = _turns(config)
    legs = connect_tracks(
        layout.tracks,
        order,
        first_forward=first_forward,
        turn=turn,
        offset_m=config.implement.offset_m,
        fallback=fallback,
    )
    return legs, layout


def _layout(field: Field, config: TillageConfig, angle: float, n_h: int) -> TrackLayout:
    """Stage 1: the inner tracks (eq. 3.1, Fig. 9) at `angle` inside n_h headland passes."""
    w, wo = config.implement.width_m, config.overlap_init_m
    return inner_tracks(
        field,
        width_m=w,
        inner_border_m=inner_border_distance_m(n_h, w, wo, config.levee_clearance_m),
        overlap_init_m=wo,
        overlap_min_m=config.overlap_min_m,
        angle_rad=angle,
    )


def _order(field: Field, config: TillageConfig, layout: TrackLayout) -> tuple[list[int], bool]:
    """Stage 2: the track order and whether its first track is driven start -> end.

    The pattern's own order (`_pattern_order`), or `config.orderer`'s (sec. 4.2.2) on the
    problem costed with the C turns the route drives (turn cost alone: the connection path
    and headland rounds lie between the last track and the exit).
    """
    if config.orderer is None:
        return _pattern_order(config, len(layout.tracks)), True
    problem = inner_track_problem(
        layout, field.half_planes, limits=config.limits(),
        implement_width_m=config.implement.width_m, odd_then_even=False,
        start_weight=0.0, end_weight=0.0,
    )
    # an order that keeps a blocked turn fails the diagnostics: more passes
    chosen = config.orderer.order(problem)
    return list(chosen.tracks), chosen.first_forward


def _pattern_order(config: TillageConfig, n_tracks: int) -> list[int]:
    """The pattern's track order (sec. 3.2, Fig. 10): one way (X) or gathering (C)."""
    tracks = range(n_tracks)
    return one_way_tracks(tracks) if config.pattern is TurnPattern.X else gathering_tracks(tracks)


def _turns(config: TillageConfig) -> tuple[HeadlandTurn, HeadlandTurn | None]:
    """The pattern's headland turn and the fallback for pairs it cannot join (sec. 3.2)."""
    radius = config.tractor.min_turn_radius_m
    if config.pattern is TurnPattern.X:
        return XTurn(radius), None
    return CTurn(radius), XTurn(radius)


def connect_tracks(
    tracks: Sequence[InnerTrack],
    order: Sequence[int],
    *,
    first_forward: bool,
    turn: HeadlandTurn,
    offset_m: float,
    fallback: HeadlandTurn | None = None,
) -> list[Leg]:
    """Work legs of `tracks` in `order` joined by headland turns (directions alternate).

    Track `order[0]` is driven start -> end when `first_forward`. `fallback` joins pairs
    the main turn cannot (e.g. an X turn for tracks closer than 2R in a C pattern);
    without one such a pair raises PlanningError. `offset_m` places the rear axle ahead of
    the implement-centre track ends.
    """
    legs: list[Leg] = []
    previous_exit: np.ndarray | None = None
    for position, (entry, exit_pose) in enumerate(
        _track_poses(tracks, order, first_forward, offset_m)
    ):
        k = order[position]
        if previous_exit is not None:
            lateral = float(to_frame(entry[None, :], previous_exit)[0, 1])
            chosen = turn if turn.feasible(lateral) else fallback
            if chosen is None or not chosen.feasible(lateral):
                raise PlanningError(
                    f"no headland turn joins track {order[position - 1]} to track {k} "
                    f"({abs(lateral):.2f} m apart)"
                )
            legs += turn_legs(chosen, previous_exit, entry, SegmentKind.HEADLAND_TURN)
        legs.append(Leg(SegmentKind.INNER_TRACK, np.vstack([entry, exit_pose]), hitch=True))
        previous_exit = exit_pose
    return legs


def _track_poses(
    tracks: Sequence[InnerTrack], order: Sequence[int], first_forward: bool, offset_m: float
) -> list[tuple[np.ndarray, np.ndarray]]:
    """(entry, exit) rear-axle poses of `tracks` in `order`, directions alternating
    (`connect_tracks`)."""
    poses = []
    for position, k in enumerate(order):
        track = tracks[k]
        forward = first_forward == (position % 2 == 0)
        a, b = (track.start, track.end) if forward else (track.end, track.start)
        heading = track.direction if forward else track.direction + math.pi
        u = np.array([math.cos(heading), math.sin(heading)])
        poses.append(
            (
                np.array([*(np.asarray(a) + offset_m * u), heading]),
                np.array([*(np.asarray(b) + offset_m * u), heading]),
            )
        )
    return poses


def _outer_work(field: Field, config: TillageConfig, n_h: int, inner: list[Leg]) -> list[Leg]:
    """Stages 4-5, the outer work after the `inner` legs, rounding counter-clockwise: the
    connection path (Fig. 14) from the last inner track, once every headland turn of the
    inner work is known to fit, then the headland passes (eq. 3.4) with their corner turns
    (eqs. 3.5-3.8), at the first round-change overrun that plans. Without inner work the
    rounds start on the entrance edge (else the longest)."""
    limits = config.limits()
    cf = field.half_planes
    d_hl = inner_border_distance_m(
        n_h, config.implement.width_m, config.overlap_init_m, config.levee_clearance_m
    )
    offsets = headland_offsets(
        n_h, config.implement.width_m, config.overlap_init_m, config.levee_clearance_m
    )
    legs: list[Leg] = []
    approach = None
    if inner:
        for leg in inner:
            if leg.kind is SegmentKind.HEADLAND_TURN and not fits(cf, leg.poses, limits):
                raise PlanningError(f"a headland turn leaves the levee with n_h = {n_h}")
        first_edge, turn_out, approach = connection_start(cf, inner[-1].end, limits)
        legs += turn_out
    else:
        first_edge = field.entrance.edge if field.entrance is not None else _longest_edge(field)
    failure: PlanningError | None = None
    for overrun in round_change_overruns(cf, first_edge):
        budget.check()
        try:
            # stage 4: the headland passes; stage 5: their legs joined by corner turns
            passes = headland_passes(
                cf, offsets, first_edge, limits, overrun=overrun,
                outermost_work_offset_m=config.outermost_work_offset_m,
            )
            return legs + headland_legs(cf, passes, limits, cover_band_m=d_hl, approach=approach)
        except PlanningError as exc:
            failure = exc
    assert failure is not None
    raise failure


# --- the driver: the search over n_h, rounding and driving angle -----------------------


def _search(field: Field, config: TillageConfig) -> _Plan:
    """The driver around the stages: the quickest plan over n_h, roundings and driving
    angles (`_quickest`, `_plan_angle`), or of headland rounds only (`_plan_rounds_only`)
    for a field too small for inner tracks, or where no n_h plans; raises the last failure
    where nothing plans."""
    angle = field.longest_edge_angle()
    if config.driving_angle_rad is not None:
        angle = config.driving_angle_rad
    best: _Plan | None = None
    failure: PlanningError | None = None
    # a core the fewest passes that hold a headland turn already cover has no inner tracks
    small = rounds_to_cover(field, config, limit=min_headland_passes(config) + 1) <= (
        min_headland_passes(config)
    )
    if not small:
        best, failure = _quickest(field, config, [angle])
    if not small and (config.search_driving_angle or best is None):
        # the search, or where the default angle plans at no n_h (on a curved levee the
        # connection or a round change may find no corner turn there): the best-screened
        n_h = best.n_h if best is not None else min_headland_passes(config)
        searched = config if config.search_driving_angle else replace(
            config, search_full_plans=FALLBACK_ANGLES
        )
        angles = _screened_angles(field, searched, n_h)
        best, other_failure = _quickest(field, config, angles, best)
        failure = other_failure or failure
    if best is None and (small or config.headland_passes is None):
        # too small for inner tracks with their headland turns: concentric rounds only
        try:
            best = _plan_rounds_only(field, config, complete=not small)
        except PlanningError as exc:
            failure = exc
    if best is None:
        assert failure is not None
        raise failure
    return best


def _quickest(
    field: Field, config: TillageConfig, angles: Sequence[float], best: _Plan | None = None
) -> tuple[_Plan | None, PlanningError | None]:
    """The quickest of `best` and the plans at `angles` (`_plan_angle`), and the last
    failure."""
    failure: PlanningError | None = None
    for k, angle in enumerate(angles):
        budget.progress("driving angles", k / len(angles))
        try:
            plan = _plan_angle(field, config, angle)
        except PlanningError as exc:
            failure = exc
            continue
        if best is None or plan.time_s < best.time_s - 1e-9:
            best = plan
    return best, failure


def _plan_angle(field: Field, config: TillageConfig, angle: float) -> _Plan:
    """The fewest headland passes that plan at this driving angle.

    At each n_h the rounding the last inner track points to is tried first (Fig. 14), the
    other only when that one does not plan; with `search_driving_angle` both are planned
    and the quicker kept.
    """
    counts = (
        [config.headland_passes]
        if config.headland_passes is not None
        else range(min_headland_passes(config), config.max_headland_passes + 1)
    )
    failure: PlanningError | None = None
    for n_h in counts:
        budget.check()
        best: _Plan | None = None
        inner = _inner_work(field, config, angle, n_h)
        for clockwise in _roundings(field, inner[0]):
            try:
                plan = _plan_stages(
                    field, config, angle, n_h, clockwise=clockwise,
                    inner=None if clockwise else inner,
                )
            except PlanningError as exc:
                failure = exc
                continue
            if not config.search_driving_angle:
                return plan
            if best is None or plan.time_s < best.time_s - 1e-9:
                best = plan
        if best is not None:
            return best
    assert failure is not None
    raise PlanningError(f"no plan with n_h <= {counts[-1]}: {failure}") from failure


def _roundings(field: Field, legs: list[Leg]) -> tuple[bool, bool]:
    """Rounding directions (clockwise?) in the order to try them after the inner work
    `legs` (sec. 3.2, Fig. 14).

    From the last inner track the connection path turns along the edge the track runs
    into: counter-clockwise towards that edge's end vertex, clockwise towards its start.
    The nearer one comes first.
    """
    if not legs:
        return (False, True)
    exit_pose = legs[-1].end
    cf = field.half_planes
    u = np.array([math.cos(exit_pose[2]), math.sin(exit_pose[2])])
    wall = edge_ahead(cf, exit_pose[:2], u)
    start, end = cf.vertices[wall], cf.vertices[(wall + 1) % len(cf.vertices)]
    to_end, to_start = np.hypot(*(end - exit_pose[:2])), np.hypot(*(start - exit_pose[:2]))
    return (False, True) if to_end <= to_start else (True, False)


def min_headland_passes(config: TillageConfig) -> int:
    """Smallest n_h whose headland can hold a headland turn at a square border (>= 1).

    At a track end the rear axle is `offset_m` past the inner border, and a forward arc of
    R swings the tractor's outer front corner sqrt(front^2 + (R + half width)^2) - R
    beyond the arc's start along the track (front = length - rear overhang); the headland
    d_HL (eq. 3.1) must hold that plus R. Fewer passes never plan; more may be needed at
    oblique borders, which the diagnostics find.
    """
    t, w, wo = config.tractor, config.implement.width_m, config.overlap_init_m
    front = t.length_m - t.rear_overhang_m
    swing = math.hypot(front, t.min_turn_radius_m + 0.5 * t.width_m)
    need = config.implement.offset_m + swing + config.levee_margin_m
    passes = math.ceil((need - wo - config.levee_clearance_m) / (w - wo) - 1e-9)
    return max(1, min(passes, config.max_headland_passes))


def candidate_angles(field: Field) -> list[float]:
    """Driving angles the search tries (rad): every edge direction, then a coarse sweep.

    The longest edge's direction (the default plan) comes first, so the search never does
    worse; a candidate within 1 deg of an earlier one or of its opposite is dropped.
    """
    edges = field.edge_vectors()
    angles = [field.longest_edge_angle(), *np.arctan2(edges[:, 1], edges[:, 0])]
    angles += list(np.radians(np.arange(0.0, 180.0, ANGLE_SWEEP_STEP_DEG)))
    unique: list[float] = []
    for a in angles:
        if all(abs(math.sin(a - b)) > math.sin(math.radians(1.0)) for b in unique):
            unique.append(float(a))
    return unique


def _screened_angles(field: Field, config: TillageConfig, n_h: int) -> list[float]:
    """The `config.search_full_plans` candidates after the default (`candidate_angles`)
    with the quickest `_screen_time_s` at n_h passes, quickest first."""
    others = candidate_angles(field)[1:]
    frames = [(f, f.half_planes, f is not field) for f in (field, _mirrored(field))]
    estimates = [_screen_time_s(frames, config, angle, n_h) for angle in others]
    ranked = sorted(range(len(others)), key=estimates.__getitem__)
    return [others[i] for i in ranked[: config.search_full_plans]]


def _screen_time_s(
    frames: Sequence[tuple[Field, ConvexField, bool]],
    config: TillageConfig,
    angle: float,
    n_h: int,
) -> float:
    """What of a plan's time (s) at `angle` with n_h passes depends on the angle, estimated
    from the track layout alone (the search's screen).

    Per rounding (`frames`: field, levee, clockwise; the clockwise round in the mirror
    image, as `_plan_stages` plans it): the inner tracks (eq. 3.1) at work speed, their
    headland turns in the pattern's order (one-way or gathering, Fig. 10, whatever
    `config.orderer`) at their closed-form lengths (`HeadlandTurn.length_m`), and the connection
    path's arc and straight (Fig. 14) at turn speed; the quicker rounding counts. Left out
    is the outer work, which runs along the edges at any angle (at one n_h its time
    varies by some 0.5 % between angles: the first edge, the corner into it), and the
    headland turns' clearance. inf where no track or connection arc fits.
    """
    best = math.inf
    for frame, cf, clockwise in frames:
        layout = _layout(frame, config, math.pi - angle if clockwise else angle, n_h)
        if not layout.tracks:
            return math.inf
        turn, fallback = _turns(config)
        order = _pattern_order(config, len(layout.tracks))
        poses = _track_poses(layout.tracks, order, True, config.implement.offset_m)
        turning = 0.0
        for (_, exit_pose), (entry, _) in itertools.pairwise(poses):
            dx, lateral = to_frame(entry[None, :], exit_pose)[0, :2]
            joining = turn if fallback is None or turn.feasible(lateral) else fallback
            turning += joining.length_m(dx, lateral)
        try:
            _, arc_leg, (_, _, t_lo, t_hi) = connection_start(cf, poses[-1][1], config.limits())
        except PlanningError:
            continue
        turning += arc_leg[0].length_m + t_hi - t_lo
        working = sum(track.length_m for track in layout.tracks)
        best = min(best, working / config.work_speed_mps + turning / config.turn_speed_mps)
    return best


def rounds_to_cover(field: Field, config: TillageConfig, *, limit: int | None = None) -> int:
    """Fewest headland rounds (eq. 3.4 offsets) whose swaths, out to L_c + w/2, leave no core.

    With `limit` the count stops there (the answer is then "at least `limit`").
    """
    w, wo = config.implement.width_m, config.overlap_init_m
    rounds = 1
    while rounds != limit and not field.inset(
        headland_offsets(rounds, w, wo, config.levee_clearance_m)[-1] + 0.5 * w
    ).is_empty:
        rounds += 1
    return rounds


def _plan_rounds_only(field: Field, config: TillageConfig, *, complete: bool = False) -> _Plan:
    """Outer work alone (no inner tracks): concentric headland rounds with corner turns.

    For a field too small for inner tracks and their headland turns (the dissertation's
    586.7 m2 trapezoid, sec. 3.3, was worked this way). Rounds at the eq. 3.4 offsets are
    added until their swaths leave no core; the most rounds (up to that) whose corner turns
    all fit are kept, from the first rounding (counter-clockwise, then clockwise as the
    mirror image) and starting edge (`_shortest_edges_first`) that allows them: the
    corner-turn search is slow where it fails, so the rest are not tried. With
    `config.corner_clean_ups` every outermost pass is followed by its corner clean-up where
    the turns allow one (`headland_passes(clean_ups=True)`). X and C plans are the same:
    they differ only in headland turns, which this plan has none of.
    `config.headland_passes` does not apply. With `complete` (a field with room for inner
    tracks where none planned) only the rounds that leave no core are tried: fewer would
    leave its middle untilled.
    """
    w, wo, clearance = config.implement.width_m, config.overlap_init_m, config.levee_clearance_m
    limits = config.limits()
    failure: PlanningError | None = None
    most = rounds_to_cover(field, config)
    for n_h in range(most, most - 1 if complete else 0, -1):
        offsets = headland_offsets(n_h, w, wo, clearance)
        band = inner_border_distance_m(n_h, w, wo, clearance)
        for clockwise in (False, True):
            frame_field = _mirrored(field) if clockwise else field
            cf = frame_field.half_planes
            for first_edge in _shortest_edges_first(frame_field):
                budget.check()
                try:
                    passes = headland_passes(
                        cf, offsets, first_edge, limits, clean_ups=config.corner_clean_ups,
                        outermost_work_offset_m=config.outermost_work_offset_m,
                    )
                    legs = headland_legs(cf, passes, limits, cover_band_m=band)
                except PlanningError as exc:
                    failure = exc
                    continue
                if clockwise:
                    legs = [replace(leg, poses=_mirror_poses(leg.poses)) for leg in legs]
                layout = TrackLayout(
                    tracks=(), overlap_m=0.0, inner_area=Polygon(), spacing_m=w - wo
                )
                angle = field.longest_edge_angle()
                return _Plan(legs, n_h, layout, angle, clockwise, _duration(legs, config))
    raise PlanningError(
        f"field {field.name!r}: no headland round has corner turns inside the levee"
        + (f" ({failure})" if failure is not None else "")
    )


def _shortest_edges_first(field: Field) -> list[int]:
    """The `ROUNDS_ONLY_START_EDGES` shortest edges, shortest first: where rounds-only
    planning starts.

    The first pass needs no corner turn into it, and reversing onto an outermost pass
    (module docstring of `paddy.planning.headland`) is hardest along a short edge.
    """
    edges = field.edge_vectors()
    order = np.argsort(np.hypot(edges[:, 0], edges[:, 1]), kind="stable")
    return [int(e) for e in order[:ROUNDS_ONLY_START_EDGES]]


# --- the route's figures and the mirror image ------------------------------------------


def _with_figures(
    route: Route, field: Field, config: TillageConfig, best: _Plan, plan_ms: float
) -> Route:
    """`route` with the plan's figures in `route.info` (see `plan_tillage`)."""
    return route.with_info(
        operation="tillage",
        pattern=config.pattern.value,
        n_h=best.n_h,
        n_i=len(best.layout.tracks),
        headland_only=not best.layout.tracks,
        **({"note": HEADLAND_ONLY_NOTE} if not best.layout.tracks else {}),
        w_o_m=round(best.layout.overlap_m, 4),
        driving_angle_deg=round(math.degrees(best.angle_rad) % 360.0, 3),
        rounding="cw" if best.clockwise else "ccw",
        plan_ms=round(plan_ms, 3),
        **route_figures(route, field),
    )


def _duration(legs: list[Leg], config: TillageConfig) -> float:
    """Predicted time (s) of legs: work speed with the hitch down, turn speed elsewhere."""
    return sum(
        leg.length_m / (config.work_speed_mps if leg.hitch else config.turn_speed_mps)
        for leg in legs
    )


def _longest_edge(field: Field) -> int:
    edges = field.edge_vectors()
    return int(np.argmax(np.hypot(edges[:, 0], edges[:, 1])))


def _mirrored(field: Field) -> Field:
    """The field reflected in the y axis (x -> -x), re-oriented counter-clockwise (its
    boundary is conditioned already: tolerance 0)."""
    return Field.from_vertices(field.vertices * [-1.0, 1.0], name=field.name, tolerance_m=0.0)


def _mirror_poses(poses: np.ndarray) -> np.ndarray:
    return np.column_stack([-poses[:, 0], poses[:, 1], math.pi - poses[:, 2]])
