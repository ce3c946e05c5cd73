"""Entry-exit planner (chapter 5): search space, U obstacles, routes, checks, errors."""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np
import pytest
import shapely
from builders import rectangle
from checkers import assert_covers, assert_route_drivable
from shapely.geometry import LineString, Point

from paddy.bench import entry_exit as bench
from paddy.errors import ConfigError, FieldError, PlanningError
from paddy.field import Entrance, Field, reference_field
from paddy.machine import HARROW, ROTARY, default_machine
from paddy.planning.diagnostics import check_route
from paddy.planning.entry_exit.checks import check_entry_exit
from paddy.planning.entry_exit.config import EntryExitConfig, Pose2D
from paddy.planning.entry_exit.planner import complete_route, entry_path, exit_path, plan_path
from paddy.planning.entry_exit.rig import Rig
from paddy.planning.entry_exit.space import entrance_poses
from paddy.planning.entry_exit.u_obstacles import TooNarrowError
from paddy.planning.request import Operation, PlanRequest, plan
from paddy.planning.tillage import plan_tillage
from paddy.rig import rig_reach_m
from paddy.route import KMH, Route, SegmentKind, Waypoint

COARSE = EntryExitConfig(grid_m=0.2)
"""20 cm cells keep the pentagon cases fast; the bench runs the dissertation's 10 cm."""


@pytest.fixture(scope="module")
def pentagon() -> Field:
    return reference_field("pentagon")


