"""The puddling and leveling planner (dissertation ch. 4, Figs. 30, 31 and 33).

One route does one puddling pass (rotary cultivator, 2.2 m) and two leveling passes (paddy
drive harrow behind it, 2.4 m with its wings folded, 5.64 m unfolded) over the whole field,
in four stages:

1. the outermost headland round, wings folded, starting at the corner nearest the
   entrance (the tractor is "placed in a corner" and collects soil from the levee inward);
   where ideal-following leveling would stay below `leveling_target_pct`, the cheapest of
   its corners get a clean-up of the notch forward work leaves there (the tractor turns
   round, reverses into the corner along the pass's line and works the notch back out:
   `headland_passes(clean_ups=...)`, as for the tillage planner's headland rounds);
2. connection path 1 into the first odd-numbered inner track, then the odd-numbered tracks
   (1, 3, 5, ... counted across the field), wings folded: churning and pre-leveling;
3. the even-numbered tracks with the wings unfolded, leveling the softened odd swaths a
   second time;
4. connection path 2 from the last track (Fig. 14) and the remaining headland rounds with
   the wings unfolded, re-leveling the headland the turns have crossed.

In stages 3 and 4 the wings are out where the harrow works and folded in the hitch-up
manoeuvres between passes, and they never open within half their span (2.82 m) of the
levee, where they would reach over it.

Which implement sets what (our reading of ch. 4, whose simulations plan with "the working
swath" 2.2 m, dissertation line 1221, on a rig with "a paddy drive harrow with foldable
wings attached to a rotary cultivator", line 1382, Fig. 38 b): the rotary's swath w sets
the track spacing w - w_o and the headland offsets (eq. 3.4), since puddling is the work
that must cover the field and the harrow, wider even folded, levels whatever the rotary
worked; the levee clearance of those offsets keeps the folded harrow, 0.1 m wider each
side, inside on the outermost round (`harrow_clearance_m`). The route's x/y is the
rotary's centre, and the LBO (0.1 m) is the tracker's switching distance for that point,
the same for every implement. Every manoeuvre (corner turns, C turns, both connection
paths) keeps the whole rig on the hitch inside the levee by `levee_margin_m`: tractor,
rotary and the harrow behind it (`rig_limits`), folded up to stage 3, unfolded from there;
its waypoints keep the rotary's 0.5 w from the levee, or half the harrow's span where the
wings are out (diagnostic 1; the folded harrow's 0.1 m more each side is the outline's to
keep), and the route is judged with the harrow's outline as the `wings` column sets it
(`check_route(towed=...)`).

Consecutive tracks are never adjacent, so every headland turn is a C turn (`CTurn`); the
track order comes from `paddy.planning.sequence` (GA, gathering or exact), costed with the
lengths of the very C turns the route will drive. Geometry comes from the tillage planner's
building blocks (`inner_tracks`, `connect_tracks`, `headland_passes`, `headland_legs`,
`corner_turn`, `connection_start`) with its configuration and diagnostics; nothing here
re-derives it. Frames: `map` (ENU, metres); the route's x/y is the rotary cultivator's
centre, the planning implement (track spacing w - w_o, headland offsets eq. 3.4).

Connection path 1 is a corner turn (forward arc, alignment, reversing S, as in eqs.
3.5-3.7) from the last outermost pass into the first track's entry pose: the outermost
round ends where that turn fits. Stage 4 needs n_h >= 2; the planner starts there and adds
passes until every diagnostic passes, like the tillage planner.
"""

from __future__ import annotations

import time
from collections.abc import Collection
from dataclasses import dataclass, field, replace

import numpy as np
import shapely

