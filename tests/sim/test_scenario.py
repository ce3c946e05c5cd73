"""The in-process closed loop: metrics, coverage and boundary, faults, trajectory file."""

from __future__ import annotations

import csv
import dataclasses
import math

import numpy as np
import pytest
from builders import moved, rectangle

from paddy.errors import ConfigError
from paddy.machine import HARROW, ROTARY, default_machine
from paddy.route import Route, SegmentKind
from paddy.sim.scenario import (
    TRAJECTORY_COLUMNS,
    SimConfig,
    c_turn_route,
    simulate,
    straight_route,
    write_trajectory_csv,
)
from paddy.sim.sensors import GnssInsConfig
from paddy.sim.vehicle import SOILS, Soil, VehicleConfig
from paddy.tracking.records import TrackerState
from paddy.tracking.tracker import TrackerConfig

ROTARY_CULTIVATOR = default_machine().implement(ROTARY)

ROUTE = c_turn_route(work_kmh=4.0, turn_kmh=2.0)


@pytest.fixture(scope="module")
def noisy():
    return simulate(ROUTE, seed=4, field=rectangle(46.0, 21.0, x0=-6.0, y0=-6.0))


def test_a_noisy_run_reports_the_issue_metrics(noisy):
    m = noisy.metrics()
    for key in ("lateral_rmse_m", "lateral_max_m", "heading_rmse_deg", "time_s", "distance_m",
                "field_efficiency_time_pct", "covered_pct", "skipped_pct",
                "boundary_violations", "realtime_factor", "step_p99_ms"):
        assert key in m
    assert m["finished"] and m["reason"] == "end of route"
    assert 0.0 < m["lateral_rmse_m"] < 0.05
    assert m["heading_rmse_deg"] < 1.5
    assert m["boundary_violations"] == 0
    # two 25 m x 2.2 m swaths on a 46 x 21 m field
    assert m["covered_pct"] == pytest.approx(100 * 2 * 25 * 2.2 / (46 * 21), rel=0.06)
    assert m["realtime_factor"] == pytest.approx(m["time_s"] / noisy.wall_s)
    assert m["time_s"] == pytest.approx(m["predicted_time_s"], rel=0.25)


def test_the_errors_by_kind_split_every_sample_taken_while_following(noisy):
    m = noisy.metrics()
    by_kind = m["errors_by_kind"]

    assert by_kind.keys() == {"inner_track", "headland_turn"}
    following = np.count_nonzero(noisy.state == TrackerState.FOLLOWING)
    assert sum(kind["samples"] for kind in by_kind.values()) == following
    # the route's hitch is down on every inner-track waypoint: the work samples are those
    assert by_kind["inner_track"]["samples"] == m["work_samples"]
    assert by_kind["inner_track"]["lateral_rmse_m"] == pytest.approx(m["lateral_rmse_m"])


def test_standing_two_seconds_or_more_while_following_is_a_stop(noisy):
    t, speed, state = noisy.t, noisy.speed.copy(), noisy.state.copy()
    speed[(t >= 10.0) & (t <= 13.0)] = 0.0   # 3 s: a stop
    speed[(t >= 20.0) & (t <= 21.0)] = 0.0   # 1 s, as at a cusp: none
    speed[(t >= 30.0) & (t <= 40.0)] = 0.0   # 10 s, but in SAFE_STOP: none
    state[(t >= 30.0) & (t <= 40.0)] = TrackerState.SAFE_STOP
    stood = dataclasses.replace(noisy, columns={**noisy.columns, "speed": speed, "state": state})

    first, last = t[t >= 10.0][0], t[t <= 13.0][-1]  # the first and last samples standing
    assert stood.stops() == [(first, last - first)]
    metrics = stood.metrics()
    assert metrics["stops"] == 1 and metrics["stopped_s"] == stood.stops()[0][1]
    assert noisy.metrics()["stops"] == 0


