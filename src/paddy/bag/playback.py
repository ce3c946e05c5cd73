"""Replaying a bag with its original timing: which message is due when.

A replay started at wall time `wall_start_ns` at `rate` times real time plays the message
logged at bag time t at wall time `wall_start_ns + (t - bag_start_ns) / rate`, and the
replay's clock (the `/clock` a graph on sim time follows) reads the bag time of the wall
time now: `bag_start_ns + (wall - wall_start_ns) * rate`, held at the bag's start before the
replay begins and at its end after. Wall times are on any monotonic clock, in ns. The
player node (`paddy_bag.player_node`) publishes what `Playback.due` gives it.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

from paddy.errors import ConfigError

RawMessage = tuple[str, int, bytes]
"""(topic, log time ns, serialized CDR), as `paddy.bag.reader.Bag.raw` gives them."""


@dataclass(frozen=True, kw_only=True)
class PlayerConfig:
    bag: str = field(default="", metadata={"read_only": True})
    """The bag to replay: its folder (or its metadata.yaml)."""
    topics: tuple[str, ...] = ()
    """Topics to replay; empty: all of the bag's."""
    rate: float = field(default=1.0, metadata={"range": (0.01, 1000.0), "read_only": True})
    """Replay speed, times real time (10: ten times faster than recorded)."""
    clock: bool = field(default=False, metadata={"read_only": True})
    """Publish /clock (rosgraph_msgs/Clock) from the bag's log times, for a graph on sim
    time."""
    clock_hz: float = field(default=40.0, metadata={"range": (1.0, 1000.0), "read_only": True})
    """How often /clock is published (wall clock), with `clock`."""
    start_delay_s: float = field(default=0.0, metadata={"range": (0.0, 3600.0), "read_only": True})
    """Wall time between start-up and the first message, for subscribers to connect."""
    progress_period_s: float = field(default=5.0,
                                     metadata={"range": (0.1, 3600.0), "read_only": True})
    """How often (wall clock) the progress line is logged."""

    def __post_init__(self) -> None:
        if not self.rate > 0.0:
            raise ConfigError(f"rate {self.rate} must be positive")


@dataclass(frozen=True)
class PlaybackTiming:
    """The mapping between bag time and wall time of one replay (ns)."""

    bag_start_ns: int
    bag_end_ns: int
    wall_start_ns: int
    """Wall time at which the bag's start is played."""
    rate: float
    """Bag seconds per wall second."""

    def wall_ns(self, log_time_ns: int) -> int:
        """Wall time at which the message logged at `log_time_ns` is due."""
        return self.wall_start_ns + round((log_time_ns - self.bag_start_ns) / self.rate)

    def bag_ns(self, wall_ns: int) -> int:
        """The replay's clock at wall time `wall_ns`: the bag time being played, within the
        bag's span."""
        played = self.bag_start_ns + round((wall_ns - self.wall_start_ns) * self.rate)
        return min(max(played, self.bag_start_ns), self.bag_end_ns)


class Playback:
    """The messages of a replay (in log-time order), handed out as they fall due."""

    def __init__(self, messages: Iterable[RawMessage], timing: PlaybackTiming) -> None:
        self.timing = timing
        self.played = 0
        """Messages handed out so far."""
        self._messages: Iterator[RawMessage] = iter(messages)
        self._next: RawMessage | None = next(self._messages, None)

    @property
    def next_due_ns(self) -> int | None:
        """Wall time at which the next message is due; None once all are played."""
        return None if self._next is None else self.timing.wall_ns(self._next[1])

    @property
    def finished(self) -> bool:
        return self._next is None

    def due(self, wall_ns: int) -> list[RawMessage]:
        """The messages due by wall time `wall_ns` not handed out yet, in order."""
        out = []
        while self._next is not None and self.timing.wall_ns(self._next[1]) <= wall_ns:
            out.append(self._next)
            self._next = next(self._messages, None)
        self.played += len(out)
        return out