from paddy.coverage import CoverageRaster
from paddy.errors import ConfigError, PlanningError, PlanningTimeoutError
from paddy.field import Field
from paddy.geometry.clearance import ConvexField, pose_clearance
from paddy.geometry.frames import point_ahead
from paddy.machine import HARROW, Implement, default_machine
from paddy.planning import budget
from paddy.planning.diagnostics import INSIDE_TOL_M, check_route
from paddy.planning.figures import route_figures
from paddy.planning.headland import (
    MIN_PASS_M,
    HeadlandPass,
    ManoeuvreLimits,
    connection_start,
    corner_turn,
    headland_legs,
    headland_offsets,
    headland_passes,
)
from paddy.planning.sequence.built_turns import inner_track_problem
from paddy.planning.sequence.genetic import GeneticOrder
from paddy.planning.sequence.orderers import solve
from paddy.planning.sequence.problem import SequenceProblem, TrackOrder, TrackOrderer
from paddy.planning.tillage import (
    TillageConfig,
    TurnPattern,
    connect_tracks,
    min_headland_passes,
)
from paddy.planning.tracks import InnerTrack, TrackLayout, inner_border_distance_m, inner_tracks
from paddy.planning.turns import CTurn, Leg, XTurn, legs_to_waypoints
from paddy.rig import body_points
from paddy.route import Route, SegmentKind, Waypoint

MIN_HEADLAND_PASSES = 2
"""Stage 1 takes the outermost round, stage 4 at least one more."""


@dataclass(frozen=True, kw_only=True)
class PuddlingConfig:
    """The puddling/leveling planner's settings (SI units)."""

    geometry: TillageConfig = field(default_factory=lambda: TillageConfig(pattern=TurnPattern.C))
    """Tractor, planning implement (the rotary cultivator), overlaps, speeds, LBO, levee
    clearance and margin, n_h (None: search from 2): shared with the tillage planner."""
    harrow: Implement = field(default_factory=lambda: default_machine().implement(HARROW))
    """The leveler behind the rotary: folded in stages 1-2, unfolded in stages 3-4."""
    orderer: TrackOrderer = field(default_factory=GeneticOrder)
    """Track order of stages 2-3 (`paddy.planning.sequence`)."""
    entrance_xy: tuple[float, float] | None = None
    """Point the eq. 4.6 distances are measured from; None: the field's entrance, else the
    corner the route starts in."""
    start_weight: float = 1.0
    """w1 of eq. 4.6."""
    end_weight: float = 1.0
    """w2 of eq. 4.6."""
    leveling_target_pct: float | None = 99.5
    """Ideal-following leveling coverage (%) the planner adds corner clean-ups to the
    outermost round for (some 4 m2 leveled for some 80 m of travel each),
    cheapest first and no more than reach it; None: none."""

    def __post_init__(self) -> None:
        if self.geometry.pattern is not TurnPattern.C:
            raise ConfigError(
                "puddling joins non-adjacent tracks with C turns, got pattern "
                f"{self.geometry.pattern}"
            )
        if self.harrow.wings_width_m is None:
            raise ConfigError(f"harrow {self.harrow.name!r} has no wings (wings_width_m is None)")
        n_h = self.geometry.headland_passes
        if n_h is not None and n_h < MIN_HEADLAND_PASSES:
            raise ConfigError(
                f"puddling needs headland_passes >= {MIN_HEADLAND_PASSES} (stage 1 and stage 4), "
                f"got {n_h}"
            )
        target = self.leveling_target_pct
        if target is not None and not 0.0 < target <= 100.0:
            raise ConfigError(f"leveling_target_pct {target} must lie in (0, 100]")
        if self.start_weight < 0.0 or self.end_weight < 0.0:
            raise ConfigError(
                f"entrance weights w1 {self.start_weight}, w2 {self.end_weight} must be >= 0"
            )


@dataclass(frozen=True)
class _Round:
    """Stage 1's round as planned: its passes and where the last one ends (rear-axle t),
    for connection path 1 into the first track."""

    passes: list[HeadlandPass]
    last_end: float
    cover_band_m: float


@dataclass(frozen=True)
class _Stages:
    outermost: list[Leg]
    """Stage 1's round (wings folded), up to connection path 1."""
    round: _Round
    """What `outermost` is built from (`_round_legs`)."""
    folded: list[Leg]
    """Connection path 1 and the odd tracks (wings folded)."""
    unfolded: list[Leg]
    order: TrackOrder
    n_h: int
    tracks: tuple[InnerTrack, ...]
    overlap_m: float
    sequence_ms: float
    cleanups: int = 0
    """Corner clean-ups in `outermost`."""