def test_a_run_measured_at_the_harrow_is_the_same_drive_at_the_harrows_centre(noisy):
    machine = default_machine()
    harrow = machine.implement(HARROW)
    back = harrow.offset_m - ROTARY_CULTIVATOR.offset_m

    at_harrow = noisy.measured_at(HARROW)

    for name in ("t", "x", "y", "heading", "speed", "steer", "hitch", "wings", "state"):
        np.testing.assert_array_equal(at_harrow.columns[name], noisy.columns[name])
    shift = np.hypot(at_harrow.impl_x - noisy.impl_x, at_harrow.impl_y - noisy.impl_y)
    np.testing.assert_allclose(shift, back, atol=1e-9)  # behind the rotary, on the body axis
    along = np.hypot(*(noisy.route.xy - at_harrow.route.xy).T)
    np.testing.assert_allclose(along, back, atol=1e-9)
    assert at_harrow.vehicle_config.implement == harrow
    assert noisy.measured_at(ROTARY) is noisy
    with pytest.raises(ConfigError, match="recorded at the harrow's centre"):
        at_harrow.measured_at(ROTARY)


def test_leaving_the_field_is_counted_as_boundary_violations():
    small = rectangle(33.0, 21.0, x0=-6.0, y0=-6.0)
    result = simulate(ROUTE, seed=4, field=small, sim_config=SimConfig(max_time_s=40.0))
    assert result.boundary_violations() > 10
    # the turn reaches x = 25 + 1.6 + 4 for the rear axle; the front overhang goes farther
    assert result.metrics()["boundary_max_depth_m"] > 3.0


def entering_route(kind: SegmentKind) -> Route:
    """The implement starting 3 m outside the west levee, driving east into the field."""
    return moved(straight_route(20.0, speed_kmh=2.0), dx=-3.0, dy=10.0, kind=kind, hitch=False)


@pytest.mark.parametrize(("kind", "through_gap"),
                         [(SegmentKind.ENTRY, True), (SegmentKind.HEADLAND_PASS, False)])
def test_driving_through_the_entrance_on_the_entry_path_is_not_a_boundary_violation(
    kind, through_gap
):
    gated = rectangle(40.0, 20.0, entrance=(0.0, 10.0))
    result = simulate(entering_route(kind), seed=0, field=gated)
    assert result.final_state == TrackerState.FINISHED
    assert (result.boundary_violations() == 0) is through_gap
    # without an entrance the same path crosses the levee whatever its kind
    walled = dataclasses.replace(gated, entrance=None)
    assert simulate(entering_route(kind), seed=0, field=walled).boundary_violations() > 0


def test_a_gnss_dropout_stops_the_tractor_for_a_stale_pose():
    config = SimConfig(sensors=GnssInsConfig(dropouts=((5.0, 30.0),)))
    result = simulate(straight_route(20.0), sim_config=config, seed=1)
    assert result.final_state == TrackerState.SAFE_STOP
    assert result.reason.startswith("pose stale 0.3")
    stopped = result.state == TrackerState.SAFE_STOP
    assert abs(result.speed[-1]) < 0.05
    assert result.t[np.argmax(stopped)] == pytest.approx(5.3, abs=0.1)


def test_the_trajectory_file_has_the_contract_columns(noisy, tmp_path):
    path = tmp_path / "trajectory.csv"
    write_trajectory_csv(noisy, path)
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == TRAJECTORY_COLUMNS
    assert len(rows) == len(noisy.t)
    assert float(rows[-1]["impl_x"]) == pytest.approx(noisy.impl_x[-1], abs=1e-4)


def test_impossible_sim_configs_are_refused():
    with pytest.raises(ConfigError, match=r"latency 0\.06 s must be below its period"):
        SimConfig(sensors=GnssInsConfig(latency_s=0.06))
    with pytest.raises(ConfigError, match="whole number of integration steps"):
        SimConfig(sensors=GnssInsConfig(rate_hz=30.0))
    with pytest.raises(ConfigError, match="needs at least twice its radius"):
        c_turn_route(track_spacing_m=5.0)


def test_paddy_simulate_writes_the_output_contract(tmp_path):
    import json

    from paddy.cli import main
    from paddy.route import write_csv
    write_csv(ROUTE, tmp_path / "in.csv", implement=ROTARY_CULTIVATOR)
    out = tmp_path / "run"
    assert main(["simulate", str(tmp_path / "in.csv"), "--soil", "dry", "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {
        "route.csv", "trajectory.csv", "metrics.json", "report.png"
    }
    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("lateral_rmse_m", "lateral_max_m", "heading_rmse_deg", "skipped_pct",
                "boundary_violations", "realtime_factor"):
        assert key in metrics
    assert metrics["skipped_pct"] is None  # no field given
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:10] == ["t", "x", "y", "heading", "impl_x", "impl_y", "hitch", "wings",
                           "speed", "steer"]


