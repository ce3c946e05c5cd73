"""The time budget of one plan: a cooperative deadline and a progress hook for the core.

The planners' search loops call `check()` once per candidate, generation or batch of
expansions. Without an active `PlanBudget` it does nothing; with one it costs a
context-variable read and a clock read, so the planners keep their signatures and plan the
same routes with or without a budget. Inside `with PlanBudget(seconds):` the first
`check()` after the deadline raises `PlanningTimeoutError` ("planning exceeded its time budget
of 30 s"), and so does every later one: a loop that catches `PlanningError` to try its next
candidate stops at that candidate's first check. A `PaddyError` that leaves the block after
the deadline (a loop that wrapped the timeout in its own "no plan with ..." error) leaves it
as `PlanningTimeoutError`, and so does a block that ends normally after one of its checks
raised (a search that kept its best candidate so far): a plan its budget cut short is no plan.

`progress(stage, fraction)` says where the plan is (the planner node forwards it as action
feedback); inside `span(name, start, end)` the fractions reported map onto [start, end] of
the enclosing stage, so nested stages give one overall fraction that never goes back.

    with PlanBudget(30.0, on_progress=lambda stage, fraction: print(stage, fraction)):
        route = plan(field, request)

    for k, corner in enumerate(corners):  # a search loop of the core
        budget.check()
        budget.progress("corner turns", k / len(corners))

The budget is per thread (a `contextvars.ContextVar`): a plan in a worker thread or
process sets its own.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar, Token
from types import TracebackType

from paddy.errors import ConfigError, PaddyError, PlanningTimeoutError

ProgressSink = Callable[[str, float], None]
"""Receives (stage, overall fraction 0..1) of the plan."""

PROGRESS_INTERVAL_S = 0.1
"""Least time between two progress reports of the same stage (a new stage reports at once)."""

_ACTIVE: ContextVar[PlanBudget | None] = ContextVar("paddy_plan_budget", default=None)


class PlanBudget:
    """A deadline `seconds` after entering the `with` block (None: none, progress only),
    and the sink of the plan's progress reports."""

    def __init__(
        self, seconds: float | None, *, on_progress: ProgressSink | None = None,
        progress_interval_s: float = PROGRESS_INTERVAL_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        number = isinstance(seconds, int | float) and not isinstance(seconds, bool)
        if seconds is not None and not (number and math.isfinite(seconds) and seconds > 0.0):
            raise ConfigError(
                f"a time budget must be a positive number of seconds, got {seconds!r}"
            )
        self.seconds = seconds
        self._on_progress = on_progress
        self._interval_s = progress_interval_s
        self._clock = clock
        self._started: float | None = None
        self._deadline = math.inf
        self._binding_s = seconds  # the budget whose deadline `check` enforces
        self._parent: PlanBudget | None = None
        self._token: Token[PlanBudget | None] | None = None
        self._spans: list[tuple[str, float, float]] = [("", 0.0, 1.0)]
        self._fraction = 0.0
        self._reported: tuple[str, float] | None = None  # (stage, when)
        self._timed_out = False  # a `check` in the block found the deadline passed

    # --- the deadline ----------------------------------------------------------------------

    def __enter__(self) -> PlanBudget:
        if self._token is not None:
            raise RuntimeError("this PlanBudget is already active")
        self._started = self._clock()
        self._timed_out = False
        self._deadline = math.inf if self.seconds is None else self._started + self.seconds
        self._parent = _ACTIVE.get()
        if self._parent is not None and self._parent._deadline < self._deadline:
            # a plan inside a plan: the outer budget binds when it ends first
            self._deadline, self._binding_s = self._parent._deadline, self._parent._binding_s
        self._token = _ACTIVE.set(self)
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        assert self._token is not None
        _ACTIVE.reset(self._token)
        self._token = None
        if self._timed_out and self._parent is not None:
            self._parent._timed_out = True  # cut short inside: the enclosing plan is too
        if (isinstance(error, PaddyError) and not isinstance(error, PlanningTimeoutError)
                and self.expired()):
            raise PlanningTimeoutError(self._binding_s) from error
        if error is None and self._timed_out:
            raise PlanningTimeoutError(self._binding_s)

    @property
    def elapsed_s(self) -> float:
        """Seconds since the block was entered (0 before)."""
        return 0.0 if self._started is None else self._clock() - self._started

    @property
    def remaining_s(self) -> float:
        """Seconds left before the deadline (inf without one, <= 0 once spent)."""
        return self._deadline - self._clock() if self._started is not None else (
            math.inf if self.seconds is None else self.seconds)

    def expired(self) -> bool:
        return self._clock() >= self._deadline

    def check(self) -> None:
        """Raise `PlanningTimeoutError` once the deadline has passed."""
        if self._clock() >= self._deadline:
            self._timed_out = True
            raise PlanningTimeoutError(self._binding_s)

    # --- progress --------------------------------------------------------------------------

    @property
    def fraction(self) -> float:
        """The overall fraction reported so far, 0..1 (it never decreases)."""
        return self._fraction

    def progress(self, stage: str, fraction: float) -> None:
        """Report `fraction` (clipped to 0..1) of `stage` within the current span."""
        name, lo, hi = self._spans[-1]
        share = min(1.0, max(0.0, fraction)) if math.isfinite(fraction) else 0.0
        self._fraction = max(self._fraction, lo + (hi - lo) * share)
        label = f"{name}: {stage}" if name and stage else name or stage
        sink = self._on_progress
        if sink is None:
            if self._parent is not None:
                self._parent.progress(label, self._fraction)
            return
        now = self._clock()
        if self._reported is None or self._reported[0] != label or (
                now - self._reported[1] >= self._interval_s):
            self._reported = (label, now)
            sink(label, self._fraction)

    @contextmanager
    def span(self, name: str, start: float, end: float) -> Iterator[None]:
        """Within the block, stage `name`'s fractions 0..1 report as start..end of the
        enclosing stage (0 <= start <= end <= 1)."""
        if not 0.0 <= start <= end <= 1.0:
            raise ConfigError(f"a progress span needs 0 <= start <= end <= 1, got {start}, {end}")
        outer, lo, hi = self._spans[-1]
        self._spans.append((f"{outer}: {name}" if outer else name,
                            lo + (hi - lo) * start, lo + (hi - lo) * end))
        try:
            self.progress("", 0.0)
            yield
        finally:
            self._spans.pop()


# --- for the core: the active budget, if any ---------------------------------------------------


def active() -> PlanBudget | None:
    """The budget of the plan running in this context, or None."""
    return _ACTIVE.get()


def check() -> None:
    """Raise `PlanningTimeoutError` when the active budget is spent; nothing without one."""
    current = _ACTIVE.get()
    if current is not None:
        current.check()


def progress(stage: str, fraction: float) -> None:
    """Report `fraction` 0..1 of `stage` to the active budget's sink, if any."""
    current = _ACTIVE.get()
    if current is not None:
        current.progress(stage, fraction)


@contextmanager
def span(name: str, start: float, end: float) -> Iterator[None]:
    """`PlanBudget.span` of the active budget (a plain block without one)."""
    current = _ACTIVE.get()
    if current is None:
        yield
        return
    with current.span(name, start, end):
        yield
