"""Replay timing: a message logged at bag time t is due at wall time
wall_start + (t - bag_start) / rate, and the replay's clock reads the bag time being played."""

from __future__ import annotations

import pytest

from paddy.bag.playback import Playback, PlaybackTiming, PlayerConfig
from paddy.errors import ConfigError

S = 1_000_000_000
BAG_START = 1_700_000_000 * S
"""A bag recorded on the system clock (ns since the epoch)."""


def messages(*offsets_s: float) -> list[tuple[str, int, bytes]]:
    """Messages on /a logged `offsets_s` after the bag's start, numbered in their data."""
    return [("/a", BAG_START + round(t * S), bytes([i])) for i, t in enumerate(offsets_s)]


@pytest.mark.parametrize(("rate", "offset_s", "due_s"), [
    (1.0, 2.0, 102.0),    # recorded 2 s in, played 2 s after the replay's start (100 s)
    (10.0, 2.0, 100.2),   # ten times faster: 2 s / 10
    (0.5, 2.0, 104.0),    # half speed: 2 s / 0.5
    (10.0, 0.0, 100.0),   # the first message at the start, whatever the rate
])
def test_a_message_is_due_its_bag_offset_divided_by_the_rate_after_the_start(
        rate, offset_s, due_s):
    timing = PlaybackTiming(BAG_START, BAG_START + 5 * S, 100 * S, rate)
    assert timing.wall_ns(BAG_START + round(offset_s * S)) == round(due_s * S)


def test_the_replay_clock_reads_the_bag_time_played_held_within_the_bag():
    timing = PlaybackTiming(BAG_START, BAG_START + 5 * S, 100 * S, 10.0)
    assert timing.bag_ns(100 * S + S // 10) == BAG_START + S  # 0.1 s of wall time x 10
    assert timing.bag_ns(99 * S) == BAG_START  # before the start (a start delay)
    assert timing.bag_ns(200 * S) == BAG_START + 5 * S  # after the end
    for log_time in (BAG_START, BAG_START + S, BAG_START + 5 * S):
        assert timing.bag_ns(timing.wall_ns(log_time)) == log_time  # clock = message's time


def test_playback_hands_out_each_message_once_in_order_as_it_falls_due():
    timing = PlaybackTiming(BAG_START, BAG_START + 3 * S, 0, 2.0)
    playback = Playback(messages(0.0, 1.0, 1.0, 3.0), timing)
    assert playback.next_due_ns == 0
    assert [m[2] for m in playback.due(0)] == [b"\x00"]
    assert playback.due(S // 2 - 1) == []  # 1 s of bag time is 0.5 s of wall time at 2x
    assert playback.next_due_ns == S // 2
    assert [m[2] for m in playback.due(S)] == [b"\x01", b"\x02"]  # both logged at 1 s
    assert not playback.finished and playback.played == 3
    assert [m[2] for m in playback.due(10 * S)] == [b"\x03"]
    assert playback.finished and playback.next_due_ns is None and playback.played == 4
    assert playback.due(20 * S) == []


def test_a_late_poll_gets_every_message_it_missed():
    playback = Playback(messages(*range(10)), PlaybackTiming(BAG_START, BAG_START + 9 * S, 0, 1.0))
    assert len(playback.due(100 * S)) == 10


@pytest.mark.parametrize("rate", [0.0, -1.0, float("nan")])
def test_a_rate_that_is_not_positive_is_refused(rate):
    with pytest.raises(ConfigError, match="rate"):
        PlayerConfig(rate=rate)
