"""The tracker in closed loop with the simulator: convergence, reverse, cusps, hitch timing."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from paddy.errors import ConfigError
from paddy.machine import HARROW, ROTARY, default_machine
from paddy.route import KMH, Route, SegmentKind, Waypoint
from paddy.signals import PoseSample
from paddy.sim.scenario import SimConfig, c_turn_route, simulate, straight_route
from paddy.sim.sensors import GnssInsConfig
from paddy.tracking.lookahead import FixedLookahead
from paddy.tracking.records import TrackerState
from paddy.tracking.tracker import Tracker, TrackerConfig

NOISELESS = GnssInsConfig().noiseless()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gain_p": 0.0}, "gain_p must be a positive number"),
        ({"lookahead_m": -1.0}, "lookahead_m must be a positive number"),
        ({"pose_timeout_s": float("nan")}, "pose_timeout_s must be a positive number"),
        ({"max_sideslip_rad": 1.0}, "small-angle linearisation"),
        ({"creep_speed_mps": 0.04}, "must exceed stopped_speed_mps"),
    ],
)
def test_impossible_tracker_configs_are_refused(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        TrackerConfig(**kwargs)


def test_a_machine_without_the_implement_the_routes_follow_is_refused():
    with pytest.raises(ConfigError, match="has no implement 'plank'"):
        Tracker(TrackerConfig(implement="plank"))


def test_the_tracker_follows_the_centre_of_the_machines_implement():
    machine = default_machine()
    for name in (ROTARY, HARROW):
        tracker = Tracker(TrackerConfig(implement=name), machine=machine)
        assert tracker.implement is machine.implement(name)


@pytest.mark.parametrize("speed_kmh", [2.0, 4.5])
def test_the_25_m_line_from_2_m_off_and_45_deg_converges_without_divergence(speed_kmh):
    # Fig. 69 (a): implement 2 m right of the line, heading 45 deg towards it
    route = straight_route(25.0, speed_kmh=speed_kmh)
    config = SimConfig(start_lateral_m=2.0, start_heading_rad=-math.radians(45.0),
                       sensors=NOISELESS)
    result = simulate(route, sim_config=config, seed=1)
    lateral = result.lateral_error
    assert result.final_state == TrackerState.FINISHED
    # never farther from the line than at the start, overshoot smaller than the start offset
    assert np.max(np.abs(lateral)) <= 2.0 + 1e-3
    assert -np.min(lateral) < 1.0
    # settled on the last third of the line
    last_third = result.impl_x > 25.0 * 2 / 3
    assert np.max(np.abs(lateral[last_third])) < 0.1
    assert abs(lateral[-1]) < 0.03


def test_a_reverse_line_is_driven_backwards_onto_the_route():
    route = straight_route(20.0, speed_kmh=2.0, reverse=True)
    result = simulate(route, sim_config=SimConfig(start_lateral_m=0.3, sensors=NOISELESS), seed=2)
    assert result.final_state == TrackerState.FINISHED
    assert np.all(result.speed <= 1e-9) and result.speed.min() < -0.4
    assert result.impl_x[-1] > 19.5
    assert abs(result.lateral_error[-1]) < 0.03


def test_at_a_cusp_the_tractor_stops_then_reverses_and_finishes():
    forward = [Waypoint(x=float(x), y=0.0, heading=0.0, kind=SegmentKind.HEADLAND_PASS,
                        speed_mps=2 * KMH, hitch=True) for x in range(0, 11)]
    back = [Waypoint(x=float(x), y=0.0, heading=0.0, kind=SegmentKind.CORNER_TURN,
                     speed_mps=2 * KMH, reverse=True) for x in range(9, 3, -1)]
    result = simulate(Route(tuple(forward + back)), sim_config=SimConfig(sensors=NOISELESS))
    assert result.final_state == TrackerState.FINISHED
    turn = int(np.argmax(result.impl_x))
    assert result.impl_x[turn] == pytest.approx(10.0, abs=0.15)  # stopped at the cusp
    assert result.speed[:turn].min() >= -1e-9 and result.speed[turn:].max() <= 0.06
    assert result.impl_x[-1] == pytest.approx(4.0, abs=0.15)
    assert np.max(np.abs(result.lateral_error)) < 0.05


def test_the_hitch_rises_and_drops_where_the_route_says():
    # the hitch is commanded delay * speed early, so it moves at the end of each track
    route = c_turn_route(work_kmh=4.0, turn_kmh=2.0)
    result = simulate(route, sim_config=SimConfig(sensors=NOISELESS), seed=3)
    assert result.final_state == TrackerState.FINISHED
    changes = np.flatnonzero(np.diff(result.hitch)) + 1
    assert list(result.hitch[changes]) == [1.0, 0.0, 1.0]
    raise_x, lower_x = result.impl_x[changes[1]], result.impl_x[changes[2]]
    # first track ends at x = 25 (implement), second one starts there on the way back
    assert raise_x == pytest.approx(25.0, abs=0.25)
    assert lower_x == pytest.approx(25.0, abs=0.25)


def test_the_c_turn_is_followed_and_the_waypoints_progress_in_order():
    route = c_turn_route(work_kmh=4.0, turn_kmh=2.0)
    result = simulate(route, sim_config=SimConfig(sensors=NOISELESS), seed=3)
    metrics = result.metrics()
    assert metrics["lateral_rmse_m"] < 0.03
    assert metrics["heading_rmse_deg"] < 1.0
    assert np.max(np.abs(result.lateral_error)) < 0.2
    assert np.all(np.diff(result.waypoint) >= 0) and result.waypoint[-1] == len(route) - 1


def test_the_tracker_uses_the_lookahead_policy_it_is_given():
    class Longer(FixedLookahead):
        pass

    tracker = Tracker(TrackerConfig(lookahead_m=3.0), lookahead=Longer(4.0))
    config = SimConfig(sensors=NOISELESS)
    result = simulate(straight_route(10.0), tracker=tracker, sim_config=config)
    assert set(result.lookahead[result.state == TrackerState.FOLLOWING]) == {4.0}


STANDING = PoseSample(x=1.6, y=0.0, yaw=0.0, speed=0.0, stamp_s=0.0)
"""The tractor standing at the start of `started_with_the_hitch_up`'s route."""