def _frame(field: Field) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Entrance, unit vector along the entrance edge and unit vector into the field."""
    inward, _ = entrance_poses(field)
    into = inward.direction
    return inward.xy, np.array([into[1], -into[0]]), into


def _work_pose(field: Field, along_m: float, in_m: float, yaw_from_inward: float) -> Pose2D:
    entrance, along, into = _frame(field)
    x, y = entrance + along_m * along + in_m * into
    return Pose2D(x, y, entrance_poses(field)[0].yaw + yaw_from_inward)


# --- search space -----------------------------------------------------------------------

def test_free_cells_are_the_cells_whose_square_lies_in_the_search_space(pentagon):
    result = entry_path(pentagon, _work_pose(pentagon, 15.0, 10.0, 0.0),
                        EntryExitConfig(grid_m=0.2, u_obstacles=False))
    grid = result.grid
    ny, nx = grid.shape
    rows, cols = np.mgrid[0:ny, 0:nx]
    centres = grid.centres(np.column_stack([rows.ravel(), cols.ravel()]))
    # a cell square lies in the space when its centre is half a diagonal, 0.2/sqrt(2), inside
    inner = grid.space.buffer(-0.2 / math.sqrt(2.0))
    expected = shapely.contains_xy(inner, centres[:, 0], centres[:, 1]).reshape(ny, nx)
    assert np.array_equal(~grid.blocked, expected)
    # the levee is moved in by 0.5 w on every edge but the entrance edge
    entrance = Point(pentagon.entrance.x, pentagon.entrance.y)
    assert grid.space.distance(entrance) == pytest.approx(0.0, abs=1e-9)
    verts = pentagon.vertices
    for k in range(len(verts)):
        if k != pentagon.entrance.edge:
            edge = LineString([verts[k], verts[(k + 1) % len(verts)]])
            assert grid.space.distance(edge) == pytest.approx(1.1, abs=1e-4)  # round caps


def test_config_takes_r_from_the_tractor_and_w_from_the_folded_implement():
    machine = default_machine()
    tractor = dataclasses.replace(machine.tractor, min_turn_radius_m=5.0)
    config = EntryExitConfig(tractor=tractor, implement=machine.implement(HARROW), grid_m=0.2)
    assert (config.implement_width_m, config.min_turn_radius_m, config.grid_m) == (2.4, 5.0, 0.2)


# --- paths on the pentagon --------------------------------------------------------------

def test_u_obstacles_make_the_guide_arrive_along_the_heading(pentagon):
    goal = _work_pose(pentagon, 15.0, 10.0, math.radians(90.0))  # SGDDA 90 deg
    with_u = entry_path(pentagon, goal, COARSE)
    without = entry_path(pentagon, goal, EntryExitConfig(grid_m=0.2, u_obstacles=False))

    def guide_arrival_deg(result):
        last = result.guide[-1] - result.guide[-2]
        return abs(math.degrees(math.remainder(math.atan2(last[1], last[0]) - goal.yaw, math.tau)))

    # the A* polyline: along the buffer track with the U, straight in (turn in place) without
    assert guide_arrival_deg(with_u) == pytest.approx(0.0, abs=1e-9)
    assert guide_arrival_deg(without) > 30.0
    # the drivable paths made from either arrive along the heading, yaw steps of an arc sample
    for result in (with_u, without):
        assert result.arrival_heading_error_rad == pytest.approx(0.0, abs=1e-6)
        assert math.degrees(result.max_turn_rad) < 5.0
        assert check_entry_exit(pentagon, result.route, COARSE) == []


@pytest.mark.parametrize("kind", ["entry", "exit"])
@pytest.mark.parametrize("sgdda_deg", [0.0, 90.0, 180.0, 270.0])
def test_all_waypoints_lie_in_the_search_space(pentagon, kind, sgdda_deg):
    turn = math.radians(sgdda_deg)
    if kind == "entry":
        result = entry_path(pentagon, _work_pose(pentagon, 15.0, 10.0, turn), COARSE)
    else:
        result = exit_path(pentagon, _work_pose(pentagon, 20.0, 15.0, math.pi - turn), COARSE)
    space = result.grid.space.buffer(1e-6)
    assert result.inside
    assert all(space.covers(Point(w.x, w.y)) for w in result.route)
    assert space.covers(LineString(result.route.xy))
    assert result.body_inside and result.min_clearance_m > 0.0
    assert check_entry_exit(pentagon, result.route, COARSE) == []
    assert result.arrival_heading_error_rad == pytest.approx(0.0, abs=1e-6)
    assert result.departure_heading_error_rad == pytest.approx(0.0, abs=1e-6)
    assert result.wp_cns <= 0.2 * result.wp_astar
    assert result.min_radius_m == pytest.approx(COARSE.min_turn_radius_m)


def test_entry_starts_at_the_entrance_facing_into_the_field(pentagon):
    result = entry_path(pentagon, _work_pose(pentagon, 15.0, 10.0, 0.0), COARSE)
    route = result.route
    inward, _ = entrance_poses(pentagon)
    assert (route[0].x, route[0].y) == pytest.approx((pentagon.entrance.x, pentagon.entrance.y))
    assert route[0].heading == pytest.approx(inward.yaw)
    first_step = route.xy[1] - route.xy[0]
    assert math.atan2(first_step[1], first_step[0]) == pytest.approx(inward.yaw)
    # perpendicular to the entrance edge
    edge = pentagon.edge_vectors()[pentagon.entrance.edge]
    assert float(edge @ first_step) == pytest.approx(0.0, abs=1e-9)
    assert {w.kind for w in route} == {SegmentKind.ENTRY}
    assert not any(w.hitch or w.wings or w.reverse for w in route)


def test_exit_ends_at_the_entrance_heading_out(pentagon):
    work_end = _work_pose(pentagon, 20.0, 15.0, math.radians(135.0))
    route = exit_path(pentagon, work_end, COARSE).route
    _, outward = entrance_poses(pentagon)
    assert (route[-1].x, route[-1].y) == pytest.approx((pentagon.entrance.x, pentagon.entrance.y))
    assert route[-1].heading == pytest.approx(outward.yaw)
    last = route.xy[-1] - route.xy[-2]  # the buffer track, one look-ahead long
    assert np.hypot(*last) == pytest.approx(COARSE.lookahead_m)
    assert math.atan2(last[1], last[0]) == pytest.approx(outward.yaw)
    assert (route[0].x, route[0].y) == pytest.approx((work_end.x, work_end.y))
    assert math.remainder(route[0].heading - work_end.yaw, math.tau) == pytest.approx(0.0, abs=1e-9)
    assert {w.kind for w in route} == {SegmentKind.EXIT}


def test_the_rear_axle_drives_along_the_body_yaw_and_turns_are_slow(pentagon):
    result = entry_path(pentagon, _work_pose(pentagon, 15.0, 10.0, math.pi / 2), COARSE)
    route = result.route
    heads = route.headings
    axle = route.xy + 1.6 * np.column_stack([np.cos(heads), np.sin(heads)])  # offset_m ahead
    steps = np.diff(axle, axis=0)
    mean_yaw = heads[:-1] + 0.5 * np.remainder(np.diff(heads) + math.pi, math.tau) - 0.5 * math.pi
    # a chord of a circular arc points along the mean of its end tangents
    off = np.remainder(np.arctan2(steps[:, 1], steps[:, 0]) - mean_yaw + math.pi, math.tau)
    assert off - math.pi == pytest.approx(np.zeros(len(steps)), abs=1e-9)
    # arcs sampled every 0.25 m at R = 4 m: 0.25 / 4 rad = 3.58 deg per step
    assert math.degrees(result.max_turn_rad) == pytest.approx(math.degrees(0.25 / 4.0), abs=0.05)
    speeds = route.column("speed_mps")
    assert set(np.round(speeds, 9)) == {round(1.0 * KMH, 9), round(4.0 * KMH, 9)}
    assert speeds[-1] == pytest.approx(COARSE.turn_speed_mps)  # the buffer track
    assert speeds[1] == pytest.approx(COARSE.turn_speed_mps)  # leaving the gap


def test_complete_route_wraps_the_coverage_route_in_entry_and_exit(pentagon):
    track = _work_pose(pentagon, 15.0, 10.0, -math.pi / 2)  # along the entrance edge
    end = track.xy + 20.0 * track.direction
    coverage = Route((
        Waypoint(x=track.x, y=track.y, heading=track.yaw, kind=SegmentKind.INNER_TRACK, hitch=True),
        Waypoint(x=end[0], y=end[1], heading=track.yaw, kind=SegmentKind.INNER_TRACK, hitch=True),
    ), {"operation": "tillage"})
    route = complete_route(pentagon, coverage, COARSE)
    kinds = [w.kind for w in route]
    assert kinds[0] is SegmentKind.ENTRY and kinds[-1] is SegmentKind.EXIT
    assert kinds.count(SegmentKind.INNER_TRACK) == 1  # the shared joint is the entry's
    entrance = (pentagon.entrance.x, pentagon.entrance.y)
    assert (route[0].x, route[0].y) == pytest.approx(entrance)
    assert (route[-1].x, route[-1].y) == pytest.approx(entrance)
    joint = kinds.index(SegmentKind.INNER_TRACK) - 1
    assert (route[joint].x, route[joint].y) == pytest.approx((track.x, track.y))
    assert route.info["operation"] == "tillage"
    assert route.info["entry"]["wp_astar"] > 0 and route.info["exit"]["wp_astar"] > 0
    assert all(route.info[path][end] for path in ("entry", "exit")
               for end in ("u_at_start", "u_at_goal"))
    predicted = route.predicted()["distance_m"]
    assert predicted["inner_track"] == pytest.approx(20.0)
    assert predicted["entry_exit"] == pytest.approx(
        route.info["entry"]["length_m"] + route.info["exit"]["length_m"], abs=2e-3)
    # the info the service and the CLI report carries the entry and exit too
    assert route.info["predicted_distance_m"]["entry_exit"] == pytest.approx(
        predicted["entry_exit"], abs=1e-3)
    assert route.info["predicted_time_s"]["total"] > route.info["predicted_time_s"]["inner_work"]


# --- errors ----------------------------------------------------------------------------

NARROW = rectangle(60.0, 7.0, entrance=(30, 0), name="narrow")
"""7 m wide: the 8 m turning circles of the U obstacles do not fit."""
DUMBBELL = Field.from_vertices(
    [(0, 0), (20, 0), (20, 9.25), (25, 9.25), (25, 0), (45, 0), (45, 20), (25, 20),
     (25, 10.75), (20, 10.75), (20, 20), (0, 20)],
    entrance=(10, 0), name="dumbbell",
)
"""Two lobes joined by a 1.5 m neck, narrower than the 2.2 m implement."""
SQUARE = rectangle(30.0, 30.0, name="square")


def test_a_field_without_entrance_is_refused():
    with pytest.raises(FieldError, match="field 'square' has no entrance"):
        entry_path(SQUARE, Pose2D(15.0, 15.0, 0.0), COARSE)


@pytest.mark.parametrize(("entrance", "message"), [
    (Entrance(15.0, 5.0, 0), r"entrance \(15.00, 5.00\) is 5.00 m from edge 0"),
    (Entrance(15.0, 0.0, 2), r"entrance \(15.00, 0.00\) is 30.00 m from edge 2"),
    (Entrance(15.0, 0.0, 7), "entrance edge 7 does not exist"),
])
def test_an_entrance_off_the_levee_is_refused(entrance, message):
    field = dataclasses.replace(SQUARE, entrance=entrance)
    with pytest.raises(FieldError, match=message):
        exit_path(field, Pose2D(15.0, 15.0, 0.0), COARSE)


@pytest.mark.parametrize("u_obstacles", [True, False])
def test_an_unreachable_goal_is_refused(u_obstacles):
    config = EntryExitConfig(grid_m=0.2, u_obstacles=u_obstacles)
    with pytest.raises(PlanningError, match=r"goal \(35.00, 10.00\) is unreachable .* inside the "
                                            "search space"):
        entry_path(DUMBBELL, Pose2D(35.0, 10.0, math.pi / 2), config)


def test_a_goal_outside_the_search_space_is_refused():
    with pytest.raises(PlanningError, match=r"goal \(10.00, 19.50\) lies outside the search space"):
        entry_path(DUMBBELL, Pose2D(10.0, 19.5, 0.0), COARSE)


@pytest.mark.parametrize(("goal", "message"), [
    # heading -y: the buffer track would start 6.5 m up, beyond the search space's 5.9 m
    (Pose2D(45.0, 3.5, -math.pi / 2), r"buffer track at the goal \(45.00, 3.50\) leaves"),
    # heading +x fits its buffer track, but no way round the 8 m circles in 5.9 m
    (Pose2D(45.0, 3.0, 0.0), r"unreachable from start .* around them \(R = 4 m"),
])
def test_a_field_too_narrow_for_the_u_obstacles_is_refused(goal, message):
    with pytest.raises(TooNarrowError, match="too narrow for the U-shaped obstacles.*" + message):
        entry_path(NARROW, goal, COARSE)
    # without them A* finds a polyline, but no tractor turns round in 7 m with R = 4 m
    with pytest.raises(PlanningError, match=r"no drivable path from \(30.00, 0.00\) to "):
        entry_path(NARROW, goal, EntryExitConfig(grid_m=0.2, u_obstacles=False))


def test_complete_route_plans_without_u_only_when_asked_and_never_undrivable():
    coverage = Route((
        Waypoint(x=20.0, y=3.0, heading=0.0, kind=SegmentKind.INNER_TRACK, hitch=True),
        Waypoint(x=40.0, y=3.0, heading=0.0, kind=SegmentKind.INNER_TRACK, hitch=True),
    ))
    with pytest.raises(TooNarrowError, match="too narrow for the U-shaped obstacles"):
        complete_route(NARROW, coverage, COARSE)
    # without the U (the entrance's blocks the 7 m field too) the polyline exists, but the
    # entrance faces north and the track runs east: no R = 4 m turn fits in 7 m
    with pytest.raises(PlanningError, match=r"no drivable path .* R = 4 m"):
        complete_route(NARROW, coverage, COARSE, without_u_if_too_narrow=True)


def test_complete_route_keeps_the_entrance_u_when_only_the_work_end_is_too_narrow(pentagon):
    # the work route ends 2.5 m from edge 1 heading at it: no room for a buffer track there
    a, b = pentagon.vertices[1], pentagon.vertices[2]
    along = (b - a) / np.hypot(*(b - a))
    inward = np.array([-along[1], along[0]])
    end = 0.5 * (a + b) + 2.5 * inward
    start = end + 20.0 * inward
    heading = math.atan2(-inward[1], -inward[0])
    coverage = Route((
        Waypoint(x=start[0], y=start[1], heading=heading, kind=SegmentKind.INNER_TRACK),
        Waypoint(x=end[0], y=end[1], heading=heading, kind=SegmentKind.INNER_TRACK),
    ))
    with pytest.raises(TooNarrowError, match=r"buffer track at the start .* leaves"):
        complete_route(pentagon, coverage, COARSE)
    route = complete_route(pentagon, coverage, COARSE, without_u_if_too_narrow=True)
    assert (route.info["entry"]["u_at_start"], route.info["entry"]["u_at_goal"]) == (True, True)
    exit_info = route.info["exit"]
    assert (exit_info["u_at_start"], exit_info["u_at_goal"]) == (False, True)
    assert exit_info["arrival_heading_err_deg"] == pytest.approx(0.0, abs=1e-6)
    assert exit_info["inside"]


def test_a_pose_inside_the_other_ends_u_obstacle_is_too_narrow(pentagon):
    # 4 m along and 3 m in: the centre of the entrance's turning circle on that side
    inside_circle = _work_pose(pentagon, 4.0, 3.0, 0.0)
    with pytest.raises(TooNarrowError, match=r"obstacle at the other end covers the goal"):
        entry_path(pentagon, inside_circle, COARSE, u_at_work=False)


def test_plan_path_refuses_a_kind_other_than_entry_or_exit(pentagon):
    inward, _ = entrance_poses(pentagon)
    with pytest.raises(ConfigError, match="ENTRY or EXIT"):
        plan_path(pentagon, inward, inward, COARSE, kind=SegmentKind.INNER_TRACK)


@pytest.mark.parametrize(("options", "message"), [
    ({"grid_m": 0.0}, "grid_m must be a positive number, got 0.0"),
    ({"grid_m": 1.0}, "grid_m 1.0 m is too coarse"),
    ({"turn_speed_mps": 2.0, "speed_mps": 1.0}, "turn_speed_mps 2.0 exceeds speed_mps 1.0"),
    ({"lbo_m": 3.0}, "lbo_m 3.0 must be below lookahead_m 3.0"),
    ({"entrance_gap_m": 1.5}, "entrance_gap_m 1.5 is narrower than the tractor or the folded "
                              "implement"),
    ({"max_reverse_m": -1.0}, "max_reverse_m must be >= 0"),
    ({"levee_margin_m": 1.1}, r"levee_margin_m 1.1 must lie in \[0, 0.5 w = 1.1\)"),
])
def test_impossible_configs_are_refused(options, message):
    with pytest.raises(ConfigError, match=message):
        EntryExitConfig(**options)


@pytest.mark.parametrize(("keep_entrance_edge", "off_by_half_width"), [
    (True, False),  # the dissertation's space: the straight runs along the levee from the gap
    (False, True),  # the gate only: 0.5 w off the entrance edge once out of the gate
])
def test_a_gate_only_search_space_keeps_guides_off_the_entrance_edge(
    pentagon, keep_entrance_edge, off_by_half_width
):
    config = EntryExitConfig(grid_m=0.2, u_obstacles=False, keep_entrance_edge=keep_entrance_edge)
    work_start = _work_pose(pentagon, 30.0, 1.5, -math.pi / 2)  # along the edge, 1.5 m in
    result = entry_path(pentagon, work_start, config)
    assert result.inside
    k = pentagon.entrance.edge
    edge = LineString(pentagon.vertices[k:k + 2])
    # the path once farther than one implement width (the gate's size) from the entrance
    out_of_gate = LineString(result.guide).difference(
        Point(pentagon.entrance.x, pentagon.entrance.y).buffer(config.implement_width_m))
    half = 0.5 * config.implement_width_m
    assert (out_of_gate.distance(edge) >= half - 1e-6) is off_by_half_width


def test_the_bench_rows_carry_the_output_contract():
    parser = argparse.ArgumentParser()
    bench.add_arguments(parser)
    rows = bench.run(parser.parse_args(["--grid-m", "0.25", "--sgdda-step-deg", "180"]))
    assert [(r["path"], r["sgdda_deg"], r["u_obstacles"]) for r in rows] == [
        ("entry", 0.0, True), ("exit", 0.0, True), ("entry", 180.0, True), ("exit", 180.0, True),
        ("entry", 0.0, False), ("exit", 0.0, False), ("entry", 180.0, False),
        ("exit", 180.0, False),
    ]
    contract = {"sgdda_deg", "u_obstacles", "ms", "wp_astar", "wp_lops", "wp_cns", "length_m",
                "arrival_heading_err_deg", "min_clearance_m", "ok", "drive_ms", "wp_final"}
    assert all(contract <= set(r) for r in rows)
    assert all(r["ok"] for r in rows)
    assert all(r["arrival_heading_err_deg"] <= 5.0 for r in rows)
    assert all(r["min_clearance_m"] > 0.0 and r["body_inside"] for r in rows)
    assert all(0.0 < r["drive_ms"] <= r["ms"] and r["wp_final"] > r["wp_cns"] for r in rows)


# --- the complete route on the reference fields ----------------------------------------------

TILLAGE_FIELDS = ("triangle", "quadrilateral", "pentagon", "rectangle", "field_test")
"""Reference fields with an entrance whose tillage route starts on an inner track. Left
out: ten_ha (its A* takes seconds; the same checks pass there) and trapezoid, whose
headland-only route starts on the outermost pass, as every puddling route does: see
`test_a_complete_route_that_starts_on_the_outermost_pass_keeps_the_body_inside`."""


@pytest.fixture(scope="module", params=TILLAGE_FIELDS)
def tilled(request) -> tuple[Field, Route, Route, EntryExitConfig]:
    field = reference_field(request.param)
    plan = PlanRequest()
    coverage = plan_tillage(field, plan.tillage_config(default_machine()))
    config = dataclasses.replace(plan.entry_exit_config(default_machine()), grid_m=0.2)
    return field, coverage, complete_route(field, coverage, config,
                                           without_u_if_too_narrow=True), config


def test_every_reference_field_gets_an_entry_and_exit_a_tractor_can_drive(tilled):
    field, _, route, config = tilled
    assert check_entry_exit(field, route, config) == []
    _, outward = entrance_poses(field)
    assert (route[0].x, route[0].y) == pytest.approx((field.entrance.x, field.entrance.y))
    assert (route[-1].x, route[-1].y) == pytest.approx((field.entrance.x, field.entrance.y))
    assert math.remainder(route[-1].heading - outward.yaw, math.tau) == pytest.approx(0.0)
    for path in ("entry", "exit"):
        info = route.info[path]
        assert info["body_inside"] and info["inside"] and info["min_clearance_m"] >= 0.0
        assert info["arrival_heading_err_deg"] <= 5.0
        assert info["max_turn_deg"] <= 5.0


def test_the_shared_route_diagnostics_find_nothing_on_entry_and_exit_but_at_the_entrance(tilled):
    field, _, route, config = tilled
    zone = rig_reach_m(config.tractor, config.implement)
    entrance = np.array([field.entrance.x, field.entrance.y])
    for problem in check_route(field, route, config.tractor, config.implement):
        if route[problem.index].kind in (SegmentKind.ENTRY, SegmentKind.EXIT):
            # on the levee at the gap, or an outline through it while driving a step there
            assert problem.check in ("inside_operating_limit", "tractor_outline",
                                     "implement_outline"), problem.message
            near = [np.hypot(*(route.xy[i] - entrance)) for i in (problem.index - 1,
                                                                   problem.index)]
            assert min(near) < zone, problem.message


def test_the_coverage_route_inside_the_complete_route_is_unchanged(tilled):
    _, coverage, route, _ = tilled
    n_entry = sum(w.kind is SegmentKind.ENTRY for w in route)
    joint = route[n_entry - 1]  # the entry's last waypoint stands for the coverage's first
    start = coverage[0]
    assert (joint.x, joint.y, joint.heading) == pytest.approx((start.x, start.y, start.heading))
    middle = route.waypoints[n_entry:n_entry + len(coverage) - 1]
    assert middle == coverage.waypoints[1:]
    assert all(w.kind is SegmentKind.EXIT for w in route.waypoints[n_entry + len(coverage) - 1:])


def test_the_exit_reverses_out_of_a_headland_pass_that_ends_facing_the_levee(tilled):
    _, coverage, route, _ = tilled
    # the last pass ends with the tractor's front about 0.1 m short of the levee
    assert route.info["exit"]["reverse_m"] > 0.0
    first_exit = route.waypoints.index(coverage[-1]) + 1
    assert route[first_exit].reverse and route[first_exit].kind is SegmentKind.EXIT


# --- the check itself ------------------------------------------------------------------------

def test_check_entry_exit_flags_a_polyline_corner_and_a_body_across_the_levee(pentagon):
    entrance, along, into = _frame(pentagon)
    corner, turned = entrance + 10.0 * into, entrance + 10.0 * into + 10.0 * along
    yaw_in, yaw_along = math.atan2(into[1], into[0]), math.atan2(along[1], along[0])
    entry = Route(tuple(Waypoint(x=x, y=y, heading=h, kind=SegmentKind.ENTRY) for (x, y), h in
                        ((entrance, yaw_in), (corner, yaw_in), (turned, yaw_along))))
    problems = check_entry_exit(pentagon, entry, COARSE)
    assert any("body yaw jumps 90.0 deg at waypoint 2" in p for p in problems)
    # the rear axle goes from corner + 1.6 in to turned + 1.6 along, i.e. 11.6 along and
    # -1.6 in: 45 + atan(1.6 / 11.6) = 52.9 deg off the mean of the two yaws
    assert any("rear axle moves 52.9 deg off the body yaw into waypoint 2" in p for p in problems)
    # 2 m from edge 1 and heading at it: the tractor's front reaches 2.5 m beyond the levee
    a, b = pentagon.vertices[1], pentagon.vertices[2]
    inward = np.array([-(b - a)[1], (b - a)[0]]) / np.hypot(*(b - a))
    yaw = math.atan2(-inward[1], -inward[0])
    far, near = 0.5 * (a + b) + 8.0 * inward, 0.5 * (a + b) + 2.0 * inward
    exit_route = Route(tuple(Waypoint(x=x, y=y, heading=yaw, kind=SegmentKind.EXIT)
                             for x, y in (far, near)))
    problems = check_entry_exit(pentagon, exit_route, COARSE)
    assert problems and all("outline crosses the levee" in p for p in problems)


def test_an_entry_onto_a_line_at_half_the_implement_width_is_reported_not_hidden(pentagon):
    # 0.5 w = 1.1 m off edge 1, heading along it: turning onto that line with R = 4 m swings
    # the tractor's outer front corner (2.9 m ahead, 1.0 m out) about 0.78 m past the line,
    # so 0.68 m across the levee; even the widest overshoot arc (16 R) swings it 0.065 m,
    # more than the 0.05 m left between the tractor's side and the levee margin there
    a, b = pentagon.vertices[1], pentagon.vertices[2]
    along = (b - a) / np.hypot(*(b - a))
    inward = np.array([-along[1], along[0]])
    x, y = 0.5 * (a + b) + 1.1 * inward
    result = entry_path(pentagon, Pose2D(x, y, math.atan2(along[1], along[0])), COARSE,
                        u_at_work=False)  # no room for a U there either
    assert result.inside and not result.body_inside
    assert result.min_clearance_m < -0.3
    problems = check_entry_exit(pentagon, result.route, COARSE)
    assert problems and all("outline crosses the levee" in p for p in problems)


# --- the complete route of issue 5 judged by the tillage diagnostics ----------------------

@pytest.mark.parametrize(
    "name", ["triangle", "quadrilateral", "pentagon", "rectangle", "field_test"]
)
def test_a_complete_tillage_route_passes_the_tillage_diagnostics_and_coverage(name):
    field = reference_field(name)
    request = PlanRequest(entry_exit=True)
    route = plan(field, request)
    kinds = [w.kind for w in route.waypoints]
    assert kinds[0] is SegmentKind.ENTRY and kinds[-1] is SegmentKind.EXIT
    machine = default_machine()
    implement = request.route_implement(machine)
    assert_route_drivable(field, route, machine.tractor, implement)
    # 98.5 %: the closed loop's levee clearance (PlanRequest)
    assert_covers(field, route, implement, at_least_pct=98.5)


@pytest.mark.parametrize("name, operation", [
    ("pentagon", "puddling"), ("quadrilateral", "puddling"), ("rectangle", "puddling"),
    ("field_test", "puddling"), ("triangle", "puddling"), ("trapezoid", "tillage"),
])
def test_a_complete_route_that_starts_on_the_outermost_pass_keeps_the_body_inside(
        name, operation):
    # the start is 1.2-1.25 m off the levee: the entry overshoots along the pass on a wide
    # arc and reverses straight back onto the start
    field = reference_field(name)
    request = PlanRequest(operation=operation, entry_exit=True)
    route = plan(field, request)
    machine = default_machine()
    assert_route_drivable(field, route, machine.tractor, request.route_implement(machine))
    assert check_entry_exit(field, route, request.entry_exit_config(machine)) == []
    entry = route.info["entry"]
    assert entry["body_inside"] and entry["min_clearance_m"] >= 0.0 and entry["reverse_m"] > 0.0
    n_entry = sum(w.kind is SegmentKind.ENTRY for w in route)
    arrival, start = route[n_entry - 1], route[n_entry]
    assert arrival.reverse and not start.reverse
    assert (arrival.x, arrival.y, arrival.heading) == pytest.approx((start.x, start.y,
                                                                     start.heading))


def test_puddling_entry_and_exit_are_checked_for_the_rotary_and_the_harrow_behind_it():
    machine = default_machine()
    config = PlanRequest(operation=Operation.PUDDLING).entry_exit_config(machine)
    rotary, harrow = machine.implement(ROTARY), machine.implement(HARROW)
    assert config.rig == (rotary, harrow)
    field = reference_field("field_test")
    rig = Rig(field, field.boundary, config)
    assert len(rig.corners) == 12  # tractor, rotary, harrow
    assert rig.zone_m == rig_reach_m(machine.tractor, harrow) > rig_reach_m(machine.tractor,
                                                                           rotary)
    # a pose whose harrow alone reaches over the levee is not free
    far = rig.corners[:, 0].min()  # rear edge of the harrow, rear-axle frame
    edge = field.boundary.exterior
    x0, y0 = edge.coords[0]
    x1, y1 = edge.coords[1]
    heading = math.atan2(y1 - y0, x1 - x0)
    inward = np.array([-math.sin(heading), math.cos(heading)])
    mid = 0.5 * (np.array([x0, y0]) + np.array([x1, y1]))
    # backed up square to the edge, the harrow's rear edge 2 cm over the levee
    yaw = math.atan2(inward[1], inward[0])
    axle = mid + (-far - 0.02) * inward
    assert not rig.free(np.array([[*axle, yaw]]), body=True)
    tillage = dataclasses.replace(config, towed=None)
    assert Rig(field, field.boundary, tillage).free(np.array([[*axle, yaw]]), body=True)