def plan_puddling(field: Field, config: PuddlingConfig) -> Route:
    """Four-stage puddling/leveling route for a convex field (see module docstring).

    `route.info`: operation, sequence (method), order (track numbers, 1-based),
    first_forward, n_h, n_i, w_o_m, turn_model_m (eq. 4.1 sum of the order),
    infeasible_transitions, corner_cleanups (in stage 1), sequence_ms,
    plan_ms, predicted time/distance, efficiencies.
    Raises PlanningError for concave fields or when no n_h up to `max_headland_passes`
    passes the diagnostics.
    """
    started = time.perf_counter()
    geometry = config.geometry
    if not field.is_convex():
        worst = float(np.degrees(field.interior_angles().max()))
        raise PlanningError(
            f"field {field.name!r} is concave (interior angle {worst:.1f} deg > 180): the "
            "puddling planner needs a convex field"
        )
    # fewer passes than a headland turn at a square border needs never plan (and each try
    # orders the tracks first)
    fewest = max(MIN_HEADLAND_PASSES, min_headland_passes(_geometry(config)))
    counts = (
        [geometry.headland_passes] if geometry.headland_passes is not None
        else range(fewest, geometry.max_headland_passes + 1)
    )
    failure: PlanningError | None = None
    for n_h in counts:
        budget.check()
        budget.progress(f"n_h = {n_h}", 0.0)
        try:
            stages = _cleaned(field, _plan_with(field, config, n_h), config)
            route = _route_of(field, stages, config)
        except PlanningTimeoutError:
            raise
        except PlanningError as exc:
            failure = exc
            continue
        problems = check_route(
            field, route, geometry.tractor, geometry.implement, towed=config.harrow
        )
        if problems:
            failure = PlanningError(f"n_h = {n_h}: {problems[0].message}")
            continue
        return _with_info(route, stages, field, config, started)
    assert failure is not None
    raise PlanningError(f"no puddling plan with n_h <= {counts[-1]}: {failure}") from failure


def harrow_clearance_m(config: PuddlingConfig) -> float:
    """Levee clearance of the headland offsets (eq. 3.4) that keeps the folded harrow, wider
    than the rotary it follows, inside the levee on the outermost round (m)."""
    geometry = config.geometry
    spill = 0.5 * (config.harrow.width_m - geometry.implement.width_m)
    return max(geometry.levee_clearance_m, spill + geometry.levee_margin_m)


def _geometry(config: PuddlingConfig) -> TillageConfig:
    return replace(config.geometry, levee_clearance_m=harrow_clearance_m(config))


def _inner_tracks(field: Field, config: PuddlingConfig, n_h: int) -> TrackLayout:
    geometry = _geometry(config)
    w, wo = geometry.implement.width_m, geometry.overlap_init_m
    d_hl = inner_border_distance_m(n_h, w, wo, geometry.levee_clearance_m)
    layout = inner_tracks(
        field, width_m=w, inner_border_m=d_hl, overlap_init_m=wo,
        overlap_min_m=geometry.overlap_min_m, angle_rad=geometry.driving_angle_rad,
    )
    if len(layout.tracks) < 2:
        raise PlanningError(f"field {field.name!r} leaves {len(layout.tracks)} inner track(s)")
    return layout


def sequence_problem(field: Field, config: PuddlingConfig, n_h: int) -> SequenceProblem:
    """The track-order problem of the inner work with n_h headland passes: odd tracks then
    even ones, C-turn lengths from `CTurn`, eq. 4.6 distances from the entrance (the
    configured point, else the field's entrance, else the corner the route starts in)."""
    geometry = _geometry(config)
    layout = _inner_tracks(field, config, n_h)
    w = geometry.implement.width_m
    entrance = config.entrance_xy
    if entrance is None:
        entrance = (field.entrance.x, field.entrance.y) if field.entrance is not None else (
            tuple(field.vertices[start_edges(field, None)[0]])
        )
    return inner_track_problem(
        layout, field.half_planes, limits=rig_limits(config, wings=False),
        implement_width_m=w, odd_then_even=True, entrance_xy=entrance,
        start_weight=config.start_weight, end_weight=config.end_weight,
        exit_limits=rig_limits(config, wings=True),
    )


