"""Every safety transition of the tracker, each asserting the command that comes out."""

from __future__ import annotations

from dataclasses import replace

import pytest

from paddy.errors import ConfigError
from paddy.signals import FORWARD, NEUTRAL, PoseSample, VehicleCommand
from paddy.sim.scenario import straight_route
from paddy.tracking.records import TrackerState
from paddy.tracking.safety import SafeHitch, safe_command, stop_reason
from paddy.tracking.tracker import Tracker, TrackerConfig

ROUTE = straight_route(30.0, speed_kmh=4.0)
OFFSET = 1.6  # rear axle ahead of the implement


def pose(x: float = 5.0, y: float = 0.3, *, stamp: float = 10.0, rtk: bool = True) -> PoseSample:
    """The rear axle `y` left of the line, so the tracker steers (right) and lowers the hitch."""
    return PoseSample(x=x + OFFSET, y=y, yaw=0.0, speed=1.1, stamp_s=stamp, rtk_fixed=rtk)


def following(**config) -> tuple[Tracker, VehicleCommand]:
    """A tracker under way, implement already down (no standing at the start)."""
    tracker = Tracker(TrackerConfig(initial_hitch=True, **config))
    tracker.load(ROUTE)
    assert tracker.start()
    command, status = tracker.step(pose(), 10.0)
    assert status.state == TrackerState.FOLLOWING
    assert command.steering_rad < -0.01 and command.hitch and not command.safe_stop
    assert command.direction == FORWARD and command.speed_mps > 0.0
    return tracker, command


def safe(last: VehicleCommand, *, hitch: bool | None = None) -> VehicleCommand:
    """What the safe state must send: stop, neutral, steering and wings held, safe_stop."""
    return replace(
        last, speed_mps=0.0, throttle=0.0, direction=NEUTRAL, safe_stop=True,
        hitch=last.hitch if hitch is None else hitch,
    )


@pytest.mark.parametrize(
    ("cause", "reason"),
    [
        (lambda t: t.step(pose(stamp=9.69), 10.0), "pose stale 0.31 s (timeout 0.30 s)"),
        (lambda t: t.step(pose(rtk=False), 10.0), "RTK fix lost"),
        (lambda t: t.step(pose(y=3.0), 10.0), "lateral error -3.00 m beyond 2.50 m"),
        (lambda t: (t.estop(True), t.step(pose(), 10.0))[1], "e-stop"),
    ],
)
def test_each_cause_stops_with_speed_zero_steering_and_hitch_held(cause, reason):
    tracker, last = following()
    command, status = cause(tracker)
    assert command == safe(last)
    assert status.state == TrackerState.SAFE_STOP
    assert status.reason == reason
    assert tracker.state == TrackerState.SAFE_STOP


@pytest.mark.parametrize(("setting", "hitch"), [(SafeHitch.RAISE, False), (SafeHitch.LOWER, True)])
def test_the_safe_hitch_is_configurable(setting, hitch):
    tracker, last = following(safe_hitch=setting)
    command, _ = tracker.step(pose(rtk=False), 10.0)
    assert command == safe(last, hitch=hitch)


def test_the_safe_state_holds_until_an_explicit_resume():
    tracker, last = following()
    tracker.step(pose(stamp=9.0), 10.0)
    # the cause is gone (fresh pose, RTK fixed) but nothing resumes by itself
    for k in range(5):
        command, status = tracker.step(pose(x=5.0 + 0.05 * k, stamp=10.0 + k), 10.0 + k)
        assert command == safe(last)
        assert status.state == TrackerState.SAFE_STOP
    assert tracker.resume()
    command, status = tracker.step(pose(stamp=20.0), 20.0)
    assert status.state == TrackerState.FOLLOWING and status.reason == ""
    assert not command.safe_stop and command.speed_mps > 0.0


def test_resume_is_refused_while_the_e_stop_is_engaged_and_release_does_not_resume():
    tracker, last = following()
    tracker.estop(True)
    assert tracker.state == TrackerState.SAFE_STOP
    assert not tracker.resume()
    tracker.estop(False)
    command, status = tracker.step(pose(), 10.0)
    assert command == safe(last) and status.state == TrackerState.SAFE_STOP
    assert status.reason == "e-stop"
    assert tracker.resume()
    assert tracker.step(pose(), 10.0)[1].state == TrackerState.FOLLOWING


def test_a_resumed_tracker_stops_again_when_the_cause_persists():
    tracker, last = following()
    tracker.step(pose(rtk=False), 10.0)
    assert tracker.resume()
    command, status = tracker.step(pose(rtk=False), 10.05)
    assert command == safe(last) and status.reason == "RTK fix lost"


def test_the_end_of_the_route_finishes_with_the_safe_command():
    tracker, last = following()
    command, status = tracker.step(pose(x=30.2, y=0.0), 10.0)
    assert status.state == TrackerState.FINISHED and status.reason == "end of route"
    assert command == safe(last)
    assert not tracker.resume()


def test_start_and_load_refuse_the_wrong_states():
    tracker = Tracker()
    assert tracker.state == TrackerState.IDLE and not tracker.start()
    command, status = tracker.step(pose(), 10.0)
    assert command.safe_stop and command.speed_mps == 0.0 and status.state == TrackerState.IDLE
    tracker.load(ROUTE)
    tracker.estop(True)
    assert not tracker.start()
    tracker.estop(False)
    assert tracker.start()
    with pytest.raises(ConfigError, match="while following"):
        tracker.load(ROUTE)


def test_stop_reason_order_and_safe_command():
    common = {"pose_timeout_s": 0.3, "require_rtk": True, "max_lateral_m": 1.0}
    reason = stop_reason(estop=True, pose_age_s=9.0, rtk_fixed=False, lateral_m=5.0, **common)
    assert reason == "e-stop"
    assert stop_reason(estop=False, pose_age_s=0.1, rtk_fixed=True, lateral_m=0.5, **common) is None
    last = VehicleCommand(steering_rad=0.2, speed_mps=1.0, direction=FORWARD, hitch=True,
                          wings=True, safe_stop=False)
    assert safe_command(last, hitch=SafeHitch.HOLD) == VehicleCommand(
        steering_rad=0.2, speed_mps=0.0, direction=NEUTRAL, hitch=True, wings=True, safe_stop=True
    )
