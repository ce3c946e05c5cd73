"""The time budget of a plan (paddy.planning.budget): a cooperative deadline and progress."""

from __future__ import annotations

import contextlib
import math
import pickle

import numpy as np
import pytest
from builders import rectangle, sequence_problem

from paddy.errors import ConfigError, PlanningError, PlanningTimeoutError
from paddy.field import reference_field
from paddy.planning import budget
from paddy.planning.budget import PlanBudget
from paddy.planning.entry_exit.grid import astar
from paddy.planning.request import PlanRequest, plan
from paddy.planning.sequence.ends import TrackEnds
from paddy.planning.sequence.exact import EXACT_MAX_SEARCH_BLOCK, ExactOrder
from paddy.planning.tillage import TillageConfig, plan_tillage


class FakeClock:
    """A clock the test moves by hand (seconds)."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


# --- the deadline ---------------------------------------------------------------------------


def test_check_does_nothing_without_an_active_budget():
    assert budget.active() is None
    budget.check()
    budget.progress("anything", 0.5)
    with budget.span("a stage", 0.0, 1.0):
        budget.check()


def test_check_raises_once_the_budget_is_spent_and_every_time_after():
    clock = FakeClock()
    # a block whose checks found the deadline passed ends as the timeout too
    with pytest.raises(PlanningTimeoutError), PlanBudget(2.5, clock=clock) as plan_budget:
        clock.now += 2.4
        budget.check()
        assert plan_budget.remaining_s == pytest.approx(0.1)
        clock.now += 0.1  # 2.5 s: the deadline itself is spent
        for _ in range(3):  # sticky: a loop that catches PlanningError stops at its next check
            with pytest.raises(PlanningTimeoutError,
                               match=r"^planning exceeded its time budget of 2\.5 s$"):
                budget.check()
    assert budget.active() is None


def test_the_timeout_is_a_planning_error_with_its_budget_and_survives_pickling():
    error = PlanningTimeoutError(30.0)
    assert isinstance(error, PlanningError)
    back = pickle.loads(pickle.dumps(error))
    assert type(back) is PlanningTimeoutError and back.budget_s == 30.0
    assert str(back) == "planning exceeded its time budget of 30 s"


def test_a_core_error_after_the_deadline_leaves_the_block_as_the_timeout():
    clock = FakeClock()
    with pytest.raises(PlanningTimeoutError, match="budget of 1 s") as caught, PlanBudget(
        1.0, clock=clock
    ):
        clock.now += 1.5
        raise PlanningError("no puddling plan with n_h <= 6: ...")  # a loop's own wrapper
    assert isinstance(caught.value.__cause__, PlanningError)
    # before the deadline an error stays what it is
    with pytest.raises(PlanningError, match="n_h") as caught, PlanBudget(1.0, clock=clock):
        raise PlanningError("no puddling plan with n_h <= 6")
    assert type(caught.value) is PlanningError


def test_an_inner_budget_stops_at_the_outer_deadline_when_that_comes_first():
    clock = FakeClock()
    with pytest.raises(PlanningTimeoutError, match="budget of 5 s"), \
            PlanBudget(5.0, clock=clock):
        clock.now += 4.0
        with PlanBudget(10.0, clock=clock) as inner:
            assert inner.remaining_s == pytest.approx(1.0)
            clock.now += 1.0
            with pytest.raises(PlanningTimeoutError, match="budget of 5 s"):
                budget.check()


def test_no_budget_only_reports_progress():
    clock = FakeClock()
    with PlanBudget(None, clock=clock) as unlimited:
        clock.now += 1e6
        budget.check()
        assert unlimited.remaining_s == math.inf


@pytest.mark.parametrize("seconds", [0.0, -1.0, math.nan, math.inf, True, "30"])
def test_a_budget_that_is_not_a_positive_finite_number_is_refused_with_its_value(seconds):
    with pytest.raises(ConfigError, match=f"got {seconds!r}"):
        PlanBudget(seconds)


# --- progress ---------------------------------------------------------------------------------


def test_progress_in_nested_spans_maps_onto_one_fraction_that_never_goes_back():
    reports: list[tuple[str, float]] = []
    with PlanBudget(None, on_progress=lambda *report: reports.append(report),
                    progress_interval_s=0.0):
        with budget.span("tillage", 0.0, 0.8):
            budget.progress("corner turns", 0.5)  # 0.5 of 0..0.8
            with budget.span("order", 0.5, 1.0):  # 0.4..0.8
                budget.progress("GA", 0.5)  # 0.4 + 0.5 * 0.4
            budget.progress("retry", 0.0)  # a second try of the stage: does not go back
        budget.progress("done", 1.0)
    assert reports == [
        ("tillage", 0.0),
        ("tillage: corner turns", pytest.approx(0.4)),
        ("tillage: order", pytest.approx(0.4)),
        ("tillage: order: GA", pytest.approx(0.6)),
        ("tillage: retry", pytest.approx(0.6)),
        ("done", 1.0),
    ]


def test_progress_of_one_stage_is_reported_at_most_once_per_interval():
    clock = FakeClock()
    reports: list[tuple[str, float]] = []
    with PlanBudget(None, on_progress=lambda *report: reports.append(report), clock=clock,
                    progress_interval_s=0.1):
        for k in range(10):  # 10 reports within 0.09 s: the first only
            budget.progress("GA", k / 10)
            clock.now += 0.01
        clock.now += 0.01
        budget.progress("GA", 0.95)  # 0.1 s after the first
        budget.progress("next stage", 0.95)  # a new stage reports at once
    assert [stage for stage, _ in reports] == ["GA", "GA", "next stage"]
    assert reports[1][1] == pytest.approx(0.95)


# --- the planners stop at the budget ----------------------------------------------------------


def test_astar_stops_at_the_budget():
    clock = FakeClock()
    walled = np.zeros((300, 300), dtype=bool)
    walled[:, 150] = True  # the goal is out of reach: A* floods the 45000 cells on its side
    assert astar(walled, (0, 0), (299, 299)) is None
    with pytest.raises(PlanningTimeoutError), PlanBudget(1.0, clock=clock):
        clock.now += 1.0
        with pytest.raises(PlanningTimeoutError):
            astar(walled, (0, 0), (299, 299))


class ExpiringClock(FakeClock):
    """A clock that jumps past any budget at its `reads`-th reading and counts the readings
    after that."""

    def __init__(self, reads: int) -> None:
        super().__init__()
        self.reads, self.late_reads = reads, 0

    def __call__(self) -> float:
        self.reads -= 1
        if self.reads < 0:
            self.late_reads += 1
            return self.now + 1e9
        return self.now


def test_the_best_known_order_search_stops_at_its_first_check_past_the_budget():
    # 24 tracks in one block: past Held-Karp, the local search runs ~20 s here
    layout = TrackEnds.parallel(np.arange(24) * 2.1, end_along_m=60.0)
    problem = sequence_problem(layout, odd_then_even=False, entrance_xy=(0.0, 0.0))
    clock = ExpiringClock(reads=50)
    with pytest.raises(PlanningTimeoutError, match=r"budget of 0\.3 s"), \
            PlanBudget(0.3, clock=clock):
        ExactOrder().order(problem)
    assert clock.late_reads == 1  # the check that found the deadline passed


def test_the_exact_order_refuses_a_block_its_search_cannot_finish():
    layout = TrackEnds.parallel(np.arange(EXACT_MAX_SEARCH_BLOCK + 1) * 2.1)
    problem = sequence_problem(layout, odd_then_even=False)
    with pytest.raises(PlanningError, match=f"at most {EXACT_MAX_SEARCH_BLOCK} tracks.*ga"):
        ExactOrder().order(problem)


@pytest.mark.parametrize("reads", [1, 20, 200])
def test_a_puddling_plan_stops_at_its_first_check_past_the_budget(reads):
    clock = ExpiringClock(reads)
    with pytest.raises(PlanningTimeoutError, match=r"budget of 0\.2 s"), \
            PlanBudget(0.2, clock=clock):
        plan(reference_field("field_test"), PlanRequest(operation="puddling"))
    assert clock.late_reads == 1


def test_a_generous_budget_plans_the_same_route_and_reports_progress_to_the_end():
    field, request = reference_field("field_test"), PlanRequest(operation="puddling")
    reports: list[tuple[str, float]] = []
    with PlanBudget(600.0, on_progress=lambda *report: reports.append(report)):
        budgeted = plan(field, request)
    assert budgeted.xy == pytest.approx(plan(field, request).xy, abs=0.0)
    stages = [stage for stage, _ in reports]
    assert stages[0] == "puddling" and stages[-1] == "planned"
    assert any("GA track order" in stage for stage in stages)
    fractions = [fraction for _, fraction in reports]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0


def test_a_block_that_caught_its_timeout_and_ended_normally_still_ends_as_the_timeout():
    clock = FakeClock()
    with pytest.raises(PlanningTimeoutError, match="budget of 1 s"), \
            PlanBudget(1.0, clock=clock):
        clock.now += 1.0
        # a search that keeps its best candidate so far when one candidate fails
        with contextlib.suppress(PlanningError):
            budget.check()


@pytest.mark.parametrize("reads", [1, 30, 60, 90, 115])
def test_a_tillage_angle_search_cut_short_by_its_budget_is_no_plan(reads):
    config = TillageConfig(search_driving_angle=True)
    clock = ExpiringClock(reads)
    with pytest.raises(PlanningTimeoutError, match=r"budget of 0\.2 s"), \
            PlanBudget(0.2, clock=clock):
        plan_tillage(rectangle(60.0, 40.0), config)
