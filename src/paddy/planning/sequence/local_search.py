"""Local search over track orders: the 2-opt / Or-opt / swap neighbourhood, best-improvement
descent, the kick of an iterated local search and the greedy starts."""

from __future__ import annotations

import itertools

import numpy as np

from paddy.planning import budget
from paddy.planning.sequence.problem import SequenceProblem

OR_OPT_LENGTHS = (1, 2, 3)
NEIGHBOURHOOD_WINDOW = 15
"""Farthest a local-search move reaches, in positions."""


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
