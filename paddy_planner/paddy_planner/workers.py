"""Plans off the executor thread: each one in a worker process that can be killed.

The planner node hands each request to `PlanWorkers.run`, which plans it in a process of its
own and waits, polling, until the plan is done, fails, runs past its time budget, or the
caller's `stop()` says to give up (goal cancelled, node shutting down); in the last two
cases the worker is killed, so a plan that never returns costs nothing once it is given up.
The wait blocks only the calling thread: the node runs these calls on a multi-threaded
executor in a reentrant callback group, at most `max_jobs` at a time.

Processes come from the 'forkserver' context: its server starts as a fresh interpreter
(never a fork of the rclpy process, whose DDS threads a fork would not carry over), imports
the core once (`PRELOAD`), then forks a worker per plan in milliseconds. A worker sends
`Progress` reports (from `paddy.planning.budget`) and then one `Done` or `Failed` through a
pipe; it plans under the same `PlanBudget`, so the core stops itself with its clear message
where its loops check the budget, and the node kills it `KILL_GRACE_S` later where they do
not. A worker also exits when the node's end of its lifeline pipe closes (the node died).

Nothing here imports rclpy: the tests drive it without ROS.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import multiprocessing.connection
import multiprocessing.forkserver
import os
import signal
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from paddy.errors import PaddyError, PlanningError, PlanningTimeoutError
from paddy.field import Field
from paddy.machine import Machine
from paddy.planning.budget import PlanBudget
from paddy.planning.entry_exit.config import EntryExitConfig, Pose2D
from paddy.planning.entry_exit.planner import plan_path
from paddy.planning.request import PlanRequest, plan
from paddy.route import Route, SegmentKind

PRELOAD = ["paddy_planner.workers"]
"""Modules the fork server imports once (this one imports the planners)."""
POLL_S = 0.05
"""Longest a waiting caller goes without looking at `stop()` and the deadline."""
KILL_GRACE_S = 0.2
"""After the budget, the worker gets this long to stop itself before it is killed."""
HEARTBEAT_S = 0.5
"""`on_progress` hears at least this often while a plan runs (the last report again)."""


# --- what a worker sends back -----------------------------------------------------------------


@dataclass(frozen=True)
class Progress:
    stage: str
    """Where the plan is, e.g. 'tillage: GA track order'."""
    fraction: float
    """0..1 of the whole plan."""


@dataclass(frozen=True)
class Done:
    value: Any
    """What the job returned (a `paddy.route.Route` for the planners here)."""
    seconds: float = 0.0
    """Wall time from starting the worker to the answer."""


@dataclass(frozen=True)
class Failed:
    reason: str
    """timeout | refused (a field or option the core refuses) | no_plan (no route passes
    the diagnostics) | internal (a bug) | busy | cancelled | shutdown."""
    message: str
    """One line for the user."""
    detail: str = ""
    """The traceback of an internal error, for the log only."""
    seconds: float = 0.0


Outcome = Done | Failed


# --- the jobs (run in the worker) ----------------------------------------------------------


def plan_coverage(field: Field, request: PlanRequest, machine: Machine | None = None) -> Route:
    """`paddy.planning.request.plan`: the coverage route, with entry and exit when asked, on
    `machine` (None: the default machine)."""
    return plan(field, request, machine=machine)


def plan_entry_exit(
    field: Field, start: Pose2D, goal: Pose2D, config: EntryExitConfig, kind: SegmentKind
) -> Route:
    """`paddy.planning.entry_exit.planner.plan_path` between two poses; leaving a work line may need
    a short reverse first, as the exit path does."""
    return plan_path(field, start, goal, config, kind=kind,
                     reverse_at_start=kind is SegmentKind.EXIT).route


def idle() -> None:
    """A job that does nothing (warms the fork server up)."""


def _work(
    results: multiprocessing.connection.Connection,
    lifeline: multiprocessing.connection.Connection,
    job: Callable[..., Any], args: tuple, budget_s: float | None,
) -> None:
    """The worker process: run `job(*args)` under the budget and send what came of it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the node, which kills us
    threading.Thread(target=_exit_with_the_node, args=(lifeline,), daemon=True).start()

    def report(stage: str, fraction: float) -> None:
        results.send(Progress(stage, fraction))

    try:
        with PlanBudget(budget_s, on_progress=report):
            outcome: Outcome = Done(job(*args))
    except PlanningTimeoutError as exc:
        outcome = Failed("timeout", str(exc))
    except PlanningError as exc:
        outcome = Failed("no_plan", str(exc))
    except PaddyError as exc:
        outcome = Failed("refused", str(exc))
    except Exception as exc:  # a planner bug: the node logs it and answers in one line
        outcome = Failed("internal", f"internal planner error: {exc!r}", traceback.format_exc())
    try:
        results.send(outcome)
    except Exception as exc:  # e.g. a value that does not pickle
        results.send(Failed("internal", f"internal planner error: {exc!r}",
                            traceback.format_exc()))
    results.close()


def _exit_with_the_node(lifeline: multiprocessing.connection.Connection) -> None:
    with contextlib.suppress(EOFError, OSError):
        lifeline.recv()  # the node never sends: this returns when its end closes
    os._exit(1)


# --- the node's side ---------------------------------------------------------------------------


