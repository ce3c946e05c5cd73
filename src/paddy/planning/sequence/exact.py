"""The best-known track order: Held-Karp dynamic programming over each block (the exact
optimum of eq. 4.6) or, for larger blocks, a multi-start iterated local search."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paddy.errors import PlanningError
from paddy.planning import budget
from paddy.planning.sequence.local_search import greedy_orders, kick, local_search, neighbourhood
from paddy.planning.sequence.patterns import Gathering
from paddy.planning.sequence.problem import SequenceProblem, TrackOrder

EXACT_MAX_BLOCK = 15
"""Largest block (tracks of one parity) that `ExactOrder` solves by Held-Karp DP."""
EXACT_MAX_SEARCH_BLOCK = 40
"""Largest block `ExactOrder` takes on at all: its local search, where Held-Karp does not
reach, grows with about n^2.5 (24 tracks ~20 s, 40 ~90 s on a loaded 2-core machine; the
reference fields have at most 24), and a larger field (ten_ha: 128) is refused at once."""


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
            np.array([Gathering().tracks(problem)]),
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