def started_with_the_hitch_up() -> Tracker:
    """A tracker started on a 20 m work line with the hitch up; the hitch takes 1 s to drop."""
    machine = replace(default_machine(), hitch_delay_s=1.0)
    tracker = Tracker(TrackerConfig(initial_hitch=False), machine=machine)
    tracker.load(straight_route(20.0))
    assert tracker.start()
    return tracker


def test_at_the_start_the_tractor_stands_until_the_implement_is_down():
    tracker, pose = started_with_the_hitch_up(), STANDING
    command, _ = tracker.step(pose, 0.0)
    assert command.hitch and command.speed_mps == 0.0 and not command.safe_stop
    command, _ = tracker.step(replace(pose, stamp_s=0.95), 0.95)
    assert command.speed_mps == 0.0
    command, _ = tracker.step(replace(pose, stamp_s=1.05), 1.05)
    assert command.hitch and command.speed_mps > 0.0


def graph_clock(origin_ns: int, period_ns: int = 50_000_000):
    """Stamps as a graph gives them: nanosecond integers, in seconds."""
    return ((origin_ns + k * period_ns) / 1e9 for k in itertools.count())


def process_clock(origin_s: float, period_s: float = 0.05):
    """Stamps as a loop in process sums them: the origin plus one period after another."""
    t = origin_s
    while True:
        yield t
        t += period_s


@pytest.mark.parametrize(("clock", "origin"), [
    (graph_clock, 0), (graph_clock, 140_000_000), (graph_clock, 444_090_000_000),
    (process_clock, 0.0), (process_clock, 1.25),
], ids=["graph at 0", "graph at 0.14 s", "graph at 444.09 s", "process at 0", "process at 1.25 s"])
def test_a_dwell_lasts_its_periods_whatever_the_clocks_origin_and_rounding(clock, origin):
    # the hitch takes 1 s to drop: 20 periods of 50 ms standing, on any clock
    tracker, standing = started_with_the_hitch_up(), 0
    for t in itertools.islice(clock(origin), 100):  # 5 s at most
        command, _ = tracker.step(replace(STANDING, stamp_s=t), t)
        if command.speed_mps > 0.0:
            break
        standing += 1
    assert standing == 20
