"""Plans in worker processes (paddy_planner.workers): answers, budgets, cancel, busy, shutdown.

No ROS here: the pool the planner node waits on, driven directly."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading
import time

import pytest
from paddy_planner.workers import Done, Failed, PlanWorkers

from paddy.field import default_field
from paddy.machine import default_machine
from paddy.planning.entry_exit.config import Pose2D
from paddy.planning.request import PlanRequest, plan
from paddy.route import SegmentKind
from paddy_planner import workers

from .graph import process_gone

SLOW = PlanRequest(sequence="exact")
"""Minutes in the exact track order of the default field's C pattern."""


@pytest.fixture(scope="module")
def pool():
    pool = PlanWorkers(max_jobs=2)
    pool.warm_up().join()
    yield pool
    pool.close()


def test_a_plan_in_a_worker_returns_the_route_the_core_plans_and_reports_progress(pool):
    reports = []
    outcome = pool.run(workers.plan_coverage, default_field(), PlanRequest(), budget_s=60.0,
                       on_progress=lambda report, elapsed: reports.append((report, elapsed)))
    assert isinstance(outcome, Done)
    local = plan(default_field(), PlanRequest())
    assert outcome.value.xy == pytest.approx(local.xy, abs=0.0)
    assert outcome.seconds > 0.0
    assert reports[-1][0].stage == "planned" and reports[-1][0].fraction == 1.0
    assert pool.running == 0


def test_a_plan_past_its_budget_is_killed_and_fails_as_a_timeout(pool):
    outcome = pool.run(workers.plan_coverage, default_field(), SLOW, budget_s=0.5)
    assert isinstance(outcome, Failed) and outcome.reason == "timeout"
    assert outcome.message == "planning exceeded its time budget of 0.5 s"
    assert pool.running == 0


def test_stop_kills_the_plan_at_once(pool):
    polls = []

    def stop() -> bool:  # asked on the third poll
        polls.append(pool.running)
        return len(polls) >= 3

    outcome = pool.run(workers.plan_coverage, default_field(), SLOW, budget_s=60.0, stop=stop)
    assert isinstance(outcome, Failed) and outcome.reason == "cancelled"
    assert len(polls) == 3 and pool.running == 0  # not polled again: the worker is gone


def test_more_plans_than_max_jobs_are_refused_as_busy_at_once():
    pool = PlanWorkers(max_jobs=1)
    try:
        slow_outcome: list = []
        slow = threading.Thread(target=lambda: slow_outcome.append(pool.run(
            workers.plan_coverage, default_field(), SLOW, budget_s=60.0)))
        slow.start()
        deadline = time.monotonic() + 10.0
        while pool.running < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        outcome = pool.run(workers.plan_coverage, default_field(), PlanRequest(), budget_s=3.0)
        assert isinstance(outcome, Failed) and outcome.reason == "busy"
        assert "max_parallel_plans 1" in outcome.message
        assert slow.is_alive() and pool.running == 1  # refused without waiting for it
    finally:
        pool.close()  # kills the slow plan, minutes long: its caller returns
        slow.join(10.0)
    assert [o.reason for o in slow_outcome] == ["shutdown"]
    later = pool.run(workers.plan_coverage, default_field(), PlanRequest(), budget_s=3.0)
    assert isinstance(later, Failed) and later.reason == "shutdown"


def test_a_refused_request_and_a_bug_each_come_back_as_one_line(pool):
    pose = Pose2D(40.0, 40.0, 0.0)
    refused = pool.run(workers.plan_entry_exit, default_field(), pose, pose,
                       PlanRequest().entry_exit_config(default_machine()), SegmentKind.INNER_TRACK,
                       budget_s=10.0)
    assert isinstance(refused, Failed) and refused.reason == "refused"
    assert "ENTRY or EXIT" in refused.message and "\n" not in refused.message
    bug = pool.run(workers.plan_coverage, default_field(), None, budget_s=10.0)
    assert isinstance(bug, Failed) and bug.reason == "internal"
    assert bug.message.startswith("internal planner error: AttributeError(")
    assert "\n" not in bug.message and "Traceback" in bug.detail


def test_a_worker_dies_with_a_node_that_is_killed(tmp_path):
    # a "node" that starts a slow plan, prints its worker's pid and dies without cleaning up
    script = tmp_path / "node.py"
    script.write_text(textwrap.dedent('''
        import os, sys, threading, time
        from paddy_planner import workers
        from paddy.field import default_field
        from paddy.planning.request import PlanRequest

        if __name__ == "__main__":
            pool = workers.PlanWorkers(max_jobs=1)
            threading.Thread(target=pool.run, daemon=True, args=(
                workers.plan_coverage, default_field(), PlanRequest(sequence="exact")),
                kwargs={"budget_s": 60.0}).start()
            deadline = time.monotonic() + 20.0
            while not pool._jobs and time.monotonic() < deadline:
                time.sleep(0.01)
            print(next(iter(pool._jobs)).pid, flush=True)
            time.sleep(0.5)
            os._exit(9)  # as SIGKILL would: no destroy_node, no close
    '''))
    output = tmp_path / "node.log"  # a file: the worker would hold a pipe open while it lives
    with output.open("w") as log:
        code = subprocess.run([sys.executable, str(script)], stdout=log,
                              stderr=subprocess.STDOUT, timeout=60).returncode
    text = output.read_text()
    assert code == 9, text
    pid = int(text.split()[0])
    deadline = time.monotonic() + 3.0
    while not process_gone(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert process_gone(pid), f"worker {pid} outlived its node"
