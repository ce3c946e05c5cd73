"""The puddling and leveling planner (paddy.planning.puddling, dissertation ch. 4, Fig. 30)."""

from __future__ import annotations

import functools
import itertools
import json
import math
from dataclasses import replace

import numpy as np
import pytest
import shapely
from builders import notched, rectangle

from paddy.cli import main
from paddy.errors import ConfigError, PlanningError
from paddy.field import Field, reference_field
from paddy.machine import ROTARY, default_machine
from paddy.planning.diagnostics import check_route, entrance_zone
from paddy.planning.puddling import (
    PuddlingConfig,
    harrow_clearance_m,
    plan_puddling,
    route_traffic,
    sequence_problem,
    traffic_rasters,
)
from paddy.planning.request import Operation, PlanRequest, plan
from paddy.planning.sequence.patterns import Gathering, gathering_tracks
from paddy.planning.tillage import TillageConfig, TurnPattern
from paddy.rig import densified_poses
from paddy.route import Route, SegmentKind


@pytest.fixture(scope="module")
def field_test() -> Field:
    return reference_field("field_test")


@pytest.fixture(scope="module")
def route():
    return planned("field_test", "planner")[0]


def runs(route) -> list[tuple[SegmentKind, bool]]:
    """(segment kind, wings) of each run of equal waypoints, in route order."""
    out: list[tuple[SegmentKind, bool]] = []
    for w in route.waypoints[1:]:
        key = (w.kind, w.wings)
        if not out or out[-1] != key:
            out.append(key)
    return out


# --- the four stages -------------------------------------------------------------------------


def test_route_starts_with_the_outermost_round_wings_folded(route):
    first = runs(route)[:8]
    assert first[0] == (SegmentKind.HEADLAND_PASS, False)
    # a rectangle: four outermost passes joined by corner turns, a clean-up pass in each
    # corner the planner cleans up, then connection path 1
    kinds = [k for k, _ in runs(route)]
    outermost = kinds[: kinds.index(SegmentKind.INNER_TRACK)].count(SegmentKind.HEADLAND_PASS)
    assert outermost == 4 + route.info["corner_cleanups"]
    assert kinds[kinds.index(SegmentKind.INNER_TRACK) - 1] is SegmentKind.CONNECTION


def test_odd_tracks_are_worked_folded_and_even_tracks_unfolded(route):
    order = route.info["order"]
    n_odd = math.ceil(len(order) / 2)
    assert all(t % 2 == 1 for t in order[:n_odd]) and all(t % 2 == 0 for t in order[n_odd:])
    tracks = [wings for kind, wings in runs(route) if kind is SegmentKind.INNER_TRACK]
    assert tracks == [False] * n_odd + [True] * (len(order) - n_odd)


def test_route_ends_with_the_remaining_rounds_wings_unfolded(field_test, route):
    kinds_wings = runs(route)
    last_track = max(i for i, (k, _) in enumerate(kinds_wings) if k is SegmentKind.INNER_TRACK)
    tail = kinds_wings[last_track + 1:]
    # the remaining rounds are worked with the wings out ...
    assert all(wings for kind, wings in tail if kind is SegmentKind.HEADLAND_PASS)
    # ... which fold in the hitch-up manoeuvres and never open within half their span
    # (2.82 m) of the levee, where they would reach over it
    waypoints = route.waypoints
    after = [k for k, w in enumerate(waypoints) if w.kind is SegmentKind.INNER_TRACK][-1]
    manoeuvre = [
        w for k, w in enumerate(waypoints[after + 1:-1], start=after + 1)
        if not w.hitch and not waypoints[k + 1].hitch
    ]
    assert manoeuvre and not any(w.wings for w in manoeuvre)
    room = field_test.inset(0.5 * PuddlingConfig().harrow.working_width(True) - 1e-6)
    opened = np.array([(w.x, w.y) for w in waypoints if w.wings])
    assert shapely.contains_xy(room, opened[:, 0], opened[:, 1]).all()
    # n_h - 1 rounds of four passes after connection path 2
    passes = sum(k is SegmentKind.HEADLAND_PASS for k, _ in tail)
    assert passes == 4 * (route.info["n_h"] - 1)
    assert tail[0][0] is SegmentKind.CONNECTION


