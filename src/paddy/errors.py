"""The errors Paddy raises, one small family per area.

Each message names the offending value, so that a user reading a one-line CLI error or a
service response knows what to fix.
"""

from __future__ import annotations

import math
from collections.abc import Iterable


class PaddyError(Exception):
    """Base of every error the core raises on purpose."""


class FieldError(PaddyError):
    """The field boundary or entrance is unusable.

    Example scenarios: fewer than 3 vertices, a self-intersecting boundary, degrees given
    where metres are expected, an entrance that is not on the levee.
    """


class ConfigError(PaddyError):
    """A configuration is impossible.

    Example scenarios: an implement wider than the field allows, a negative seed, an output
    folder that cannot be created or written (`paddy.outputs`).
    """


class PlanningError(PaddyError):
    """A planner could not produce a route that passes its diagnostics."""


class PlanningTimeoutError(PlanningError):
    """A plan ran past its time budget (`paddy.planning.budget.PlanBudget`).

    Example scenarios: a minimum turning radius of 1000 m that leaves the corner clean-up
    search nothing to find, the exact track order of a field with hundreds of tracks.
    """

    def __init__(self, budget_s: float) -> None:
        super().__init__(f"planning exceeded its time budget of {budget_s:g} s")
        self.budget_s = budget_s

    def __reduce__(self) -> tuple[type, tuple[float]]:
        return type(self), (self.budget_s,)  # pickles (a worker process sends it back)


class RouteError(PaddyError):
    """A route file or message is malformed, or the route cannot be driven.

    Example scenarios: a route.csv cut short (no `# end rows=N` line), a value that is not
    a number, a hitch flag other than 0 or 1, consecutive waypoints 100 m apart.
    """


class DeviceError(PaddyError):
    """A device transport or protocol failed."""


class FrameError(DeviceError):
    """A wire frame is malformed (bad length, bad sync, unknown id)."""


class ChecksumError(FrameError):
    """A wire frame failed its checksum or CRC."""


class BagError(PaddyError):
    """A bag cannot be read or written."""


def require_numbers(
    owner: object,
    what: str,
    *,
    positive: Iterable[str] = (),
    non_negative: Iterable[str] = (),
) -> None:
    """Raise ConfigError for the first named attribute of `owner` that is not a finite
    number > 0 (`positive`) or >= 0 (`non_negative`); `what` prefixes the message."""
    prefix = f"{what} " if what else ""
    for names, rule, holds in (
        (positive, "a positive number", lambda v: v > 0.0),
        (non_negative, ">= 0", lambda v: v >= 0.0),
    ):
        for name in names:
            value = getattr(owner, name)
            number = isinstance(value, int | float) and not isinstance(value, bool)
            if not (number and math.isfinite(value) and holds(value)):
                raise ConfigError(f"{prefix}{name} must be {rule}, got {value!r}")