def rig_limits(config: PuddlingConfig, *, wings: bool) -> ManoeuvreLimits:
    """Manoeuvre limits of the whole rig on the hitch: the outline of tractor and rotary
    (`body_points`) and the harrow's behind them, its wings unfolded or folded (rear-axle
    body frame); the rotary's centre, which the route follows, keeps 0.5 w from the levee
    (diagnostic 1)."""
    geometry = _geometry(config)
    body = body_points(geometry.tractor, geometry.implement, config.harrow, wings=wings)
    return replace(geometry.limits(), body=body)


def _plan_with(field: Field, config: PuddlingConfig, n_h: int) -> _Stages:
    geometry = _geometry(config)
    w, wo = geometry.implement.width_m, geometry.overlap_init_m
    limits = rig_limits(config, wings=False)
    cf = field.half_planes
    d_hl = inner_border_distance_m(n_h, w, wo, geometry.levee_clearance_m)
    layout = _inner_tracks(field, config, n_h)
    offsets = headland_offsets(n_h, w, wo, geometry.levee_clearance_m)
    radius = geometry.tractor.min_turn_radius_m
    offset = geometry.implement.offset_m
    candidates = start_edges(field, config.entrance_xy)
    ordering_started = time.perf_counter()
    order = solve(sequence_problem(field, config, n_h), config.orderer)
    sequence_ms = 1000.0 * (time.perf_counter() - ordering_started)
    inner = connect_tracks(
        layout.tracks, order.tracks, first_forward=order.first_forward, turn=CTurn(radius),
        offset_m=offset, fallback=XTurn(radius),
    )
    for leg in inner:
        if leg.kind is SegmentKind.HEADLAND_TURN and (
            pose_clearance(cf, leg.poses, limits.body).min() < limits.margin_m
        ):
            raise PlanningError(f"a headland turn leaves the levee with n_h = {n_h}")
    outer, connection = _outermost_round(
        cf, limits, offsets[0], candidates, inner[0].poses[0], d_hl
    )
    # stage 3 starts with the turn out of the last odd track
    odd_tracks = len(order.tracks) - len(order.tracks) // 2
    split = _leg_index_of_track(inner, odd_tracks) + 1
    # stage 4: connection path 2 (Fig. 14) and the remaining rounds
    unfolded = rig_limits(config, wings=True)
    first_edge, turn_out, approach = connection_start(cf, inner[-1].end, unfolded)
    remaining = headland_passes(cf, offsets[1:], first_edge, unfolded)
    stage4 = headland_legs(cf, remaining, unfolded, cover_band_m=d_hl, approach=approach)
    return _Stages(
        outermost=_round_legs(cf, limits, outer, config)[0],
        round=outer,
        folded=connection + inner[:split],
        unfolded=inner[split:] + turn_out + stage4,
        order=order, n_h=n_h, tracks=layout.tracks, overlap_m=layout.overlap_m,
        sequence_ms=sequence_ms,
    )


def _outermost_round(
    cf: ConvexField, limits: ManoeuvreLimits, offset_m: float, edges: list[int],
    entry: np.ndarray, cover_band_m: float,
) -> tuple[_Round, list[Leg]]:
    """Stage 1 and connection path 1: the outermost round from the first of `edges` where
    the corner turn from its last pass into the first track's `entry` (rear-axle pose) fits;
    the last pass ends where that turn allows. Returns (round, connection legs)."""
    failure: PlanningError | None = None
    for start_edge in edges:
        budget.check()
        outer = headland_passes(cf, np.array([offset_m]), start_edge, limits)
        if not outer:
            raise PlanningError("the field has no room for the outermost headland round")
        last = outer[-1]
        try:
            t_end, connection = corner_turn(
                cf, limits, (last.origin, last.direction, last.t_start + MIN_PASS_M, last.t_max),
                entry, SegmentKind.CONNECTION,
            )
        except PlanningTimeoutError:
            raise
        except PlanningError as exc:
            failure = exc
            continue
        return _Round(outer, t_end, cover_band_m), connection
    assert failure is not None
    raise PlanningError(f"no connection path into the first track: {failure}") from failure


