"""The track orderers by name, for the CLI and the planners, and `solve`, which runs one
(the GA with the best-known search as its fallback)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from paddy.errors import ConfigError
from paddy.planning.sequence.costs import TurnLengthModel
from paddy.planning.sequence.ends import TrackEnds
from paddy.planning.sequence.exact import ExactOrder
from paddy.planning.sequence.genetic import GeneticOrder
from paddy.planning.sequence.patterns import Gathering, OneWay
from paddy.planning.sequence.problem import SequenceProblem, TrackOrder, TrackOrderer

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