def test_paddy_simulate_takes_a_route_csv_in_its_fields_projected_frame(tmp_path):
    import json

    from paddy.cli import main
    from paddy.field import read_field
    from paddy.route import read_csv, write_csv

    (tmp_path / "field.txt").write_text(
        "crs EPSG:5186\n212900 410200\n212940 410200\n212940 410220\n212900 410220\n"
    )
    field = read_field(tmp_path / "field.txt")
    inside = moved(straight_route(20.0, speed_kmh=4.0), dx=8.0, dy=10.0)
    write_csv(inside, tmp_path / "in.csv", implement=ROTARY_CULTIVATOR, georef=field.georef)
    out = tmp_path / "run"
    assert main(["simulate", str(tmp_path / "in.csv"), "--field", str(tmp_path / "field.txt"),
                 "--soil", "dry", "--noiseless", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["boundary_violations"] == 0
    # one 20 m x 2.2 m swath of the 40 x 20 m field
    assert metrics["covered_pct"] == pytest.approx(100 * 20 * 2.2 / 800, rel=0.1)
    written = read_csv(out / "route.csv", georef=field.georef)
    assert np.allclose(written.xy, inside.xy, atol=1e-3)  # projected, as read


def corner_exit_route() -> Route:
    """The end of a corner turn and the headland pass after it: backing up 8 m (implement
    travelling west, hitch up) to a cusp at x = -8, then the pass east, hitch down, 30 m."""
    back = straight_route(8.0, heading=math.pi, reverse=True, speed_kmh=2.0)
    work = straight_route(30.0, speed_kmh=4.0, spacing_m=10.0)
    return moved(back, kind=SegmentKind.CORNER_TURN, hitch=False).then(
        moved(work, dx=-8.0, kind=SegmentKind.HEADLAND_PASS).waypoints[1:])


LEVEE_8CM = rectangle(60.0, 10.0 + 0.5 * ROTARY_CULTIVATOR.width_m + 0.08, x0=-20.0, y0=-10.0)
"""A levee 8 cm beyond the pass's left implement edge (north of the line y = 0)."""


@pytest.mark.parametrize(
    ("lookahead_m", "soil", "seed", "inside"),
    [
        (None, Soil.WET, 0, True),
        (None, Soil.WET, 1, True),
        (None, Soil.DRY, 0, True),
        # the former 3 m look-ahead: underdamped after the cusp, leaves the levee on wet soil
        (3.0, Soil.WET, 0, False),
    ],
)
def test_after_a_corner_cusp_the_outline_stays_inside_a_levee_8_cm_beyond_the_pass_edge(
    lookahead_m, soil, seed, inside
):
    tracker = TrackerConfig() if lookahead_m is None else TrackerConfig(lookahead_m=lookahead_m)
    config = SimConfig(vehicle=VehicleConfig(soil=SOILS[soil]), start_lateral_m=0.05,
                       start_heading_rad=math.radians(-1.0))
    result = simulate(corner_exit_route(), tracker_config=tracker, sim_config=config, seed=seed,
                      field=LEVEE_8CM)
    assert result.final_state == TrackerState.FINISHED
    assert (result.boundary_violations() == 0) is inside


def test_driving_off_a_cusp_onto_work_the_steering_feedback_is_limited_for_two_metres():
    config = SimConfig(start_lateral_m=0.3, sensors=GnssInsConfig().noiseless())
    result = simulate(corner_exit_route(), sim_config=config, seed=0)
    assert result.final_state == TrackerState.FINISHED
    forward = result.speed > 0.0
    # the cusp is at x = -8 (implement), the pass straight: no feed-forward, 4 deg at most
    settling = forward & (result.impl_x < -8.0 + TrackerConfig().cusp_settle_m)
    assert settling.any()
    assert np.max(np.abs(result.steer[settling])) <= math.radians(4.0) + 1e-9
    # the reverse leg ends about 8 cm off; the pass still converges onto its line
    assert 0.05 < np.max(np.abs(result.lateral_error[settling])) < 0.1
    assert np.max(np.abs(result.lateral_error[forward][-100:])) < 0.02
