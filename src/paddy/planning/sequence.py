"""Order of the inner tracks for C-type headland turns (dissertation section 4, eqs. 4.1-4.7).

The tracks are numbered across the field (track number k + 1 is index k here), all parallel.
Track k runs from its start end `start_xy[k]` to its end end `end_xy[k]` ("forward"). With
C turns the tractor leaves a track at the end it drove to and enters the next one from the
same side of the field, so the directions alternate with the position in the order: the
turn after position p is made at the end ends if position p is driven forward, else at the
start ends. An order is therefore the track sequence plus the direction of its first track.

The cost of an order (eq. 4.6) is the sum over its turns of the turn distance (eq. 4.1)
times the infeasibility factor (eq. 4.5), plus the entrance-weighted distances to its
first entry point and from its last exit point. For puddling (eqs. 4.2-4.4) the order visits
the odd-numbered tracks first, then the even-numbered ones; the turn from the last odd track
to the first even one (eq. 4.4) is an ordinary turn of the sequence. Tillage with the C
pattern uses a single block of all tracks.

Eq. 4.1 is printed with tan; we use the cot correction of SPEC: a swath of half-width 0.5 w
meeting the inner border at the acute angle phi must run 0.5 w cot(phi) past it (0 when
perpendicular), at the exit and at the re-entry end.

Orders (`Gathering`, `OneWay`, `GeneticOrder`, `ExactOrder`) share one protocol,
`TrackOrderer.order(problem) -> TrackOrder`. Only the optimising orders (GA, exact) promise
to avoid infeasible (closer than 2R) transitions whenever a feasible order exists; the two
fixed patterns report theirs in `TrackOrder.infeasible_transitions`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from paddy.errors import ConfigError, PlanningError, PlanningTimeoutError
from paddy.geometry.clearance import ConvexField, pose_clearance
from paddy.planning import budget
from paddy.planning.headland import ManoeuvreLimits, connection_start
from paddy.planning.tracks import InnerTrack, TrackLayout
from paddy.planning.turns import CTurn, turn_legs
from paddy.route import SegmentKind

PENALTY_FACTOR = 1.0e4
"""Default M of eq. 4.5. A penalised turn costs at least M pi R (about 1.3e5 m for R = 4 m),
more than any feasible order of a paddy field, so one infeasible turn never pays off."""
EXACT_MAX_BLOCK = 15
"""Largest block (tracks of one parity) that `ExactOrder` solves by Held-Karp DP."""
EXACT_MAX_SEARCH_BLOCK = 40
"""Largest block `ExactOrder` takes on at all: its local search, where Held-Karp does not
reach, grows with about n^2.5 (24 tracks ~20 s, 40 ~90 s on a loaded 2-core machine; the
reference fields have at most 24), and a larger field (ten_ha: 128) is refused at once."""
_FEASIBLE_TOL_M = 1e-9
OR_OPT_LENGTHS = (1, 2, 3)
NEIGHBOURHOOD_WINDOW = 15
"""Farthest a local-search move reaches, in positions."""
BUILT_TURN_GAP = 20
"""Track-index gap up to which `c_turn_table` builds the real C turn (farther: analytic)."""
KICK_SCALE_TRACKS = 30
"""The GA kicks its elite every ceil(n / this) generations (every one on paddy fields)."""


# --- the tracks as the optimiser sees them -------------------------------------------------


@dataclass(frozen=True, eq=False)
class TrackEnds:
    """Ends of n parallel inner tracks (map frame, metres), numbered across the field: what
    the order needs of a `paddy.planning.tracks.TrackLayout`.

    `start_angle_rad` / `end_angle_rad` are phi of eq. 4.1: the acute angle (0, pi/2] between
    the track and the inner border where the track meets it at its start / end end.
    """

    start_xy: np.ndarray
    """(n, 2) start end of each track on the inner border."""
    end_xy: np.ndarray
    """(n, 2) end end of each track on the inner border."""
    start_angle_rad: np.ndarray
    """(n,) phi at the start ends, radians."""
    end_angle_rad: np.ndarray
    """(n,) phi at the end ends, radians."""

    def __post_init__(self) -> None:
        for name in ("start_xy", "end_xy", "start_angle_rad", "end_angle_rad"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        n = len(self.start_xy)
        if n < 1 or self.start_xy.shape != (n, 2) or self.end_xy.shape != (n, 2):
            raise PlanningError(
                f"track ends must be two (n, 2) arrays with n >= 1, got {self.start_xy.shape} "
                f"and {self.end_xy.shape}"
            )
        for name in ("start_angle_rad", "end_angle_rad"):
            angles = getattr(self, name)
            inside = (angles > 0.0) & (angles <= 0.5 * math.pi + 1e-9)
            if angles.shape != (n,) or not np.all(inside):
                raise PlanningError(f"{name} must be n angles in (0, pi/2], got {angles!r}")
        lengths = np.hypot(*(self.end_xy - self.start_xy).T)
        if np.any(lengths <= 0.0):
            raise PlanningError(f"track {int(np.argmin(lengths)) + 1} has zero length")
        steps = np.diff(self.lateral_m)
        if n > 1 and not (np.all(steps > 0) or np.all(steps < 0)):
            raise PlanningError(
                f"tracks must be numbered across the field, lateral offsets {self.lateral_m!r}"
            )

    @classmethod
    def parallel(
        cls,
        lateral_m: Sequence[float] | np.ndarray,
        *,
        start_along_m: Sequence[float] | np.ndarray | float = 0.0,
        end_along_m: Sequence[float] | np.ndarray | float = 50.0,
        heading_rad: float = 0.0,
        start_angle_rad: Sequence[float] | np.ndarray | float = 0.5 * math.pi,
        end_angle_rad: Sequence[float] | np.ndarray | float = 0.5 * math.pi,
    ) -> TrackEnds:
        """Tracks at `lateral_m` left of a line through the origin heading `heading_rad`,
        running from `start_along_m` to `end_along_m` along it (metres)."""
        lateral = np.asarray(lateral_m, dtype=float)
        n = len(lateral)
        u = np.array([math.cos(heading_rad), math.sin(heading_rad)])
        v = np.array([-u[1], u[0]])
        start = np.broadcast_to(np.asarray(start_along_m, dtype=float), (n,))
        end = np.broadcast_to(np.asarray(end_along_m, dtype=float), (n,))
        return cls(
            start_xy=start[:, None] * u + lateral[:, None] * v,
            end_xy=end[:, None] * u + lateral[:, None] * v,
            start_angle_rad=np.broadcast_to(np.asarray(start_angle_rad, dtype=float), (n,)).copy(),
            end_angle_rad=np.broadcast_to(np.asarray(end_angle_rad, dtype=float), (n,)).copy(),
        )

    def __len__(self) -> int:
        return len(self.start_xy)

    @property
    def direction(self) -> np.ndarray:
        """Unit vector of the forward driving direction (track 1's), map frame."""
        d = self.end_xy[0] - self.start_xy[0]
        return d / np.hypot(*d)

    @property
    def lateral_m(self) -> np.ndarray:
        """(n,) offset of each track to the left of the forward direction, metres."""
        u = self.direction
        return self.start_xy @ np.array([-u[1], u[0]])

    def along_m(self, at_end: bool) -> np.ndarray:
        """(n,) position of the start (False) or end (True) ends along the forward direction."""
        return (self.end_xy if at_end else self.start_xy) @ self.direction


def layout_of_tracks(
    tracks: Sequence[InnerTrack], *, implement_width_m: float, inner_area: Polygon | None = None
) -> TrackEnds:
    """The `TrackEnds` of `paddy.planning.tracks` inner tracks (ordered across the field).

    Their ends already include the over-covered lengths. Given the `inner_area`, the ends
    move back to where each centre line crosses the inner border and phi is recovered from
    the extension h = 0.5 w cot(phi), so eq. 4.1's term gives back exactly the tracks' own
    extension; without it the ends are taken as they are, perpendicular (phi = pi/2).
    """
    start = np.array([t.start for t in tracks], dtype=float).reshape(-1, 2)
    end = np.array([t.end for t in tracks], dtype=float).reshape(-1, 2)
    start_h, end_h = np.zeros(len(start)), np.zeros(len(start))
    if inner_area is not None and not inner_area.is_empty:
        for k, (a, b) in enumerate(zip(start, end, strict=True)):
            u = (b - a) / np.hypot(*(b - a))
            crossing = LineString([a - u, b + u]).intersection(inner_area)
            if crossing.is_empty:
                continue
            along = np.asarray(shapely.get_coordinates(crossing)) @ u
            start_h[k] = max(0.0, float(along.min() - a @ u))
            end_h[k] = max(0.0, float(b @ u - along.max()))
    u = (end - start) / np.hypot(*(end - start).T)[:, None]
    half = 0.5 * implement_width_m
    return TrackEnds(
        start_xy=start + start_h[:, None] * u,
        end_xy=end - end_h[:, None] * u,
        start_angle_rad=np.arctan2(half, start_h),
        end_angle_rad=np.arctan2(half, end_h),
    )


# --- objectives (eqs. 4.1, 4.5, 4.6) --------------------------------------------------------


class TurnLengthModel(Protocol):
    """d_turn of eq. 4.1: the C-turn length between every pair of tracks at one side."""

    def lengths(self, layout: TrackEnds, *, at_end: bool) -> np.ndarray:
        """(n, n) metres from leaving track i to entering track j at the end ends (True) or
        at the start ends (False)."""
        ...


@dataclass(frozen=True, kw_only=True)
class AnalyticCTurn:
    """C-turn length from the track geometry alone (no headland geometry needed).

    The tractor leaves track i at its extended end (0.5 w cot(phi) past the inner border,
    eq. 3.2) and enters track j at its extended end, the two ends a = |a_i - a_j| apart along
    the tracks and s apart across. The C turn of `paddy.planning.turns.CTurn` (two forward
    arcs of R joined by their common tangent, Dubins LSL/RSR) is then
    pi R + hypot(a, s - 2R) long. For s < 2R no C turn exists; the value, pi R + (2R - s) + a,
    only has to be positive for the penalty of eq. 4.5.
    """

    turn_radius_m: float = 4.0
    implement_width_m: float = 2.2

    def __post_init__(self) -> None:
        if not (self.turn_radius_m > 0.0 and self.implement_width_m > 0.0):
            raise ConfigError(
                f"turn_radius_m {self.turn_radius_m} and implement_width_m "
                f"{self.implement_width_m} must be positive"
            )

    def lengths(self, layout: TrackEnds, *, at_end: bool) -> np.ndarray:
        angles = layout.end_angle_rad if at_end else layout.start_angle_rad
        outward = 1.0 if at_end else -1.0
        extended = layout.along_m(at_end) + outward * overrun_m(angles, self.implement_width_m)
        separation = np.abs(layout.lateral_m[:, None] - layout.lateral_m[None, :])
        lengthwise = np.abs(extended[:, None] - extended[None, :])
        r = self.turn_radius_m
        beyond = separation - 2.0 * r
        joined = np.where(beyond >= 0.0, np.hypot(beyond, lengthwise), lengthwise - beyond)
        return math.pi * r + joined


@dataclass(frozen=True, eq=False)
class TabulatedTurnLengths:
    """d_turn measured elsewhere, e.g. the lengths of the C turns the turn builder drew."""

    table: np.ndarray
    """(2, n, n) metres; [0] at the start ends, [1] at the end ends."""
    blocked: np.ndarray | None = None
    """(2, n, n) True where the built turn does not fit the field (its outline leaves the
    levee); `SequenceProblem.build(blocked=...)` penalises those like eq. 4.5."""

    def lengths(self, layout: TrackEnds, *, at_end: bool) -> np.ndarray:
        n = len(layout)
        if self.table.shape != (2, n, n):
            raise PlanningError(
                f"turn length table has shape {self.table.shape}, need (2, {n}, {n})"
            )
        return self.table[int(at_end)]


def tabulate_turn_lengths(
    layout: TrackEnds,
    length_of: Callable[[int, int, bool], float | None],
    *,
    turn_radius_m: float,
    fallback: TurnLengthModel,
    max_index_gap: int | None = None,
) -> TabulatedTurnLengths:
    """Table of `length_of(i, j, at_end)` (metres) for every pair a C turn can join (lateral
    separation over 2R); pairs closer than that take the `fallback` model's value. A None
    from `length_of` marks a turn that does not fit (`blocked`, fallback length). Pairs
    more than `max_index_gap` tracks apart take the fallback without being built."""
    n = len(layout)
    table = np.stack([fallback.lengths(layout, at_end=side) for side in (False, True)])
    blocked = np.zeros((2, n, n), dtype=bool)
    feasible = ~close_pairs(layout, turn_radius_m=turn_radius_m)
    if max_index_gap is not None:
        index = np.arange(n)
        feasible &= np.abs(index[:, None] - index[None, :]) <= max_index_gap
    for side, i, j in itertools.product((0, 1), range(n), range(n)):
        if feasible[i, j]:
            budget.check()
            length = length_of(i, j, bool(side))
            if length is None:
                blocked[side, i, j] = True
            else:
                table[side, i, j] = length
    return TabulatedTurnLengths(table, blocked)


def overrun_m(angles_rad: np.ndarray, implement_width_m: float) -> np.ndarray:
    """Over-covered length h = 0.5 w cot(phi) past the inner border (eq. 3.2, cot reading)."""
    return 0.5 * implement_width_m / np.tan(angles_rad)


def close_pairs(layout: TrackEnds, *, turn_radius_m: float) -> np.ndarray:
    """(n, n) True where a C turn cannot join tracks i and j: lateral separation <= 2R
    (eq. 4.5, w |i - j| <= 2R with the actual spacing). The diagonal is True."""
    lateral = layout.lateral_m
    return np.abs(lateral[:, None] - lateral[None, :]) <= 2.0 * turn_radius_m + _FEASIBLE_TOL_M


@dataclass(frozen=True, kw_only=True)
class TurnDistance:
    """Eq. 4.1: d_turning(i, j) = 0.5 w [cot(phi_exit) + cot(phi_re-enter)] + d_turn."""

    implement_width_m: float
    turn_lengths: TurnLengthModel

    def tables(self, layout: TrackEnds) -> np.ndarray:
        """(2, n, n) metres; [0] turns at the start ends, [1] at the end ends."""
        out = []
        for at_end in (False, True):
            angles = layout.end_angle_rad if at_end else layout.start_angle_rad
            h = overrun_m(angles, self.implement_width_m)
            out.append(h[:, None] + h[None, :] + self.turn_lengths.lengths(layout, at_end=at_end))
        return np.stack(out)


@dataclass(frozen=True, kw_only=True)
class InfeasibilityPenalty:
    """Eq. 4.5: factor M on a turn between tracks closer than 2R, else 1."""

    turn_radius_m: float
    factor: float = PENALTY_FACTOR

    def __post_init__(self) -> None:
        if not self.factor >= 1.0:
            raise ConfigError(f"penalty factor M must be >= 1, got {self.factor!r}")

    def infeasible(self, layout: TrackEnds) -> np.ndarray:
        return close_pairs(layout, turn_radius_m=self.turn_radius_m)

    def factors(self, layout: TrackEnds) -> np.ndarray:
        """(n, n) p of eq. 4.5."""
        return np.where(self.infeasible(layout), self.factor, 1.0)


@dataclass(frozen=True, kw_only=True)
class EntranceDistance:
    """The w1 d_start + w2 d_end terms of eq. 4.6 (straight-line metres from and to `point`)."""

    point: tuple[float, float] | None
    """The entrance (map frame); None drops both terms."""
    start_weight: float = 1.0
    """w1."""
    end_weight: float = 1.0
    """w2."""

    def __post_init__(self) -> None:
        if self.start_weight < 0.0 or self.end_weight < 0.0:
            raise ConfigError(
                f"entrance weights w1 {self.start_weight}, w2 {self.end_weight} must be >= 0"
            )

    def tables(self, layout: TrackEnds) -> tuple[np.ndarray, np.ndarray]:
        """Unweighted (2, n) distances: to the entry point and from the exit point of each
        track when driven backward [0] or forward [1]."""
        n = len(layout)
        if self.point is None:
            return np.zeros((2, n)), np.zeros((2, n))
        p = np.asarray(self.point, dtype=float)
        to_start = np.hypot(*(layout.start_xy - p).T)
        to_end = np.hypot(*(layout.end_xy - p).T)
        return np.stack([to_end, to_start]), np.stack([to_start, to_end])


# --- the problem and its vectorised evaluation -----------------------------------------------


@dataclass(frozen=True)
class TrackOrder:
    """A track order with its figures (metres)."""

    tracks: tuple[int, ...]
    """Track indices (0-based; the dissertation's number is index + 1) in driving order."""
    first_forward: bool
    """The first track is driven from its start end to its end end."""
    cost: float
    """J(sigma) of eq. 4.6, penalties included."""
    turn_m: float
    """Sum of the turn distances d_turning (eq. 4.1), without penalties."""
    start_m: float
    """Entrance to the first entry point (d_start, unweighted)."""
    end_m: float
    """Last exit point to the entrance (d_end, unweighted)."""
    infeasible_transitions: int
    """Turns between tracks closer than 2R (eq. 4.5) or known not to fit."""
    info: dict[str, float | int | str] = field(default_factory=dict, compare=False)

    @property
    def forward(self) -> tuple[bool, ...]:
        """Direction of each position of the order (alternating, C turns)."""
        return tuple((p % 2 == 0) == self.first_forward for p in range(len(self.tracks)))


@dataclass(frozen=True, eq=False)
class SequenceProblem:
    """Everything an orderer needs: cost tables (eqs. 4.1, 4.5, 4.6) and the blocks."""

    turn: np.ndarray
    """(2, n, n) penalised turn cost p * d_turning; [0] start ends, [1] end ends."""
    turn_m: np.ndarray
    """(2, n, n) d_turning without penalty."""
    infeasible: np.ndarray
    """(2, n, n) bool: eq. 4.5 (closer than 2R), or a turn known not to fit (`blocked`)."""
    start_m: np.ndarray
    """(2, n) d_start by first direction (backward, forward)."""
    end_m: np.ndarray
    """(2, n) d_end by last direction."""
    start_weight: float
    end_weight: float
    blocks: tuple[tuple[int, ...], ...]
    """Sets of track indices visited one after the other (odd numbers, then even ones)."""
    lateral_m: np.ndarray
    """(n,) lateral offsets (for the fixed patterns)."""
    blocked_exits: np.ndarray
    """(2, n) bool: the inner work cannot be left from this track driven backward [0] /
    forward [1] (the connection path does not fit)."""
    exit_cost: np.ndarray
    """(2, n) w2 d_end, plus M pi R (a penalised turn) where the exit is blocked."""

    @classmethod
    def build(
        cls,
        layout: TrackEnds,
        *,
        implement_width_m: float = 2.2,
        turn_radius_m: float = 4.0,
        entrance_xy: Sequence[float] | None = None,
        start_weight: float = 1.0,
        end_weight: float = 1.0,
        odd_then_even: bool = True,
        turn_lengths: TurnLengthModel | None = None,
        blocked: np.ndarray | None = None,
        blocked_exits: np.ndarray | None = None,
        penalty_factor: float = PENALTY_FACTOR,
    ) -> SequenceProblem:
        """Tables for `layout`. `odd_then_even` gives the puddling blocks (eqs. 4.2-4.4); False
        gives one block (tillage, C pattern). `turn_lengths` defaults to `AnalyticCTurn`;
        `blocked` (2, n, n) marks turns that do not fit the field, penalised by M like the
        turns of eq. 4.5; `blocked_exits` (2, n) last tracks the route cannot leave from."""
        if not (implement_width_m > 0.0 and turn_radius_m > 0.0):
            raise ConfigError(
                f"implement_width_m {implement_width_m} and turn_radius_m {turn_radius_m} "
                "must be positive"
            )
        lengths = turn_lengths or AnalyticCTurn(
            turn_radius_m=turn_radius_m, implement_width_m=implement_width_m
        )
        distance = TurnDistance(implement_width_m=implement_width_m, turn_lengths=lengths)
        penalty = InfeasibilityPenalty(turn_radius_m=turn_radius_m, factor=penalty_factor)
        entrance = EntranceDistance(
            point=None if entrance_xy is None else (float(entrance_xy[0]), float(entrance_xy[1])),
            start_weight=start_weight,
            end_weight=end_weight,
        )
        turn_m = distance.tables(layout)
        start_m, end_m = entrance.tables(layout)
        n = len(layout)
        infeasible = np.broadcast_to(penalty.infeasible(layout), (2, n, n)).copy()
        if blocked is not None:
            if blocked.shape != (2, n, n):
                raise PlanningError(f"blocked turns have shape {blocked.shape}, need (2, {n}, {n})")
            infeasible |= blocked
        exits = np.zeros((2, n), dtype=bool) if blocked_exits is None else np.asarray(
            blocked_exits, dtype=bool)
        if exits.shape != (2, n):
            raise PlanningError(f"blocked exits have shape {exits.shape}, need (2, {n})")
        if odd_then_even and n > 1:
            blocks = (tuple(range(0, n, 2)), tuple(range(1, n, 2)))
        else:
            blocks = (tuple(range(n)),)
        return cls(
            turn=turn_m * np.where(infeasible, penalty.factor, 1.0),
            turn_m=turn_m,
            infeasible=infeasible,
            start_m=start_m,
            end_m=end_m,
            start_weight=start_weight,
            end_weight=end_weight,
            blocks=blocks,
            lateral_m=layout.lateral_m,
            blocked_exits=exits,
            exit_cost=end_weight * end_m + np.where(exits, penalty_factor * math.pi * turn_radius_m,
                                                    0.0),
        )

    @property
    def n(self) -> int:
        return self.turn.shape[1]

    @property
    def block_slices(self) -> tuple[slice, ...]:
        """Positions of each block in an order."""
        out, lo = [], 0
        for block in self.blocks:
            out.append(slice(lo, lo + len(block)))
            lo += len(block)
        return tuple(out)

    def costs(self, orders: np.ndarray, first_forward: bool) -> np.ndarray:
        """J (eq. 4.6) of each row of `orders` (P, n) for one first direction, (P,)."""
        forward = (np.arange(self.n) % 2 == 0) == first_forward
        side = forward[:-1].astype(np.intp)
        total = self.turn[side[None, :], orders[:, :-1], orders[:, 1:]].sum(axis=1)
        total = total + self.start_weight * self.start_m[int(forward[0]), orders[:, 0]]
        return total + self.exit_cost[int(forward[-1]), orders[:, -1]]

    def best_costs(self, orders: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per row the lower J over both first directions, and whether it is forward."""
        backward, forward = self.costs(orders, False), self.costs(orders, True)
        return np.minimum(backward, forward), forward < backward

    def evaluate(self, tracks: Sequence[int], *, first_forward: bool | None = None,
                 **info: float | int | str) -> TrackOrder:
        """The figures of one order; the better first direction when `first_forward` is None."""
        order = np.asarray(tracks, dtype=np.intp)
        self.check(order)
        if first_forward is None:
            _, fwd = self.best_costs(order[None])
            first_forward = bool(fwd[0])
        forward = (np.arange(self.n) % 2 == 0) == first_forward
        side = forward[:-1].astype(np.intp)
        return TrackOrder(
            tracks=tuple(int(t) for t in order),
            first_forward=first_forward,
            cost=float(self.costs(order[None], first_forward)[0]),
            turn_m=float(self.turn_m[side, order[:-1], order[1:]].sum()),
            start_m=float(self.start_m[int(forward[0]), order[0]]),
            end_m=float(self.end_m[int(forward[-1]), order[-1]]),
            infeasible_transitions=int(self.infeasible[side, order[:-1], order[1:]].sum())
            + int(self.blocked_exits[int(forward[-1]), order[-1]]),
            info=dict(info),
        )

    def check(self, order: np.ndarray) -> None:
        """Raise unless `order` visits every block's tracks, block after block."""
        for block, where in zip(self.blocks, self.block_slices, strict=True):
            if len(order) != self.n or sorted(order[where].tolist()) != list(block):
                raise PlanningError(
                    f"order {order.tolist()} does not visit the blocks {self.blocks} in turn"
                )

    def random_orders(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """(count, n) orders, each block shuffled uniformly."""
        parts = [rng.permuted(np.tile(np.asarray(b), (count, 1)), axis=1) for b in self.blocks]
        return np.concatenate(parts, axis=1)


# --- fixed patterns ---------------------------------------------------------------------------


class TrackOrderer(Protocol):
    """Anything that orders the tracks of a problem."""

    def order(self, problem: SequenceProblem) -> TrackOrder: ...


def gathering_tracks(block: Sequence[int]) -> list[int]:
    """The gathering pattern (Jeon et al. 2021, Fig. 10 b) over one block, in lateral order:
    alternately a track of the first half and its partner half the block further on,
    [t1, t(h+1), t2, t(h+2), ...] with h = ceil(m / 2)."""
    ordered = list(block)
    half = (len(ordered) + 1) // 2
    pairs = itertools.zip_longest(ordered[:half], ordered[half:])
    return [t for pair in pairs for t in pair if t is not None]


@dataclass(frozen=True)
class Gathering:
    """Baseline of chapter 4: the gathering pattern within each block."""

    def order(self, problem: SequenceProblem) -> TrackOrder:
        tracks = [t for block in problem.blocks for t in gathering_tracks(block)]
        return problem.evaluate(tracks, method="gathering")


@dataclass(frozen=True)
class OneWay:
    """Adjacent tracks one after the other within each block (the X-turn pattern)."""

    def order(self, problem: SequenceProblem) -> TrackOrder:
        tracks = [t for block in problem.blocks for t in block]
        return problem.evaluate(tracks, method="one_way")


# --- local search (2-opt, Or-opt, swap) -------------------------------------------------------


def neighbourhood(problem: SequenceProblem, *, window: int = NEIGHBOURHOOD_WINDOW) -> np.ndarray:
    """(K, n) position maps: `order[moves[k]]` is neighbour k of `order`. Moves stay inside a
    block: segment reversal (2-opt), moving a segment of 1-3 tracks, optionally reversed
    (Or-opt), and swapping two tracks, each over at most `window` positions (all of a block
    of the reference fields; it keeps large fields' neighbourhoods linear in n)."""
    n = problem.n
    identity = np.arange(n)
    moves: list[np.ndarray] = []
    for where in problem.block_slices:
        budget.check()
        lo, hi = where.start, where.stop
        for a, b in itertools.combinations(range(lo, hi), 2):
            if b - a > window:
                continue
            rev = identity.copy()
            rev[a:b + 1] = identity[a:b + 1][::-1]
            swap = identity.copy()
            swap[[a, b]] = [b, a]
            moves += [rev, swap]
        for length in OR_OPT_LENGTHS:
            for a in range(lo, hi - length + 1):
                segment = identity[a:a + length]
                rest = np.concatenate([identity[lo:a], identity[a + length:hi]])
                for c in range(len(rest) + 1):
                    if c == a - lo or abs(c - (a - lo)) > window:
                        continue
                    for piece in (segment, segment[::-1]) if length > 1 else (segment,):
                        move = identity.copy()
                        move[lo:hi] = np.concatenate([rest[:c], piece, rest[c:]])
                        moves.append(move)
    if not moves:
        return identity[None]
    return np.unique(np.array(moves), axis=0)


def local_search(
    problem: SequenceProblem, order: np.ndarray, *, moves: np.ndarray | None = None,
    max_rounds: int = 10_000,
) -> tuple[np.ndarray, float]:
    """Best-improvement descent from `order` over `neighbourhood`; returns (order, J)."""
    moves = neighbourhood(problem) if moves is None else moves
    current = np.asarray(order, dtype=np.intp)
    cost = float(problem.best_costs(current[None])[0][0])
    for _ in range(max_rounds):
        budget.check()
        candidates = current[moves]
        costs, _ = problem.best_costs(candidates)
        k = int(np.argmin(costs))
        if costs[k] >= cost - 1e-9:
            break
        current, cost = candidates[k], float(costs[k])
    return current, cost


def kick(
    order: np.ndarray, moves: np.ndarray, rng: np.random.Generator, *, strength: int
) -> np.ndarray:
    """`order` after `strength` random neighbourhood moves (the perturbation of an ILS)."""
    for k in rng.integers(len(moves), size=strength):
        order = order[moves[k]]
    return order


def greedy_orders(problem: SequenceProblem) -> np.ndarray:
    """Nearest-neighbour orders (by penalised turn cost), one per first track and direction."""
    first_block = problem.blocks[0]
    orders = []
    for first, first_forward in itertools.product(first_block, (False, True)):
        budget.check()
        tracks = [first]
        remaining = [list(b) for b in problem.blocks]
        remaining[0].remove(first)
        for block in remaining:
            while block:
                p = len(tracks) - 1
                side = int((p % 2 == 0) == first_forward)
                row = problem.turn[side, tracks[-1], block]
                tracks.append(block.pop(int(np.argmin(row))))
        orders.append(tracks)
    return np.array(orders, dtype=np.intp)


# --- genetic algorithm (section 4, Fig. 34) ---------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class GeneticOrder:
    """The dissertation's GA: elitist selection, order crossover (Davis), random uniform
    mutation, replacement; population 100, 100 generations, crossover 0.2, mutation 0.5.

    To be strong as well as faithful, the first population holds the gathering pattern and the
    greedy orders besides random ones, and the elite is polished by 2-opt / Or-opt local
    search (`polish`). Deterministic for a given `seed`.
    """

    population: int = 100
    generations: int = 100
    crossover_rate: float = 0.2
    mutation_rate: float = 0.5
    elite: int = 2
    """Best orders copied unchanged into the next generation (elitist selection)."""
    seed: int = 0
    polish: bool = True
    """Seed with gathering and greedy orders and polish the elite by local search."""
    kicks_per_generation: int = 2
    """Kicked and re-polished copies of the elite added to each generation (with `polish`)."""
    kick_strength: int = 3
    """Random neighbourhood moves in the kick of the per-generation iterated local search."""

    def __post_init__(self) -> None:
        if self.population < 2 or self.generations < 0 or not 0 < self.elite < self.population:
            raise ConfigError(
                f"GA needs population >= 2 (got {self.population}), generations >= 0 "
                f"(got {self.generations}) and 0 < elite < population (got {self.elite})"
            )
        kicks_fit = 0 <= self.kicks_per_generation <= self.population - self.elite
        if not kicks_fit or self.kick_strength < 1:
            raise ConfigError(
                f"GA kicks_per_generation {self.kicks_per_generation} must lie in "
                f"[0, population - elite] and kick_strength {self.kick_strength} be >= 1"
            )
        for name in ("crossover_rate", "mutation_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"GA {name} must lie in [0, 1], got {getattr(self, name)!r}")

    def order(self, problem: SequenceProblem) -> TrackOrder:
        rng = np.random.default_rng(self.seed)
        moves = neighbourhood(problem) if self.polish else None
        population = problem.random_orders(rng, self.population)
        if self.polish:
            seeds = np.concatenate([
                np.array([[t for b in problem.blocks for t in gathering_tracks(b)]]),
                greedy_orders(problem),
            ])
            seeds = seeds[np.argsort(problem.best_costs(seeds)[0], kind="stable")]
            seeds = seeds[: self.population // 2]
            seeds[0] = local_search(problem, seeds[0], moves=moves)[0]
            population[: len(seeds)] = seeds
        fitness = problem.best_costs(population)[0]
        kick_every = math.ceil(problem.n / KICK_SCALE_TRACKS)
        for generation in range(self.generations):
            budget.check()
            budget.progress("GA track order", generation / max(1, self.generations))
            rank = np.argsort(fitness, kind="stable")
            elite = population[rank[: self.elite]]
            children = self._offspring(problem, population, fitness, rng)
            if self.polish and generation % kick_every == 0:
                # iterated local search on the best: kick it, descend, let it compete first
                for k in range(self.kicks_per_generation):
                    kicked = kick(elite[k % len(elite)], moves, rng, strength=self.kick_strength)
                    children[k] = local_search(problem, kicked, moves=moves)[0]
                population = np.concatenate([
                    children[: self.kicks_per_generation], elite,
                    children[self.kicks_per_generation:],
                ])
            else:
                population = np.concatenate([elite, children])
            fitness = problem.best_costs(population)[0]
        best = population[int(np.argmin(fitness))]
        if self.polish:
            best = local_search(problem, best, moves=moves)[0]
        return problem.evaluate(best, method="ga", seed=self.seed)

    def _offspring(
        self, problem: SequenceProblem, population: np.ndarray, fitness: np.ndarray,
        rng: np.random.Generator,
    ) -> np.ndarray:
        count = self.population - self.elite
        size = len(population)
        # binary tournaments pick the parents
        a, b = rng.integers(size, size=(2, 2, count))
        parents = np.where(fitness[a] <= fitness[b], a, b)
        children = population[parents[0]].copy()
        mothers = population[parents[1]]
        cross = np.flatnonzero(rng.random(count) < self.crossover_rate)
        for where in problem.block_slices:
            if where.stop - where.start < 2:
                continue
            for k in cross:
                lo, hi = np.sort(rng.choice(where.stop - where.start + 1, size=2, replace=False))
                children[k, where] = order_crossover(
                    children[k, where], mothers[k, where], (int(lo), int(hi))
                )
        mutate = np.flatnonzero(rng.random(count) < self.mutation_rate)
        _swap_mutation(problem, children, mutate, rng)
        return children


def order_crossover(father: np.ndarray, mother: np.ndarray, cut: tuple[int, int]) -> np.ndarray:
    """Davis' order crossover: the father's genes in positions [lo, hi) stay in place, the
    other positions take the mother's remaining genes in her order, starting after the cut."""
    m = len(father)
    lo, hi = cut
    kept = father[lo:hi]
    rolled = np.roll(mother, -hi)
    rest = rolled[~np.isin(rolled, kept)]
    child = np.empty_like(father)
    child[lo:hi] = kept
    positions = (hi + np.arange(m - (hi - lo))) % m
    child[positions] = rest
    return child


def _swap_mutation(
    problem: SequenceProblem, orders: np.ndarray, rows: np.ndarray, rng: np.random.Generator
) -> None:
    """Random uniform mutation: swap two random positions of one random block, in place."""
    slices = [s for s in problem.block_slices if s.stop - s.start >= 2]
    if not slices or not rows.size:
        return
    which = rng.integers(len(slices), size=rows.size)
    lo = np.array([slices[k].start for k in which])
    width = np.array([slices[k].stop - slices[k].start for k in which])
    i = lo + (rng.random(rows.size) * width).astype(np.intp)
    j = lo + (rng.random(rows.size) * width).astype(np.intp)
    orders[rows, i], orders[rows, j] = orders[rows, j], orders[rows, i].copy()


# --- best-known reference ---------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class ExactOrder:
    """Best-known order: Held-Karp DP over (visited set, last track) block by block, both
    first directions, when every block has at most `max_block` tracks (exact optimum of
    eq. 4.6; 2^15 x 15 states at the default); otherwise, and not exact, a multi-start local
    search (greedy, gathering and `restarts` random starts, each followed by `kicks`
    perturbation rounds). `TrackOrder.info["method"]` says which ran. Both stop at the
    plan's time budget (`paddy.planning.budget`); a block over `max_search_block` tracks is
    refused with a `PlanningError` that names the GA instead."""

    max_block: int = EXACT_MAX_BLOCK
    max_search_block: int = EXACT_MAX_SEARCH_BLOCK
    restarts: int = 20
    kicks: int = 30
    seed: int = 0

    def fits(self, problem: SequenceProblem) -> bool:
        """Every block has at most `max_search_block` tracks."""
        return max(len(b) for b in problem.blocks) <= self.max_search_block

    def order(self, problem: SequenceProblem) -> TrackOrder:
        if not self.fits(problem):
            raise PlanningError(
                f"the exact track order takes blocks of at most {self.max_search_block} tracks "
                f"(its search would run for many minutes); this field has "
                f"{max(len(b) for b in problem.blocks)}: use the ga order"
            )
        if max(len(b) for b in problem.blocks) <= self.max_block:
            tracks, first_forward = held_karp(problem)
            return problem.evaluate(tracks, first_forward=first_forward, method="held_karp")
        return problem.evaluate(self._search(problem), method="local_search")

    def _search(self, problem: SequenceProblem) -> np.ndarray:
        rng = np.random.default_rng(self.seed)
        moves = neighbourhood(problem)
        starts = np.concatenate([
            greedy_orders(problem),
            np.array([[t for b in problem.blocks for t in gathering_tracks(b)]]),
            problem.random_orders(rng, self.restarts),
        ])
        best, best_cost = starts[0], math.inf
        for k, start in enumerate(starts):
            budget.progress("best-known track order (local search)", k / len(starts))
            current, cost = local_search(problem, start, moves=moves)
            for _ in range(self.kicks):
                candidate = kick(current, moves, rng, strength=3)
                candidate, candidate_cost = local_search(problem, candidate, moves=moves)
                if candidate_cost <= cost + 1e-9:
                    current, cost = candidate, candidate_cost
            if cost < best_cost:
                best, best_cost = current, cost
        return best


def held_karp(problem: SequenceProblem) -> tuple[list[int], bool]:
    """Exact minimiser of eq. 4.6 by dynamic programming over (set, last) per block.

    The turn side of each step is fixed by its position (C turns alternate sides), so the
    position count of the set is all the state needs. Blocks are chained through the last
    track of the previous block. Returns (tracks, first_forward).
    """
    best: tuple[float, list[int], bool] = (math.inf, [], True)
    for first_forward in (False, True):
        cost, tracks = _held_karp_direction(problem, first_forward)
        if cost < best[0]:
            best = (cost, tracks, first_forward)
    return best[1], best[2]


def _held_karp_direction(problem: SequenceProblem, first_forward: bool) -> tuple[float, list[int]]:
    n = problem.n
    side = ((np.arange(n) % 2 == 0) == first_forward).astype(np.intp)
    arrive = problem.start_weight * problem.start_m[side[0]]  # (n,) cost to enter each track first
    tables = []  # per block: (tracks array, dp, parent, arrival argmin)
    offset = 0
    for block in problem.blocks:
        tracks = np.asarray(block, dtype=np.intp)
        if offset == 0:
            entry, entry_from = arrive[tracks], np.full(len(tracks), -1)
        else:
            prev_tracks, prev_dp = tables[-1][0], tables[-1][1][-1]
            step = problem.turn[side[offset - 1]][np.ix_(prev_tracks, tracks)]
            via = prev_dp[:, None] + step
            entry, entry_from = via.min(axis=0), via.argmin(axis=0)
        dp, parent = _held_karp_block(problem, tracks, entry, side[offset:offset + len(tracks)])
        tables.append((tracks, dp, parent, entry_from))
        offset += len(tracks)
    last_tracks, last_dp = tables[-1][0], tables[-1][1][-1]
    finish = last_dp + problem.exit_cost[side[-1], last_tracks]
    cost, last = float(finish.min()), int(finish.argmin())
    order: list[int] = []
    for tracks, dp, parent, entry_from in reversed(tables):
        mask, chain = len(dp) - 1, []
        while last >= 0:
            chain.append(int(tracks[last]))
            previous = int(parent[mask, last])
            mask &= ~(1 << last)
            last = previous
        order = chain[::-1] + order
        first = int(np.flatnonzero(tracks == chain[-1])[0])
        last = int(entry_from[first])
    return cost, order


def _held_karp_block(
    problem: SequenceProblem, tracks: np.ndarray, entry: np.ndarray, side: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """DP over subsets of one block: dp[mask, j] = least cost having visited mask, ending at
    block track j; `entry` is the cost of starting the block at each track and side[p] the
    turn side after block position p. The turn out of position p uses side[p]."""
    m = len(tracks)
    full = 1 << m
    dp = np.full((full, m), np.inf)
    parent = np.full((full, m), -1, dtype=np.int8)
    bits = 1 << np.arange(m)
    dp[bits, np.arange(m)] = entry
    masks = np.arange(full)
    popcount = np.bitwise_count(masks)
    for size in range(2, m + 1):
        budget.check()
        layer = masks[popcount == size]
        step = problem.turn[side[size - 2]][np.ix_(tracks, tracks)]  # (last l, next j)
        prev = layer[:, None] & ~bits[None, :]  # (c, j): the set before j joined
        candidates = dp[prev] + step.T[None, :, :]  # (c, j, l)
        inside = (layer[:, None] & bits[None, :]) != 0
        best_l = candidates.argmin(axis=2)
        values = np.take_along_axis(candidates, best_l[..., None], axis=2)[..., 0]
        dp[layer] = np.where(inside, values, np.inf)
        parent[layer] = np.where(inside, best_l, -1)
    return dp, parent


# --- costs from the turn builder (the route's own C turns and connection paths) -----------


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


# --- by name, for the CLI and the planners ---------------------------------------------------


ORDERERS: dict[str, Callable[..., TrackOrderer]] = {
    "ga": GeneticOrder,
    "gathering": lambda **_: Gathering(),
    "exact": ExactOrder,
    "one_way": lambda **_: OneWay(),
}
"""`--sequence` choice -> factory taking keyword `seed`."""


def orderer_named(name: str, *, seed: int = 0) -> TrackOrderer:
    """The orderer for a `--sequence` name (ga, gathering, exact, one_way)."""
    try:
        factory = ORDERERS[name]
    except KeyError:
        raise ConfigError(
            f"unknown track sequence {name!r}; choose one of {sorted(ORDERERS)}"
        ) from None
    return factory(seed=seed)


def order_tracks(
    layout: TrackEnds,
    *,
    orderer: TrackOrderer,
    implement_width_m: float,
    turn_radius_m: float,
    odd_then_even: bool,
    entrance_xy: Sequence[float] | None = None,
    start_weight: float = 1.0,
    end_weight: float = 1.0,
    turn_lengths: TurnLengthModel | None = None,
    blocked: np.ndarray | None = None,
) -> TrackOrder:
    """Order `layout`'s tracks for C turns: puddling (`odd_then_even`) or tillage (one block),
    through `solve`."""
    problem = SequenceProblem.build(
        layout, implement_width_m=implement_width_m, turn_radius_m=turn_radius_m,
        entrance_xy=entrance_xy, start_weight=start_weight, end_weight=end_weight,
        odd_then_even=odd_then_even, turn_lengths=turn_lengths, blocked=blocked,
    )
    return solve(problem, orderer)


def solve(problem: SequenceProblem, orderer: TrackOrderer) -> TrackOrder:
    """`orderer.order(problem)`; the GA falls back on the best-known search when its order
    keeps an infeasible turn, the problem is small enough for that search
    (`EXACT_MAX_SEARCH_BLOCK`) and it finds fewer."""
    result = orderer.order(problem)
    exact = ExactOrder(seed=getattr(orderer, "seed", 0))
    if result.infeasible_transitions and isinstance(orderer, GeneticOrder) and exact.fits(problem):
        fallback = exact.order(problem)
        if fallback.infeasible_transitions < result.infeasible_transitions:
            return fallback
    return result
