"""The fixed track orders: the gathering pattern (Jeon et al. 2021, Fig. 10 b) and one way
(the X-turn pattern)."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

from paddy.planning.sequence.problem import SequenceProblem, TrackOrder


def gathering_tracks(block: Sequence[int]) -> list[int]:
    """The gathering pattern (Jeon et al. 2021, Fig. 10 b) over one block, in lateral order:
    alternately a track of the first half and its partner half the block further on,
    [t1, t(h+1), t2, t(h+2), ...] with h = ceil(m / 2)."""
    ordered = list(block)
    half = (len(ordered) + 1) // 2
    pairs = itertools.zip_longest(ordered[:half], ordered[half:])
    return [t for pair in pairs for t in pair if t is not None]


def one_way_tracks(block: Sequence[int]) -> list[int]:
    """The one-way pattern (the X-turn pattern) over one block: adjacent tracks one after
    the other, in lateral order."""
    return list(block)


@dataclass(frozen=True)
class Gathering:
    """Baseline of chapter 4: the gathering pattern within each block."""

    def tracks(self, problem: SequenceProblem) -> list[int]:
        """The problem's tracks in this order, block after block."""
        return [t for block in problem.blocks for t in gathering_tracks(block)]

    def order(self, problem: SequenceProblem) -> TrackOrder:
        return problem.evaluate(self.tracks(problem), method="gathering")


@dataclass(frozen=True)
class OneWay:
    """Adjacent tracks one after the other within each block (the X-turn pattern)."""

    def order(self, problem: SequenceProblem) -> TrackOrder:
        tracks = [t for block in problem.blocks for t in one_way_tracks(block)]
        return problem.evaluate(tracks, method="one_way")
