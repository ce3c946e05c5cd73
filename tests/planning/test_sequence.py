"""Track order for C turns (paddy.planning.sequence, dissertation eqs. 4.1-4.7)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from builders import sequence_problem

from paddy.errors import ConfigError, PlanningError
from paddy.machine import ROTARY, default_machine
from paddy.planning.sequence.built_turns import inner_track_problem
from paddy.planning.sequence.costs import PENALTY_FACTOR, AnalyticCTurn, tabulate_turn_lengths
from paddy.planning.sequence.ends import TrackEnds
from paddy.planning.sequence.exact import ExactOrder, held_karp
from paddy.planning.sequence.genetic import GeneticOrder, order_crossover
from paddy.planning.sequence.orderers import order_tracks, orderer_named, solve
from paddy.planning.sequence.patterns import Gathering, OneWay, gathering_tracks
from paddy.planning.sequence.problem import SequenceProblem

R = default_machine().tractor.min_turn_radius_m
W = default_machine().implement(ROTARY).width_m
SPACING = 2.1  # w - w_o-init


def layout_of(n: int, *, start_skew: float = 0.0, end_skew: float = 0.0, jitter: float = 0.0,
              seed: int = 0) -> TrackEnds:
    """n tracks 2.1 m apart, 60 m long; the ends shifted linearly by the skews (an oblique
    border) plus random jitter (an irregular one)."""
    rng = np.random.default_rng(seed)
    start = np.linspace(0.0, start_skew, n) + rng.uniform(-jitter, jitter, n)
    end = 60.0 + np.linspace(0.0, end_skew, n) + rng.uniform(-jitter, jitter, n)
    width = SPACING * n
    return TrackEnds.parallel(
        SPACING * np.arange(n), start_along_m=start, end_along_m=end,
        start_angle_rad=math.atan2(width, abs(start_skew)) if start_skew else 0.5 * math.pi,
        end_angle_rad=math.atan2(width, abs(end_skew)) if end_skew else 0.5 * math.pi,
    )


def brute_force(problem: SequenceProblem) -> float:
    """Least J over every order (each block permuted) and both first directions."""
    orders = [
        list(itertools.chain.from_iterable(parts))
        for parts in itertools.product(*(itertools.permutations(b) for b in problem.blocks))
    ]
    return float(problem.best_costs(np.array(orders))[0].min())


# --- objectives ---------------------------------------------------------------------------


def test_turn_distance_adds_the_cot_overrun_at_both_ends_of_an_oblique_border():
    layout = TrackEnds.parallel([0.0, 8.8], end_along_m=50.0,
                                  start_angle_rad=math.pi / 4, end_angle_rad=math.pi / 2)
    problem = SequenceProblem.build(layout, implement_width_m=W, turn_radius_m=R,
                                    odd_then_even=False)
    # end ends perpendicular: no overrun; C turn pi R + (s - 2R) = 4 pi + 0.8
    assert problem.turn_m[1, 0, 1] == pytest.approx(4.0 * math.pi + 0.8)
    # start ends at 45 deg: overrun 0.5 w cot(45 deg) = 1.1 m on each track, ends level
    assert problem.turn_m[0, 0, 1] == pytest.approx(2 * 1.1 + 4.0 * math.pi + 0.8)


def test_analytic_c_turn_joins_staggered_ends_along_the_dubins_tangent():
    layout = TrackEnds.parallel([0.0, 11.0], end_along_m=[50.0, 54.0])
    lengths = AnalyticCTurn(turn_radius_m=R, implement_width_m=W).lengths(layout, at_end=True)
    # pi R + hypot(dx, s - 2R) = 4 pi + hypot(4, 3)
    assert lengths[0, 1] == pytest.approx(4.0 * math.pi + 5.0)
    assert lengths[1, 0] == pytest.approx(lengths[0, 1])


@pytest.mark.parametrize(
    ("gap", "infeasible"),
    [
        # w |i - j| <= 2R: 2.2 * 3 = 6.6 <= 8 is infeasible, 2.2 * 4 = 8.8 > 8 is not
        (1, True), (2, True), (3, True), (4, False), (7, False),
    ],
)
def test_penalty_applies_when_w_times_index_gap_is_at_most_2r(gap, infeasible):
    layout = TrackEnds.parallel(W * np.arange(8))
    problem = SequenceProblem.build(layout, implement_width_m=W, turn_radius_m=R,
                                    odd_then_even=False)
    assert bool(problem.infeasible[1, 0, gap]) is infeasible
    factor = PENALTY_FACTOR if infeasible else 1.0
    assert problem.turn[1, 0, gap] == pytest.approx(factor * problem.turn_m[1, 0, gap])


def test_penalty_counts_a_separation_of_exactly_2r_as_infeasible():
    layout = TrackEnds.parallel([0.0, 8.0, 16.0])
    problem = sequence_problem(layout, turn_radius_m=R, odd_then_even=False)
    assert problem.infeasible[:, 0, 1].all() and not problem.infeasible[:, 0, 2].any()


def test_entrance_distances_follow_the_first_and_last_direction():
    layout = TrackEnds.parallel([0.0, 10.0], end_along_m=40.0)
    problem = sequence_problem(layout, entrance_xy=(0.0, -5.0), start_weight=2.0,
                                    end_weight=0.5, odd_then_even=False)
    forward = problem.evaluate([0, 1], first_forward=True)
    # forward: enter track 1 at (0, 0), 5 m; leave track 2 backward at (0, 10), 15 m
    assert (forward.start_m, forward.end_m) == pytest.approx((5.0, 15.0))
    assert forward.cost == pytest.approx(forward.turn_m + 2.0 * 5.0 + 0.5 * 15.0)
    backward = problem.evaluate([0, 1], first_forward=False)
    expected = (math.hypot(40, 5), math.hypot(40, 15))
    assert (backward.start_m, backward.end_m) == pytest.approx(expected)
    assert problem.evaluate([0, 1]).first_forward is True


def test_blocked_turns_are_penalised_and_avoided_like_close_ones():
    layout = layout_of(11)
    blocked = np.zeros((2, 11, 11), dtype=bool)
    blocked[1, 0, 4] = blocked[1, 4, 0] = True  # the 1 <-> 5 turn at the end ends leaves the levee
    problem = sequence_problem(layout, blocked=blocked)
    assert problem.turn[1, 0, 4] == pytest.approx(PENALTY_FACTOR * problem.turn_m[1, 0, 4])
    assert problem.turn[0, 0, 4] == pytest.approx(problem.turn_m[0, 0, 4])
    order = ExactOrder().order(problem)
    assert order.infeasible_transitions == 0
    forced = problem.evaluate([0, 4, 8, 2, 6, 10, 1, 5, 9, 3, 7], first_forward=True)
    assert forced.infeasible_transitions == 1


def test_tabulated_lengths_take_the_builder_only_where_a_c_turn_fits():
    layout = TrackEnds.parallel(SPACING * np.arange(6))
    calls = []

    def built(i: int, j: int, at_end: bool) -> float:
        calls.append((i, j, at_end))
        return 100.0

    fallback = AnalyticCTurn(turn_radius_m=R, implement_width_m=W)
    table = tabulate_turn_lengths(layout, built, turn_radius_m=R, fallback=fallback)
    assert table.lengths(layout, at_end=True)[0, 4] == 100.0
    assert table.lengths(layout, at_end=False)[0, 1] == pytest.approx(
        fallback.lengths(layout, at_end=False)[0, 1]
    )
    # only |i - j| >= 4 (8.4 m > 8 m): pairs (0,4) (0,5) (1,5) both ways, both sides
    assert len(calls) == 12


# --- fixed patterns -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("block", "expected"),
    [
        ([0, 2, 4, 6, 8], [0, 6, 2, 8, 4]),  # h = ceil(5 / 2) = 3
        ([1, 3, 5, 7], [1, 5, 3, 7]),  # h = 2
        (list(range(6)), [0, 3, 1, 4, 2, 5]),  # tillage, one block
        (list(range(7)), [0, 4, 1, 5, 2, 6, 3]),  # h = 4
        ([4], [4]),
    ],
)
def test_gathering_pairs_each_track_with_the_one_half_a_block_further(block, expected):
    assert gathering_tracks(block) == expected


def test_gathering_order_visits_odd_numbered_tracks_first():
    problem = sequence_problem(layout_of(10))
    order = Gathering().order(problem)
    assert [t + 1 for t in order.tracks] == [1, 7, 3, 9, 5, 2, 8, 4, 10, 6]


def test_one_way_order_is_adjacent_and_infeasible_for_c_turns():
    order = OneWay().order(sequence_problem(layout_of(9)))
    assert [t + 1 for t in order.tracks] == [1, 3, 5, 7, 9, 2, 4, 6, 8]
    # odd tracks 4.2 m apart and 9 -> 2 at 14.7 m: seven of eight turns too tight
    assert order.infeasible_transitions == 7


# --- exact and GA ----------------------------------------------------------------------------

SMALL_CASES = [
    # (n, odd_then_even, layout options)
    (6, True, {}),
    (7, True, {"start_skew": 6.0, "end_skew": -9.0}),
    (8, True, {"jitter": 4.0, "seed": 3}),
    (9, True, {"end_skew": 12.0, "jitter": 2.0, "seed": 5}),
    (6, False, {"jitter": 3.0, "seed": 1}),
    (7, False, {"start_skew": -5.0}),
]


@pytest.mark.parametrize(("n", "odd_then_even", "options"), SMALL_CASES)
def test_held_karp_equals_brute_force(n, odd_then_even, options):
    problem = sequence_problem(layout_of(n, **options), entrance_xy=(-3.0, -2.0),
                                    start_weight=1.0, end_weight=0.7, odd_then_even=odd_then_even)
    tracks, first_forward = held_karp(problem)
    problem.check(np.array(tracks))
    found = problem.costs(np.array([tracks]), first_forward)[0]
    assert found == pytest.approx(brute_force(problem))


REFERENCE_CASES = {
    # like the reference fields: rectangle, trapezoid (oblique ends), pentagon (irregular)
    "rectangle": layout_of(17),
    "trapezoid": layout_of(19, start_skew=14.0, end_skew=-22.0),
    "pentagon": layout_of(23, start_skew=-10.0, end_skew=25.0, jitter=3.0, seed=7),
}


@pytest.fixture(scope="module", params=sorted(REFERENCE_CASES))
def reference_problem(request):
    return sequence_problem(REFERENCE_CASES[request.param], entrance_xy=(0.0, -4.0))


def test_ga_is_within_one_percent_of_exact_on_the_reference_cases(reference_problem):
    exact = ExactOrder().order(reference_problem)
    ga = GeneticOrder(seed=1).order(reference_problem)
    assert ga.cost <= 1.01 * exact.cost
    assert ga.infeasible_transitions == exact.infeasible_transitions == 0
    assert ga.turn_m < Gathering().order(reference_problem).turn_m


def test_ga_beats_the_best_of_many_random_orders(reference_problem):
    random_orders = reference_problem.random_orders(np.random.default_rng(11), 2000)
    best_random = reference_problem.best_costs(random_orders)[0].min()
    plain = GeneticOrder(seed=2, polish=False).order(reference_problem)
    assert plain.cost <= best_random


def test_ga_is_deterministic_for_a_seed():
    problem = sequence_problem(REFERENCE_CASES["trapezoid"])
    first = GeneticOrder(seed=5, generations=20).order(problem)
    again = GeneticOrder(seed=5, generations=20).order(problem)
    assert (first.tracks, first.first_forward, first.cost) == (again.tracks, again.first_forward,
                                                                again.cost)


def test_local_search_reference_matches_held_karp():
    problem = sequence_problem(REFERENCE_CASES["rectangle"], entrance_xy=(0.0, -4.0))
    exact = ExactOrder().order(problem)
    searched = ExactOrder(max_block=0, restarts=2, kicks=10).order(problem)
    assert searched.info["method"] == "local_search"
    assert searched.cost == pytest.approx(exact.cost, rel=0.01)


@pytest.mark.parametrize("n", [9, 10, 13])
@pytest.mark.parametrize("name", ["ga", "exact"])
def test_optimised_orders_have_no_infeasible_transition(n, name):
    layout = layout_of(n, jitter=2.0, seed=n)
    order = order_tracks(layout, orderer=orderer_named(name, seed=3), implement_width_m=W,
                         turn_radius_m=R, odd_then_even=True)
    assert order.infeasible_transitions == 0
    lateral = layout.lateral_m[list(order.tracks)]
    assert np.all(np.abs(np.diff(lateral)) > 2 * R)


def test_ga_reports_the_least_possible_infeasible_turns_when_none_is_avoidable():
    # 8 tracks 2.1 m apart: each block of 4 needs block gaps >= 2 (2 0 3 1 or 1 3 0 2), and
    # then the odd -> even turn is at most 6.3 m wide, so one turn must be infeasible
    problem = sequence_problem(layout_of(8))
    assert ExactOrder().order(problem).infeasible_transitions == 1
    assert GeneticOrder(seed=0).order(problem).infeasible_transitions == 1


def test_order_directions_alternate_from_the_first():
    order = ExactOrder().order(sequence_problem(layout_of(7)))
    assert order.forward == tuple((p % 2 == 0) == order.first_forward for p in range(7))


@pytest.mark.parametrize(
    ("cut", "expected"),
    [
        # keep father[2:5] = 2 3 4; mother from position 5 on: 2 5 4 7 3 1 0 6 less the kept
        # genes = 5 7 1 0 6, written from position 5 on, wrapping round
        ((2, 5), [0, 6, 2, 3, 4, 5, 7, 1]),
        ((0, 8), [0, 1, 2, 3, 4, 5, 6, 7]),
        ((3, 4), [7, 1, 0, 3, 6, 2, 5, 4]),  # mother from 4 on: 6 2 5 4 7 (3) 1 0
    ],
)
def test_order_crossover_keeps_the_cut_of_one_parent_and_the_order_of_the_other(cut, expected):
    father, mother = np.arange(8), np.array([7, 3, 1, 0, 6, 2, 5, 4])
    assert order_crossover(father, mother, cut).tolist() == expected


# --- errors -----------------------------------------------------------------------------------


def test_unknown_sequence_name_is_refused_by_name():
    with pytest.raises(ConfigError, match="'tsp'"):
        orderer_named("tsp")


def test_tracks_not_numbered_across_the_field_are_refused():
    with pytest.raises(PlanningError, match="numbered across"):
        TrackEnds.parallel([0.0, 4.0, 2.0])


def test_an_order_that_mixes_the_blocks_is_refused():
    problem = sequence_problem(layout_of(4))
    with pytest.raises(PlanningError, match=r"\[1, 0, 2, 3\]"):
        problem.evaluate([1, 0, 2, 3])


def test_ga_refuses_impossible_rates():
    with pytest.raises(ConfigError, match="mutation_rate"):
        GeneticOrder(mutation_rate=1.5)


# --- on real inner tracks ----------------------------------------------------------------------


def test_tillage_orders_real_inner_tracks_in_one_block_with_the_turns_it_drives():
    from paddy.field import reference_field
    from paddy.geometry.clearance import ConvexField
    from paddy.planning.tillage import TillageConfig, connect_tracks
    from paddy.planning.tracks import inner_border_distance_m, inner_tracks
    from paddy.planning.turns import CTurn
    from paddy.route import SegmentKind

    field, config = reference_field("field_test"), TillageConfig()
    layout = inner_tracks(field, width_m=W, inner_border_m=inner_border_distance_m(4, W, 0.1, 0.05),
                          overlap_init_m=0.1, overlap_min_m=0.07)
    problem = inner_track_problem(layout, ConvexField(field.vertices), limits=config.limits(),
                                  implement_width_m=W, odd_then_even=False)
    assert problem.blocks == (tuple(range(len(layout.tracks))),)
    order = solve(problem, GeneticOrder(seed=0))
    assert order.infeasible_transitions == 0
    legs = connect_tracks(layout.tracks, order.tracks, first_forward=order.first_forward,
                          turn=CTurn(R), offset_m=config.implement.offset_m)
    built = sum(leg.length_m for leg in legs if leg.kind is SegmentKind.HEADLAND_TURN)
    # a rectangle: tracks meet the inner border square, no cot term, eq. 4.1 = the C turns
    assert order.turn_m == pytest.approx(built)


def test_the_sequence_bench_prints_the_issue_contract_with_its_targets_met():
    import argparse

    from paddy.bench import sequence as bench

    (row,) = bench.run(argparse.Namespace(seed=0, fields=["field_test"]))
    contract = {"field", "n_tracks", "gathering_turn_m", "ga_turn_m", "best_turn_m", "ga_ms",
                "ga_gap_pct", "reduction_vs_gathering_pct", "infeasible_transitions",
                "puddling_coverage_pct", "leveling_coverage_pct", "max_intensity"}
    assert contract <= set(row)
    assert row["ga_gap_pct"] <= 1.0 and row["infeasible_transitions"] == 0
    assert row["puddling_coverage_pct"] >= 98.5 and row["leveling_coverage_pct"] >= 99.5
    # the same optimiser orders the tillage planner's C pattern
    assert row["tillage_c_ga_turn_m"] < row["tillage_c_gathering_turn_m"]
    assert row["tillage_c_ga_total_s"] < row["tillage_c_gathering_total_s"]