def _round_legs(
    cf: ConvexField, limits: ManoeuvreLimits, outer: _Round, config: PuddlingConfig,
    clean_ups: Collection[int] = (),
) -> tuple[list[Leg], int]:
    """The legs of stage 1's round with corner clean-ups (`headland_passes`) after its
    passes along the edges `clean_ups`, and how many of those fit."""
    passes = outer.passes
    if clean_ups:
        passes = headland_passes(
            cf, np.array([passes[0].offset_m]), passes[0].edge, limits, clean_ups=clean_ups
        )
    # the leveler trails the rotary: its notch ends that much farther back, twice over
    trail = max(0.0, config.harrow.offset_m - config.geometry.implement.offset_m)
    legs = headland_legs(
        cf, passes, limits, cover_band_m=outer.cover_band_m, clean_up_overlap_m=2.0 * trail
    )
    last = outer.passes[-1]
    legs[-1] = replace(legs[-1], poses=np.vstack([last.pose(last.t_start),
                                                  last.pose(outer.last_end)]))
    worked = sum(leg.kind is SegmentKind.HEADLAND_PASS for leg in legs)
    return legs, worked - len(outer.passes)


def _cleaned(field: Field, stages: _Stages, config: PuddlingConfig) -> _Stages:
    """`stages` with corner clean-ups in stage 1's round (`headland_legs`), the cheapest
    (least extra travel) first, until ideal-following leveling coverage reaches
    `leveling_target_pct` (all that fit where it does not)."""
    target = config.leveling_target_pct
    if target is None:
        return stages
    limits = rig_limits(config, wings=False)
    cf = field.half_planes
    base = sum(leg.length_m for leg in stages.outermost)
    options: list[tuple[float, int]] = []  # (extra m, edge)
    for edge in {p.edge for p in stages.round.passes[:-1]}:
        budget.check()
        legs, fitted = _round_legs(cf, limits, stages.round, config, (edge,))
        if fitted:
            options.append((sum(leg.length_m for leg in legs) - base, edge))
    options.sort()
    chosen: list[int] = []
    cleaned = stages
    while options and _leveling_pct(field, cleaned, config) < target:
        budget.check()
        budget.progress("corner clean-ups", len(chosen) / (len(chosen) + len(options)))
        chosen.append(options.pop(0)[1])
        legs, fitted = _round_legs(cf, limits, stages.round, config, chosen)
        cleaned = replace(stages, outermost=legs, cleanups=fitted)
    return cleaned


def _leveling_pct(field: Field, stages: _Stages, config: PuddlingConfig) -> float:
    """Ideal-following leveling coverage (%) of the route of `stages`."""
    route = _route_of(field, stages, config)
    return route_traffic(field, route, config)["leveling"].report().covered_pct


def start_edges(field: Field, entrance_xy: tuple[float, float] | None) -> list[int]:
    """Edges the outermost round may start on, best first: by the distance of their first
    corner (where the round starts and ends) to the entrance; without an entrance the
    longest edge first, then counter-clockwise."""
    n = len(field.vertices)
    if entrance_xy is None and field.entrance is None:
        edges = field.edge_vectors()
        first = int(np.argmax(np.hypot(edges[:, 0], edges[:, 1])))
        return [(first + k) % n for k in range(n)]
    point = np.asarray(entrance_xy if entrance_xy is not None else field.entrance.xy)
    return [int(k) for k in np.argsort(np.hypot(*(field.vertices - point).T), kind="stable")]


def _leg_index_of_track(legs: list[Leg], count: int) -> int:
    """Index of the `count`-th INNER_TRACK leg (1-based count)."""
    seen = 0
    for k, leg in enumerate(legs):
        if leg.kind is SegmentKind.INNER_TRACK:
            seen += 1
            if seen == count:
                return k
    raise PlanningError(f"the inner work has {seen} tracks, not {count}")