def test_every_headland_turn_is_a_forward_c_turn_between_distant_tracks(route):
    turns = [w for w in route.waypoints if w.kind is SegmentKind.HEADLAND_TURN]
    assert turns and not any(w.reverse for w in turns)
    assert route.info["infeasible_transitions"] == 0


def test_route_passes_the_tillage_diagnostics(field_test, route):
    config = PuddlingConfig()
    # the harrow behind the rotary judged with its wings as the route sets them
    assert check_route(field_test, route, config.geometry.tractor, config.geometry.implement,
                       towed=config.harrow) == []


def test_ideal_following_covers_the_field_and_nothing_outside(field_test, route):
    traffic = {k: r.report() for k, r in route_traffic(field_test, route, PuddlingConfig()).items()}
    assert traffic["puddling"].covered_pct >= 98.5
    assert traffic["leveling"].covered_pct >= 99.5
    assert traffic["puddling"].outside_m2 == 0.0
    assert traffic["leveling"].outside_m2 == 0.0
    # one puddling pass; the leveling passes overlap by design (odd swaths twice): most of
    # the field is leveled at least twice, little of it puddled twice
    def twice_pct(report) -> float:
        twice = sum(area for level, area in report.histogram.items() if level >= 2)
        return 100.0 * twice / report.field_area_m2

    assert twice_pct(traffic["leveling"]) > 50.0 > 10.0 > twice_pct(traffic["puddling"])
    assert traffic["puddling"].max_intensity >= 1


PUDDLED_FIELDS = ("triangle", "quadrilateral", "pentagon", "rectangle", "field_test")
"""The reference fields puddling plans on (the trapezoid leaves no inner track)."""


@functools.cache
def planned(name: str, source: str) -> tuple[Route, PuddlingConfig]:
    """The puddling route of a reference field and the config it was planned with: the
    planner's defaults ("planner") or `paddy plan`'s, entry and exit included ("cli")."""
    field = reference_field(name)
    if source == "planner":
        return plan_puddling(field, PuddlingConfig()), PuddlingConfig()
    request = PlanRequest(operation=Operation.PUDDLING, entry_exit=True)
    return plan(field, request), request.puddling_config(default_machine())


def rig_crossings(field: Field, route: Route, config: PuddlingConfig) -> list[tuple[int, float]]:
    """(waypoint, depth m) of every pose, the waypoints and steps of at most 0.1 m between
    them, at which a corner of the rig on the hitch is beyond the levee: the tractor body,
    the rotary (whose centre the route's x/y is) and the harrow behind it with its wings as
    the route's `wings` column sets them for the step. The entry and exit paths' poses in
    the gap of the entrance do not count."""
    tractor, rotary, harrow = config.geometry.tractor, config.geometry.implement, config.harrow
    poses, owner = densified_poses(route)
    wings = route.column("wings").astype(bool)[owner]
    local = np.concatenate([
        np.broadcast_to(tractor.outline(0.0, 0.0, 0.0), (len(poses), 4, 2)),
        np.broadcast_to(rotary.outline(-rotary.offset_m, 0.0, 0.0), (len(poses), 4, 2)),
        np.where(wings[:, None, None], harrow.outline(-harrow.offset_m, 0.0, 0.0, wings=True),
                 harrow.outline(-harrow.offset_m, 0.0, 0.0)),
    ], axis=1)
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    axle_x, axle_y = poses[:, :1] + rotary.offset_m * c, poses[:, 1:2] + rotary.offset_m * s
    xs = axle_x + c * local[..., 0] - s * local[..., 1]
    ys = axle_y + s * local[..., 0] + c * local[..., 1]
    outside = ~shapely.contains_xy(field.boundary, xs, ys)
    depth = np.zeros(xs.shape)
    depth[outside] = shapely.distance(
        field.boundary.exterior, shapely.points(xs[outside], ys[outside])
    )
    in_gap = entrance_zone(field, route, tractor, harrow)
    worst = np.where(in_gap[owner] | in_gap[np.maximum(owner - 1, 0)], 0.0, depth.max(axis=1))
    return [(int(owner[p]), float(worst[p])) for p in np.flatnonzero(worst > 0.0)]