class PlanJob:
    """One worker process and the pipes to it."""

    def __init__(
        self, context: Any, job: Callable[..., Any], args: tuple, budget_s: float | None
    ) -> None:
        self.budget_s = budget_s
        self._results, results_end = context.Pipe(duplex=False)
        lifeline_end, self._lifeline = context.Pipe(duplex=False)
        self._process = context.Process(
            target=_work, args=(results_end, lifeline_end, job, args, budget_s),
            name=f"paddy-plan-{job.__name__}", daemon=True,
        )
        self.started = time.monotonic()
        self._process.start()
        results_end.close()
        lifeline_end.close()

    @property
    def pid(self) -> int | None:
        return self._process.pid

    def next_event(self, timeout_s: float) -> Progress | Outcome | None:
        """The worker's next report, or None when it sent none within `timeout_s`."""
        try:
            if not self._results.poll(timeout_s):
                return None
            return self._results.recv()
        except (EOFError, OSError):
            self._process.join(1.0)
            return Failed("internal", "internal planner error: the plan's worker process "
                          f"exited with code {self._process.exitcode} before answering")

    def kill(self) -> None:
        """End the worker if it still runs (SIGKILL); safe to call twice, from any thread."""
        if self._process.exitcode is None:
            with contextlib.suppress(OSError, ValueError):
                self._process.kill()
            self._process.join(1.0)

    def close(self) -> None:
        """`kill`, then close the pipes (by the thread that reads them)."""
        self.kill()
        for end in (self._results, self._lifeline):
            end.close()


class PlanWorkers:
    """Starts plans in worker processes, at most `max_jobs` at once, and waits for them."""

    def __init__(self, *, max_jobs: int) -> None:
        self.max_jobs = max_jobs
        self._context = multiprocessing.get_context("forkserver")
        self._context.set_forkserver_preload(PRELOAD)
        self._jobs: set[PlanJob] = set()
        self._starting = 0
        self._lock = threading.Lock()
        self._closed = False

    def warm_up(self) -> threading.Thread:
        """Start the fork server and let it import the planners, in the background (the
        first plan would wait for that otherwise)."""

        def idle_job() -> None:
            job = PlanJob(self._context, idle, (), None)
            try:
                job.next_event(10.0)
            finally:
                job.close()

        thread = threading.Thread(target=idle_job, name="paddy-plan-warm-up", daemon=True)
        thread.start()
        return thread

    @property
    def running(self) -> int:
        """Plans running or starting."""
        with self._lock:
            return len(self._jobs) + self._starting

    def run(
        self, job: Callable[..., Any], *args: Any, budget_s: float | None,
        stop: Callable[[], bool] = lambda: False,
        on_progress: Callable[[Progress, float], None] | None = None,
    ) -> Outcome:
        """`job(*args)` in a worker, under `budget_s` (None: none). Blocks the calling
        thread only, polling `stop()` every `POLL_S`; `on_progress(report, elapsed_s)` hears
        the worker's reports (and the last one again every `HEARTBEAT_S`)."""
        began = time.monotonic()
        with self._lock:
            if self._closed:
                return Failed("shutdown", "the planner is shutting down")
            running = len(self._jobs) + self._starting
            if running >= self.max_jobs:
                return Failed("busy", f"the planner is busy: {running} plans running "
                              f"(max_parallel_plans {self.max_jobs}); try again shortly")
            self._starting += 1
        started = None
        try:
            try:
                started = PlanJob(self._context, job, args, budget_s)
            except (OSError, ValueError, RuntimeError) as exc:
                return Failed("internal", "internal planner error: cannot start a worker "
                              f"process: {exc!r}", traceback.format_exc())
            finally:
                with self._lock:
                    self._starting -= 1
                    if started is not None:
                        self._jobs.add(started)
            outcome = self._wait(started, stop, on_progress)
        finally:
            if started is not None:
                started.close()
                with self._lock:
                    self._jobs.discard(started)
        return _timed(outcome, time.monotonic() - began)

    def _wait(
        self, job: PlanJob, stop: Callable[[], bool],
        on_progress: Callable[[Progress, float], None] | None,
    ) -> Outcome:
        kill_at = math.inf if job.budget_s is None else job.started + job.budget_s + KILL_GRACE_S
        last = Progress("starting", 0.0)
        heard = job.started
        while True:
            if self._closed:
                return Failed("shutdown", "the planner is shutting down")
            if stop():
                return Failed("cancelled", "the plan was cancelled")
            now = time.monotonic()
            if now >= kill_at:
                return Failed("timeout", str(PlanningTimeoutError(job.budget_s or 0.0)))
            event = job.next_event(min(POLL_S, kill_at - now))
            now = time.monotonic()
            if self._closed:  # killed by `close`, not failed
                return Failed("shutdown", "the planner is shutting down")
            if isinstance(event, Progress):
                last = event
            elif event is not None:
                return event
            if on_progress is not None and (event is not None or now - heard >= HEARTBEAT_S):
                heard = now
                on_progress(last, now - job.started)

    def close(self) -> None:
        """Kill every running worker; later `run` calls answer 'shutting down'."""
        with self._lock:
            self._closed = True
            jobs = list(self._jobs)
        for job in jobs:
            job.kill()


def _timed(outcome: Outcome, seconds: float) -> Outcome:
    if isinstance(outcome, Done):
        return Done(outcome.value, seconds)
    return Failed(outcome.reason, outcome.message, outcome.detail, seconds)
