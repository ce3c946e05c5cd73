"""Command watchdog: the actuator side's guard against a silent or stalled tracker.

Whatever drives the actuators (EPS steering, throttle servo, hitch) must not keep acting
on an old command. The watchdog remembers the last command and when it arrived; once that
is older than the timeout it reports the command stale, and the caller sends the safe
state instead: speed 0, steering held where it was last commanded, hitch and wings left as
they were (nothing raised or lowered unexpectedly).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Generic, TypeVar

from paddy.errors import ConfigError, require_numbers

Command = TypeVar("Command")


@dataclass(frozen=True, kw_only=True)
class WatchdogConfig:
    timeout_s: float = field(default=0.25, metadata={"range": (0.05, 5.0)})
    """A command older than this (s, by arrival time) is stale."""
    rate_hz: float = field(default=20.0, metadata={"range": (4.0, 200.0)})
    """How often the checked command is sent on to the actuators."""

    def __post_init__(self) -> None:
        require_numbers(self, "", positive=("timeout_s", "rate_hz"))
        if 1.0 / self.rate_hz > self.timeout_s:
            raise ConfigError(
                f"rate_hz {self.rate_hz} checks less often than the timeout {self.timeout_s} s"
            )


class CommandWatchdog(Generic[Command]):
    """Last command plus its arrival time; `check(now)` says whether it may still be used."""

    def __init__(self, config: WatchdogConfig) -> None:
        self.config = config
        self._last: Command | None = None
        self._arrived_s = -math.inf

    def feed(self, command: Command, now_s: float) -> None:
        """A command arrived at `now_s` (seconds on any monotonic clock)."""
        self._last, self._arrived_s = command, now_s

    @property
    def last(self) -> Command | None:
        """The last command received, fresh or not; None before the first."""
        return self._last

    def age_s(self, now_s: float) -> float:
        """Seconds since the last command arrived (inf before the first)."""
        return now_s - self._arrived_s

    def is_stale(self, now_s: float) -> bool:
        return self.age_s(now_s) > self.config.timeout_s