@pytest.mark.parametrize("source", ["planner", "cli"])
@pytest.mark.parametrize("name", PUDDLED_FIELDS)
def test_the_whole_rig_on_the_hitch_stays_inside_the_levee(name, source):
    field = reference_field(name)
    routed, config = planned(name, source)
    crossings = rig_crossings(field, routed, config)
    assert not crossings, (
        f"{len(crossings)} poses cross the levee, by up to "
        f"{1000 * max(d for _, d in crossings):.1f} mm (waypoints {crossings[:5]} ...)"
    )
    assert check_route(field, routed, config.geometry.tractor, config.geometry.implement,
                       towed=config.harrow) == []


# field_test: the module's `route` (tests above); the triangle's acute corners keep the
# harrow farther out than the clean-ups make up for (99.4 % leveled)
@pytest.mark.parametrize("name", ["pentagon", "quadrilateral", "rectangle"])
def test_every_reference_field_is_puddled_and_leveled_to_target(name):
    field = reference_field(name)
    routed, config = planned(name, "planner")
    traffic = {k: r.report() for k, r in route_traffic(field, routed, config).items()}
    assert traffic["leveling"].covered_pct >= config.leveling_target_pct == 99.5
    assert traffic["puddling"].covered_pct >= 98.5
    assert traffic["leveling"].outside_m2 == traffic["puddling"].outside_m2 == 0.0
    assert routed.info["infeasible_transitions"] == 0


def outermost_pass_runs(route) -> list[tuple[int, int]]:
    """(first, last) waypoint indices of each run of headland-pass waypoints before the
    first inner track."""
    kinds = [w.kind for w in route.waypoints]
    stage1 = kinds[: kinds.index(SegmentKind.INNER_TRACK)]
    worked = [k for k, kind in enumerate(stage1) if kind is SegmentKind.HEADLAND_PASS]
    firsts = [k for k in worked if k - 1 not in worked]
    lasts = [k for k in worked if k + 1 not in worked]
    return list(zip(firsts, lasts, strict=True))


def test_corner_cleanup_reverses_into_the_corner_and_works_back_over_the_notch(
    field_test, route
):
    config = PuddlingConfig()
    points = route.waypoints

    def xy(k: int) -> np.ndarray:
        return np.array([points[k].x, points[k].y])

    # a clean-up pass runs back along the pass before it (the field is counter-clockwise:
    # the left normal points into it)
    pairs = [
        (done, cleanup) for done, cleanup in itertools.pairwise(outermost_pass_runs(route))
        if math.cos(points[cleanup[0]].heading - points[done[0]].heading) < -0.99
    ]
    # the default target cleans every corner the outermost round passes here (three: the
    # fourth is where connection path 1 leaves it)
    assert len(pairs) == route.info["corner_cleanups"] == 3
    half = 0.5 * config.geometry.implement.width_m
    behind = config.harrow.offset_m - config.geometry.implement.offset_m
    for (first, last), (start, end) in pairs:
        heading = points[first].heading
        u, normal = np.array([math.cos(heading), math.sin(heading)]), np.array(
            [-math.sin(heading), math.cos(heading)])
        # on the pass's line, or moved in a little where the rig's turn needs it
        assert -1e-6 < (xy(start) - xy(first)) @ normal < 0.1
        # it reverses into the corner (waypoint start - 1), its implement centre to 0.5 w
        # of the levee ahead ...
        assert points[start - 1].reverse and not points[start].reverse
        gap = shapely.distance(shapely.Point(*xy(start - 1)), field_test.boundary.exterior)
        assert half - 1e-6 <= gap < half + 0.05
        # ... and works back out of it past where that pass stopped: the harrow, 0.1 m
        # behind the rotary, ends its clean-up swath on the pass's swath
        assert (xy(last) - xy(end)) @ u >= 2.0 * behind - 1e-6


