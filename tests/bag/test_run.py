"""A run recorded in a bag reads back as the run itself: `read_run` and `join_trajectory`."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from builders import planned_c_turn
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from paddy.bag.run import (
    Joints,
    Poses,
    SafetyEvent,
    Statuses,
    TrajectorySource,
    join_trajectory,
    read_run,
)
from paddy.machine import HARROW, default_machine
from paddy.planning.request import Operation
from paddy.sim.scenario import TRAJECTORY_COLUMNS
from paddy.tracking.records import TrackerState

ON_THE_RECORDER = ("realtime_factor", "step_p99_ms", "step_wall_p99_ms", "step_mean_ms",
                   "step_cpu_p99_ms", "step_cpu_mean_ms")
"""Figures of the process that ran the tracker, which a bag does not hold."""


def assert_same_figures(recorded: dict, simulated: dict) -> None:
    """Every figure of `simulated` but the tracker process's, in `recorded` and equal
    (times to the nanosecond the stamps carry)."""
    assert set(simulated) <= set(recorded)
    for key, value in simulated.items():
        if key not in ON_THE_RECORDER:
            assert_same_figure(recorded[key], value, key)


def assert_same_figure(recorded, simulated, name: str) -> None:
    """One figure, floats to 1e-9 (a sum over samples may round its last bit differently),
    the figures of a group (`errors_by_kind`) one by one."""
    if isinstance(simulated, dict):
        assert recorded.keys() == simulated.keys(), name
        for key, value in simulated.items():
            assert_same_figure(recorded[key], value, f"{name}.{key}")
    elif isinstance(simulated, float):
        assert recorded == pytest.approx(simulated, rel=1e-9, abs=1e-9), name
    else:
        assert recorded == simulated, name


# --- the run, read back ---------------------------------------------------------------------

def test_a_recorded_run_has_the_figures_of_the_run_itself(field_run, bags):
    run = read_run(bags.of_run(field_run))

    assert run.source is TrajectorySource.GROUND_TRUTH
    metrics = run.result.metrics()
    assert_same_figures(metrics, field_run.metrics())
    assert metrics["finished"] and metrics["reason"] == "end of route"
    assert metrics["lateral_rmse_m"] > 0.0 and metrics["covered_pct"] > 0.0
    assert metrics["errors_by_kind"].keys() == {"inner_track", "headland_turn"}


def test_a_puddling_run_is_measured_at_the_harrows_centre(puddling_run, bags):
    # the bag holds the planned route (the rotary's centre); the run drove the harrow's
    planned = planned_c_turn(Operation.PUDDLING)
    assert not np.allclose(planned.xy, puddling_run.route.xy)

    run = read_run(bags.of_run(puddling_run, route=planned))

    assert run.result.vehicle_config.implement.name == HARROW
    np.testing.assert_array_equal(run.result.route.xy, puddling_run.route.xy)
    assert_same_figures(run.result.metrics(), puddling_run.metrics())


def test_the_trajectory_is_the_runs_from_first_following_to_finished(field_run, bags):
    # the bag has two READY samples before the drive and two FINISHED ones after it
    run = read_run(bags.of_run(field_run))

    columns = run.result.columns
    for name in TRAJECTORY_COLUMNS:
        if name in ("sideslip_front", "sideslip_rear"):  # true sideslip: not in a bag
            assert np.isnan(columns[name]).all()
        else:
            np.testing.assert_allclose(columns[name], field_run.columns[name], atol=1e-9,
                                       err_msg=name)


def test_the_realtime_factor_is_simulated_time_over_recorded_time(field_run, bags):
    run = read_run(bags.of_run(field_run, rate_factor=40.0))

    assert run.result.metrics()["realtime_factor"] == pytest.approx(40.0, rel=1e-6)


def test_a_tractor_bag_reports_from_the_ins_and_the_commands(field_run, bags):
    # no ground truth: poses from /ins/odometry, hitch and wings from /cmd_safe, steering
    # from /joint_states (the builder gives them the run's true values, so the figures agree)
    run = read_run(bags.of_run(field_run, ins=True))

    assert run.source is TrajectorySource.INS
    assert_same_figures(run.result.metrics(), field_run.metrics())


def test_a_tractor_bag_takes_the_steering_from_the_joint_that_measures_it(field_run, bags):
    # another driver's joint states, in between: no steering angle in them
    t = field_run.columns["t"]
    throttle = [bags.joints(bags.start_ns + 2_000_000 + k, t[k] + 0.01, throttle=0.4)
                for k in range(0, len(t), 7)]

    run = read_run(bags.of_run(field_run, ins=True, extra=throttle))

    np.testing.assert_allclose(run.result.columns["steer"], field_run.columns["steer"])


def test_the_machine_and_the_field_come_from_the_bag(field_run, bags):
    run = read_run(bags.of_run(field_run))

    assert run.machine_source == "bag"
    assert run.result.vehicle_config.machine == default_machine()
    assert run.result.vehicle_config.implement.name == "rotary"  # tillage
    assert run.result.field.area_m2 == pytest.approx(46.0 * 17.0)
    assert run.lookahead_m == pytest.approx(5.0)


def test_a_safe_stop_is_a_safety_event_with_its_reason(stopped_run, bags):
    assert stopped_run.final_state == TrackerState.SAFE_STOP

    run = read_run(bags.of_run(stopped_run))

    metrics = run.result.metrics()
    assert_same_figures(metrics, stopped_run.metrics())
    assert metrics["final_state"] == "SAFE_STOP" and metrics["reason"] == stopped_run.reason
    assert [(e.source, e.reason) for e in run.safety_events] == [("tracker", stopped_run.reason)]
    first_stopped = stopped_run.t[stopped_run.state == TrackerState.SAFE_STOP][0]
    assert run.safety_events[0].t_s == pytest.approx(first_stopped)


def test_a_drivers_latch_on_diagnostics_is_a_safety_event(field_run, bags):
    start = field_run.columns["t"][0]
    log = bags.run_messages(field_run)[0].log_ns
    stale = "command stale 0.61 s"
    diagnostics = [  # 1 Hz: ok, latched, still latched (no new event), ok, latched again
        bags.latch(log + k * 10**7, start + k, "eps: steering", latched=latched,
                   reason=stale if latched else "")
        for k, latched in enumerate([False, True, True, False, True])
    ]
    run = read_run(bags.of_run(field_run, extra=diagnostics))

    assert run.safety_events == (SafetyEvent(start + 1, "eps: steering", stale),
                                 SafetyEvent(start + 4, "eps: steering", stale))


def test_the_machine_given_replaces_the_bags(field_run, bags, machine_file):
    path = machine_file({"name": "another tractor"})
    run = read_run(bags.of_run(field_run), machine_file=path)

    assert run.result.vehicle_config.machine.name == "another tractor"
    assert run.machine_source == str(path)


def test_progress_is_reported_every_tenth_of_the_messages(field_run, bags):
    calls: list[tuple[int, int]] = []
    read_run(bags.of_run(field_run), progress=lambda *a: calls.append(a))

    total = calls[0][1]
    assert calls == [(total * k // 10, total) for k in range(1, 11)]


@settings(max_examples=5, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**32 - 1))
def test_the_order_of_messages_of_one_log_time_does_not_matter(field_run, bags, seed):
    # a coarse recorder clock (10 ms: a few samples per tick at 100x real time) and a driver
    # latching twice within one tick
    stale = bags.latch(bags.start_ns + 10**7, 30.0, "eps: steering", latched=True, reason="stale")
    fault = bags.latch(bags.start_ns + 10**7, 30.0, "throttle: servo", latched=True, reason="fault")
    options = {"log_quantum_ns": 10_000_000, "extra": [stale, fault]}

    ordered = read_run(bags.of_run(field_run, **options))
    shuffled = read_run(bags.of_run(field_run, shuffle=random.Random(seed), **options))

    assert ordered.result.metrics() == shuffled.result.metrics()
    assert ordered.safety_events == shuffled.safety_events
    for name in TRAJECTORY_COLUMNS:
        np.testing.assert_array_equal(ordered.result.columns[name],
                                      shuffled.result.columns[name], err_msg=name)


# --- the join on plain arrays ---------------------------------------------------------------

def tracks(stamps_s, states, joint_stamps_s=None):
    """Poses at `stamps_s` moving east 1 m per sample, joints at `joint_stamps_s` (the same
    stamps by default), and a status of `states` answering each pose."""
    stamps = np.round(np.asarray(stamps_s) * 1e9).astype(np.int64)
    n = len(stamps)
    joint_stamps = stamps if joint_stamps_s is None else np.round(
        np.asarray(joint_stamps_s) * 1e9).astype(np.int64)
    m = len(joint_stamps)
    poses = Poses(stamps, stamps + 7, np.arange(n, dtype=float), np.zeros(n), np.zeros(n),
                  np.ones(n))
    joints = Joints(joint_stamps, np.zeros(m), np.ones(m), np.zeros(m))
    statuses = Statuses(stamps, np.asarray(states, dtype=float), np.arange(n, dtype=float),
                        np.zeros(n), np.full(n, 5.0), np.zeros(n), np.zeros(n), ("",) * n)
    return poses, joints, statuses


F, R, D, S = (TrackerState.FOLLOWING, TrackerState.READY, TrackerState.FINISHED,
              TrackerState.SAFE_STOP)


@pytest.mark.parametrize(("states", "kept"), [
    ([R, R, F, F, F, D, D], [2, 3, 4, 5]),  # first FOLLOWING to the first FINISHED
    ([R, F, S, S], [1, 2, 3]),              # a safe stop ends nothing: kept to the end
    ([F, F, F], [0, 1, 2]),
    ([R, R], []),                           # never followed
])
def test_the_join_keeps_the_rows_from_first_following_to_finished(states, kept):
    poses, joints, statuses = tracks(np.arange(len(states)) * 0.05, states)

    trajectory = join_trajectory(poses, joints, statuses, offset_m=0.0)

    np.testing.assert_array_equal(trajectory.columns["x"], np.array(kept, dtype=float))


def test_a_pose_takes_the_first_status_stamped_at_or_after_it():
    poses, joints, _ = tracks([0.0, 0.05, 0.10], [F, F, F])
    # statuses at 0.05 (answering 0.05: the one at 0.0 was lost) and 0.10, 1 ns early
    later = np.array([50_000_000, 99_999_999], dtype=np.int64)
    statuses = Statuses(later, np.array([F, D], dtype=float), np.array([7.0, 8.0]),
                        np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), ("", "end"))

    trajectory = join_trajectory(poses, joints, statuses, offset_m=0.0)

    np.testing.assert_array_equal(trajectory.columns["waypoint"], [7.0, 7.0, 8.0])


def test_a_pose_without_joints_of_its_stamp_is_no_row():
    poses, joints, statuses = tracks([0.0, 0.05, 0.10], [F, F, F],
                                     joint_stamps_s=[0.0, 0.10])

    trajectory = join_trajectory(poses, joints, statuses, offset_m=0.0)

    np.testing.assert_array_equal(trajectory.columns["x"], [0.0, 2.0])


def test_the_implement_centre_lies_offset_behind_the_rear_axle():
    poses, joints, statuses = tracks([0.0, 0.05], [F, F])

    trajectory = join_trajectory(poses, joints, statuses, offset_m=1.5)

    np.testing.assert_allclose(trajectory.columns["impl_x"], [-1.5, -0.5])  # heading east


def test_max_time_ends_the_rows_that_long_after_the_first_following():
    poses, joints, statuses = tracks(np.arange(10) * 0.5, [R] + [F] * 9)

    trajectory = join_trajectory(poses, joints, statuses, offset_m=0.0, max_time_s=2.0)

    np.testing.assert_allclose(trajectory.columns["t"], [0.5, 1.0, 1.5, 2.0])  # < 2 s on


def test_the_log_span_is_that_of_the_rows_poses():
    poses, joints, statuses = tracks([0.0, 0.05, 0.10, 0.15], [R, F, F, D])

    trajectory = join_trajectory(poses, joints, statuses, offset_m=0.0)

    assert trajectory.log_span_s == pytest.approx(0.10)
    assert not math.isnan(trajectory.log_span_s)

