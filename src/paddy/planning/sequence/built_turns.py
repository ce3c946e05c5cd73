"""Costs from the turn builder: the route's own C turns (levee-aware) and the exits where
the connection path fits, and the order problem of the inner tracks costed with them."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from paddy.errors import PlanningError, PlanningTimeoutError
from paddy.geometry.clearance import ConvexField, pose_clearance
from paddy.planning import budget
from paddy.planning.headland import ManoeuvreLimits, connection_start
from paddy.planning.sequence.costs import AnalyticCTurn, TabulatedTurnLengths, tabulate_turn_lengths
from paddy.planning.sequence.ends import layout_of_tracks
from paddy.planning.sequence.problem import SequenceProblem
from paddy.planning.tracks import InnerTrack, TrackLayout
from paddy.planning.turns import CTurn, turn_legs
from paddy.route import SegmentKind

BUILT_TURN_GAP = 20
"""Track-index gap up to which `c_turn_table` builds the real C turn (farther: analytic)."""


def c_turn_table(
    tracks: tuple[InnerTrack, ...], *, field: ConvexField, limits: ManoeuvreLimits,
    implement_width_m: float,
) -> TabulatedTurnLengths:
    """d_turn of eq. 4.1 from the `CTurn`s the route would drive (rear-axle path length, m),
    each built once; turns whose tractor or implement outline leaves the levee are
    `blocked`, so the order avoids them where it can."""
    layout = layout_of_tracks(tracks, implement_width_m=implement_width_m)
    turn = CTurn(limits.radius_m)

    def pose(track: InnerTrack, at_end: bool, leaving: bool) -> np.ndarray:
        forward = at_end == leaving  # leave at the end ends / enter at the start ends forward
        heading = track.direction if forward else track.direction + math.pi
        u = np.array([math.cos(heading), math.sin(heading)])
        point = np.asarray(track.end if at_end else track.start)
        return np.array([*(point + limits.offset_m * u), heading])

    def length_of(i: int, j: int, at_end: bool) -> float | None:
        legs = turn_legs(turn, pose(tracks[i], at_end, True), pose(tracks[j], at_end, False),
                         SegmentKind.HEADLAND_TURN)
        poses = np.vstack([leg.poses for leg in legs])
        if pose_clearance(field, poses, limits.body).min() < limits.margin_m:
            return None
        return sum(leg.length_m for leg in legs)

    fallback = AnalyticCTurn(turn_radius_m=limits.radius_m, implement_width_m=implement_width_m)
    return tabulate_turn_lengths(layout, length_of, turn_radius_m=limits.radius_m,
                                 fallback=fallback, max_index_gap=BUILT_TURN_GAP)


def blocked_exits(
    tracks: tuple[InnerTrack, ...], *, field: ConvexField, limits: ManoeuvreLimits
) -> np.ndarray:
    """(2, n) True where connection path 2 (`connection_start`) cannot leave track k driven
    backward [0] / forward [1]: the arc onto the edge ahead leaves the levee."""
    out = np.zeros((2, len(tracks)), dtype=bool)
    for k, track in enumerate(tracks):
        for forward in (False, True):
            budget.check()
            heading = track.direction if forward else track.direction + math.pi
            u = np.array([math.cos(heading), math.sin(heading)])
            exit_xy = np.asarray(track.end if forward else track.start) + limits.offset_m * u
            try:
                connection_start(field, np.array([*exit_xy, heading]), limits)
            except PlanningTimeoutError:
                raise
            except PlanningError:
                out[int(forward), k] = True
    return out


def inner_track_problem(
    layout: TrackLayout,
    field: ConvexField,
    *,
    limits: ManoeuvreLimits,
    implement_width_m: float,
    odd_then_even: bool,
    entrance_xy: Sequence[float] | None = None,
    start_weight: float = 1.0,
    end_weight: float = 1.0,
    exit_limits: ManoeuvreLimits | None = None,
) -> SequenceProblem:
    """The order problem of `paddy.planning.tracks.inner_tracks` output, costed with the C
    turns the route will drive (`c_turn_table`, levee-aware) and, with `exit_limits`, the
    exits where the connection path fits (`blocked_exits`). Puddling: `odd_then_even`;
    tillage with the C pattern: one block."""
    turns = c_turn_table(layout.tracks, field=field, limits=limits,
                         implement_width_m=implement_width_m)
    exits = None if exit_limits is None else blocked_exits(layout.tracks, field=field,
                                                           limits=exit_limits)
    return SequenceProblem.build(
        layout_of_tracks(layout.tracks, inner_area=layout.inner_area,
                         implement_width_m=implement_width_m),
        implement_width_m=implement_width_m, turn_radius_m=limits.radius_m,
        entrance_xy=entrance_xy, start_weight=start_weight, end_weight=end_weight,
        odd_then_even=odd_then_even, turn_lengths=turns, blocked=turns.blocked,
        blocked_exits=exits,
    )
