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
PERIOD_TOLERANCE_S = 1e-6
"""A command this much older than one period still counts as within it (the clock's
nanoseconds read as float seconds)."""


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

    def fed_within_period(self, now_s: float) -> bool:
        """Whether a command arrived within the last period of `rate_hz` (one a whole period
        ago, as commands answering /clock in lockstep do, counts): the actuators are fed and
        need not be written again; it cannot be stale (the timeout is at least a period)."""
        return self.age_s(now_s) <= 1.0 / self.config.rate_hz + PERIOD_TOLERANCE_S


class CommandLatch(Generic[Command]):
    """A driver's own watchdog (issue 12; DEVICES.md sec. 5.2): the actuator acts only on a
    fresh command. Until the first command, and from the moment one goes stale, it is in the
    safe state; a stale command latches the safe state until `enable` is called while
    commands are fresh again (no automatic restart, the ISO 18497 start-up principle)."""

    def __init__(self, config: WatchdogConfig) -> None:
        self._watchdog: CommandWatchdog[Command] = CommandWatchdog(config)
        self.latched = False
        self.reason = "no command yet"
        """Why the safe state holds ('' while acting on commands)."""

    @property
    def config(self) -> WatchdogConfig:
        return self._watchdog.config

    @config.setter
    def config(self, config: WatchdogConfig) -> None:
        self._watchdog.config = config

    def feed(self, command: Command, now_s: float) -> None:
        self._watchdog.feed(command, now_s)

    @property
    def last(self) -> Command | None:
        return self._watchdog.last

    def age_s(self, now_s: float) -> float:
        return self._watchdog.age_s(now_s)

    def fed_within_period(self, now_s: float) -> bool:
        return self._watchdog.fed_within_period(now_s)

    def active(self, now_s: float) -> Command | None:
        """The command to act on at `now_s`, or None for the safe state."""
        if self.latched:
            return None
        if self._watchdog.last is None:
            return None
        if self._watchdog.is_stale(now_s):
            self.latched = True
            self.reason = (f"no command for {self.age_s(now_s):.3f} s (timeout "
                           f"{self.config.timeout_s} s): latched until enabled")
            return None
        self.reason = ""
        return self._watchdog.last

    def latch(self, reason: str) -> None:
        """Hold the safe state for `reason` (a device fault) until `enable`."""
        self.latched, self.reason = True, reason

    def enable(self, now_s: float) -> tuple[bool, str]:
        """Clear the latch if commands are fresh; (done, what happened)."""
        if self._watchdog.last is None or self._watchdog.is_stale(now_s):
            return False, f"refused: no fresh command (last {self.age_s(now_s):.3f} s ago)"
        self.latched, self.reason = False, ""
        return True, "enabled: acting on commands"