def _route_of(field: Field, stages: _Stages, config: PuddlingConfig) -> Route:
    geometry = config.geometry

    def waypoints(legs: list[Leg]) -> list[Waypoint]:
        return legs_to_waypoints(
            legs, geometry.implement, work_speed_mps=geometry.work_speed_mps,
            turn_speed_mps=geometry.turn_speed_mps, lbo_m=geometry.lbo_m,
        )

    every = waypoints(stages.outermost + stages.folded + stages.unfolded)
    folded = len(waypoints(stages.outermost + stages.folded))
    # From stage 3 on the wings are out while the harrow works (from the waypoint a worked
    # segment starts at) and folded in the hitch-up manoeuvres between passes, where 5.64 m
    # of harrow would reach over the levee; they never open closer to the levee than half
    # their span.
    working = [w.hitch for w in every] + [False]
    room = field.inset(0.5 * config.harrow.working_width(True) - INSIDE_TOL_M)
    clear = shapely.contains_xy(room, *np.array([(w.x, w.y) for w in every]).T)
    return Route(tuple(every[:folded]) + tuple(
        replace(w, wings=bool(clear[k] and (working[k] or working[k + 1])))
        for k, w in enumerate(every[folded:], start=folded)
    ))


def _with_info(
    route: Route, stages: _Stages, field: Field, config: PuddlingConfig, started: float
) -> Route:
    order = stages.order
    return route.with_info(
        operation="puddling",
        pattern="C",
        sequence=str(order.info.get("method", type(config.orderer).__name__)),
        order=[t + 1 for t in order.tracks],
        first_forward=order.first_forward,
        turn_model_m=round(order.turn_m, 3),
        infeasible_transitions=order.infeasible_transitions,
        sequence_ms=round(stages.sequence_ms, 3),
        corner_cleanups=stages.cleanups,
        n_h=stages.n_h,
        n_i=len(stages.tracks),
        w_o_m=round(stages.overlap_m, 4),
        plan_ms=round(1000.0 * (time.perf_counter() - started), 3),
        **route_figures(route, field),
    )


def traffic_rasters(
    field: Field,
    xy: np.ndarray,
    headings: np.ndarray,
    hitch: np.ndarray,
    wings: np.ndarray,
    *,
    config: PuddlingConfig,
    cell_m: float = 0.05,
) -> dict[str, CoverageRaster]:
    """Traffic-intensity rasters (sec. 4.2.3, Figs. 37 b and 42) of one operation.

    `xy`, `headings`, `hitch`, `wings`: samples of the rotary's centre (map frame), body yaw
    (rad), implement down and wings unfolded, from a route with ideal following
    (`route_traffic`) or from a simulated or recorded trajectory. "puddling" sweeps the
    rotary's width; "leveling" the harrow's, folded or unfolded per sample, at the harrow's
    own centre (`offset_m` further behind the rear axle than the rotary's).
    """
    rotary, harrow = config.geometry.implement, config.harrow
    xy = np.asarray(xy, dtype=float)
    headings = np.asarray(headings, dtype=float)
    down = np.asarray(hitch, dtype=bool)
    harrow_xy = np.column_stack(
        point_ahead(*xy.T, headings, rotary.offset_m - harrow.offset_m)
    )
    puddling = CoverageRaster(field, cell_m=cell_m)
    puddling.sweep(xy, headings, rotary.width_m, down)
    leveling = CoverageRaster(field, cell_m=cell_m)
    widths = np.where(np.asarray(wings, dtype=bool), harrow.working_width(True), harrow.width_m)
    leveling.sweep(harrow_xy, headings, widths, down)
    return {"puddling": puddling, "leveling": leveling}


def route_traffic(field: Field, route: Route, config: PuddlingConfig) -> dict[str, CoverageRaster]:
    """`traffic_rasters` of a puddling route followed ideally (straight between waypoints)."""
    return traffic_rasters(
        field, route.xy, route.headings, route.column("hitch"), route.column("wings"),
        config=config,
    )
