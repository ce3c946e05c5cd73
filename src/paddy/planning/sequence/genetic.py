"""The dissertation's genetic algorithm for the track order (section 4, Fig. 34): order
crossover (Davis), swap mutation, elitist replacement, polished by local search."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paddy.errors import ConfigError
from paddy.planning import budget
from paddy.planning.sequence.local_search import greedy_orders, kick, local_search, neighbourhood
from paddy.planning.sequence.patterns import Gathering
from paddy.planning.sequence.problem import SequenceProblem, TrackOrder

KICK_SCALE_TRACKS = 30
"""The GA kicks its elite every ceil(n / this) generations (every one on paddy fields)."""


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
                np.array([Gathering().tracks(problem)]),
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
