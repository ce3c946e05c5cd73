"""A driver's own watchdog: act on fresh commands only; a stale one latches the safe state
until enabled again with commands fresh."""

from __future__ import annotations

from paddy.devices.watchdog import CommandLatch, WatchdogConfig

TIMEOUT_S = 0.25


def latch() -> CommandLatch[str]:
    return CommandLatch(WatchdogConfig(timeout_s=TIMEOUT_S, rate_hz=20.0))


def test_it_holds_the_safe_state_until_the_first_command():
    guard = latch()
    assert guard.active(0.0) is None and guard.reason == "no command yet" and not guard.latched
    guard.feed("steer 0.1", 1.0)
    assert guard.active(1.0) == "steer 0.1" and guard.reason == ""


def test_a_stale_command_latches_the_safe_state_until_enabled():
    guard = latch()
    guard.feed("a", 0.0)
    assert guard.active(TIMEOUT_S) == "a"
    assert guard.active(TIMEOUT_S + 0.01) is None
    assert guard.latched and "latched until enabled" in guard.reason
    guard.feed("b", 1.0)  # commands come again: still latched
    assert guard.active(1.0) is None
    assert guard.enable(1.0) == (True, "enabled: acting on commands")
    assert guard.active(1.0) == "b" and not guard.latched


def test_enable_is_refused_while_commands_are_stale():
    guard = latch()
    ok, message = guard.enable(0.0)
    assert not ok and message.startswith("refused: no fresh command")
    guard.feed("a", 0.0)
    guard.active(1.0)
    ok, _ = guard.enable(1.0)
    assert not ok and guard.latched and guard.active(1.0) is None


def test_a_device_fault_latches_it_too():
    guard = latch()
    guard.feed("a", 0.0)
    guard.latch("EPS over-current")
    assert guard.active(0.1) is None and guard.reason == "EPS over-current"
    assert guard.enable(0.1)[0] and guard.active(0.1) == "a"


def test_a_command_a_whole_period_ago_still_feeds_the_actuators():
    guard = latch()  # 20 Hz: a 50 ms period
    assert not guard.fed_within_period(0.0)  # nothing yet
    guard.feed("a", 1.0)
    assert guard.fed_within_period(1.0) and guard.fed_within_period(1.05)
    assert not guard.fed_within_period(1.0501)
