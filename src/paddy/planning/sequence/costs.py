"""Costs of a track order: the turn distance (eq. 4.1) and its turn-length models, the
infeasibility penalty (eq. 4.5) and the entrance terms (eq. 4.6)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from paddy.errors import ConfigError, PlanningError
from paddy.planning import budget
from paddy.planning.sequence.ends import TrackEnds

PENALTY_FACTOR = 1.0e4
"""Default M of eq. 4.5. A penalised turn costs at least M pi R (about 1.3e5 m for R = 4 m),
more than any feasible order of a paddy field, so one infeasible turn never pays off."""


_FEASIBLE_TOL_M = 1e-9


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

    turn_radius_m: float
    """R of the tractor, m."""
    implement_width_m: float
    """Working width w of the implement, m."""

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
