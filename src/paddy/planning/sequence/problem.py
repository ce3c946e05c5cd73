"""The track-order problem: cost tables (eqs. 4.1, 4.5, 4.6) over blocks of tracks, the
order an orderer returns and the protocol every orderer follows."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from paddy.errors import ConfigError, PlanningError
from paddy.planning.sequence.costs import (
    PENALTY_FACTOR,
    AnalyticCTurn,
    EntranceDistance,
    InfeasibilityPenalty,
    TurnDistance,
    TurnLengthModel,
)
from paddy.planning.sequence.ends import TrackEnds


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
        implement_width_m: float,
        turn_radius_m: float,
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


class TrackOrderer(Protocol):
    """Anything that orders the tracks of a problem."""

    def order(self, problem: SequenceProblem) -> TrackOrder: ...