def test_the_planner_cleans_up_the_fewest_corners_that_reach_the_leveling_target(
    field_test, route
):
    plans = {
        target: plan_puddling(field_test, PuddlingConfig(leveling_target_pct=target))
        for target in (None, 99.4)
    }
    plans[99.5] = route  # the default target
    leveling = {
        target: route_traffic(field_test, routed, PuddlingConfig())["leveling"].report()
        for target, routed in plans.items()
    }
    cleanups = {target: routed.info["corner_cleanups"] for target, routed in plans.items()}
    # without clean-ups the corner notches leave it short of 99.4 %
    assert cleanups[None] == 0 and leveling[None].covered_pct < 99.4
    # two clean-ups reach 99.4 % (one does not); 99.5 % takes every corner the outermost
    # round passes (three)
    assert cleanups[99.4] == 2 and leveling[99.4].covered_pct >= 99.4
    assert cleanups[99.5] == 3 and leveling[99.5].covered_pct >= 99.5
    # every clean-up costs travel
    travel = {t: r.info["predicted_distance_m"]["total"] for t, r in plans.items()}
    assert travel[None] < travel[99.4] < travel[99.5]


def test_outermost_offset_keeps_the_wider_folded_harrow_inside():
    # 0.5 (2.4 - 2.2) + 0.01 margin beats the 0.05 levee clearance
    assert harrow_clearance_m(PuddlingConfig()) == pytest.approx(0.11)


def test_gathering_sequence_gives_the_gathering_order(field_test):
    config = PuddlingConfig(orderer=Gathering())
    routed = plan_puddling(field_test, config)
    problem = sequence_problem(field_test, config, routed.info["n_h"])
    expected = [t + 1 for block in problem.blocks for t in gathering_tracks(block)]
    assert routed.info["order"] == expected
    assert routed.info["sequence"] == "gathering"


# --- traffic rasters ---------------------------------------------------------------------------


def test_traffic_rasters_sweep_the_rotary_and_the_harrow_by_its_wings():
    field = rectangle(40.0, 20.0)
    xy = np.column_stack([np.linspace(5.0, 35.0, 31), np.full(31, 10.0)])
    wings = np.arange(31) > 15  # unfolded over the second half
    rasters = traffic_rasters(field, xy, np.zeros(31), np.ones(31, bool), wings,
                              config=PuddlingConfig())
    puddled = rasters["puddling"].report().covered_m2
    leveled = rasters["leveling"].report().covered_m2
    assert puddled == pytest.approx(30.0 * 2.2, rel=0.01)
    # 15 m folded (2.4 m) + 15 m unfolded (5.64 m): the width changes over the middle step
    assert leveled == pytest.approx(15.0 * 2.4 + 15.0 * 5.64, rel=0.03)


# --- errors ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"geometry": TillageConfig(headland_passes=1)}, "headland_passes >= 2"),
        ({"geometry": TillageConfig(pattern=TurnPattern.X)}, "C turns"),
        ({"harrow": replace(default_machine().implement(ROTARY), name="plank")},
         "'plank' has no wings"),
        ({"start_weight": -1.0}, "w1 -1.0"),
        ({"leveling_target_pct": 0.0}, "leveling_target_pct 0.0"),
    ],
)
def test_impossible_configs_are_refused(options, message):
    with pytest.raises(ConfigError, match=message):
        PuddlingConfig(**options)


def test_concave_field_is_refused_by_name():
    with pytest.raises(PlanningError, match="'ell' is concave"):
        plan_puddling(notched(name="ell"), PuddlingConfig())


# --- CLI -----------------------------------------------------------------------------------


def test_plan_cli_writes_the_traffic_maps_and_their_figures(tmp_path):
    from paddy.field import __file__ as field_module

    path = f"{field_module.rsplit('/', 1)[0]}/data/field_test.txt"
    # the planner's own levee gaps, as in the other tests here (the CLI default keeps the
    # wider clearance the closed loop needs)
    code = main(["plan", path, "--operation", "puddling", "--sequence", "gathering",
                 "--levee-clearance", "0.05", "--levee-margin", "0.01", "--out", str(tmp_path)])
    assert code == 0
    for name in ("route.csv", "summary.json", "traffic_puddling.png", "traffic_leveling.png"):
        assert (tmp_path / name).stat().st_size > 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["operation"] == "puddling" and summary["sequence"] == "gathering"
    assert summary["traffic"]["puddling"]["covered_pct"] >= 98.5
    header, *rows, end = (tmp_path / "route.csv").read_text().splitlines()
    assert end == f"# end rows={len(rows)}"
    wings = header.split(",").index("wings")
    assert {row.split(",")[wings] for row in rows} == {"0", "1"}
