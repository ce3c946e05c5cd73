"""The tillage planner on the reference fields: diagnostics, coverage, radii, continuity."""

import functools
import json
import math
from dataclasses import replace

import numpy as np
import pytest
from builders import notched, rectangle
from checkers import (
    assert_covers,
    assert_joined,
    assert_rear_axle_arcs_at_least,
    assert_route_drivable,
    ideal_coverage,
)
from shapely.geometry import MultiPoint

from paddy.coverage import CoverageRaster
from paddy.errors import ConfigError, PlanningError
from paddy.field import Field, reference_field
from paddy.geometry.clearance import ConvexField
from paddy.machine import ROTARY, default_machine
from paddy.planning.figures import field_efficiency_pct
from paddy.planning.reach import coverage_bound_pct
from paddy.planning.tillage import (
    TillageConfig,
    TurnPattern,
    candidate_angles,
    connect_tracks,
    min_headland_passes,
    plan_tillage,
)
from paddy.planning.tracks import inner_tracks
from paddy.planning.turns import CTurn, XTurn
from paddy.rig import rear_axle_xy
from paddy.route import KMH, Route, SegmentKind

FIELDS = ("triangle", "quadrilateral", "pentagon", "rectangle", "field_test")
PATTERNS = (TurnPattern.X, TurnPattern.C)
R = 4.0
IMPLEMENT = default_machine().implement(ROTARY)
TRACTOR = replace(default_machine().tractor, min_turn_radius_m=R)


@functools.cache
def _plan(name: str, pattern: TurnPattern) -> Route:
    config = TillageConfig(implement=IMPLEMENT, tractor=TRACTOR, pattern=pattern)
    return plan_tillage(reference_field(name), config)


CASES = [
    pytest.param(name, pattern, id=f"{name}-{pattern.value}")
    for name in FIELDS
    for pattern in PATTERNS
]


# --- the shows of issue 3, on every reference field, X and C ------------------------------


@pytest.mark.parametrize(("name", "pattern"), CASES)
def test_route_passes_every_diagnostic(name, pattern):
    # implement centres 0.5 w inside the levee, no turn sharper than R, tractor and
    # implement outlines inside the levee at every waypoint and every 0.1 m between
    assert_route_drivable(reference_field(name), _plan(name, pattern), TRACTOR, IMPLEMENT)


@pytest.mark.parametrize(("name", "pattern"), CASES)
def test_ideal_following_covers_99_percent_and_nothing_outside(name, pattern):
    assert_covers(reference_field(name), _plan(name, pattern), IMPLEMENT, at_least_pct=99.0)


@pytest.mark.parametrize(("name", "pattern"), CASES)
def test_every_arc_of_the_tractor_path_has_radius_at_least_r(name, pattern):
    assert_rear_axle_arcs_at_least(_plan(name, pattern), IMPLEMENT, R)


@pytest.mark.parametrize(("name", "pattern"), CASES)
def test_route_is_continuous_and_moves_along_the_heading(name, pattern):
    route = _plan(name, pattern)
    axle = rear_axle_xy(route, IMPLEMENT)
    steps = np.diff(axle, axis=0)
    lengths = np.hypot(steps[:, 0], steps[:, 1])
    assert lengths.max() <= 10.0 + 1e-6
    moving = lengths > 1e-6
    direction = np.arctan2(steps[:, 1], steps[:, 0])
    heading = route.headings[1:] + np.where(route.column("reverse")[1:], math.pi, 0.0)
    # the rear-axle chord of an arc step differs from the end heading by half its turn
    error = np.abs(np.angle(np.exp(1j * (direction - heading))))[moving]
    assert error.max() <= 0.3 / R / 2 + 1e-6


@pytest.mark.parametrize(("name", "pattern"), CASES)
def test_commands_follow_the_segment_kind(name, pattern):
    route = _plan(name, pattern)
    worked = {SegmentKind.INNER_TRACK, SegmentKind.HEADLAND_PASS}
    for w in route.waypoints[1:]:
        assert w.hitch == (w.kind in worked)
        assert w.speed_mps == pytest.approx(4 * KMH if w.kind in worked else 2 * KMH)
        assert not (w.reverse and w.hitch)
    kinds = {w.kind for w in route.waypoints}
    assert {
        SegmentKind.INNER_TRACK,
        SegmentKind.HEADLAND_TURN,
        SegmentKind.HEADLAND_PASS,
        SegmentKind.CORNER_TURN,
        SegmentKind.CONNECTION,
    } <= kinds


@pytest.mark.parametrize(("name", "pattern"), CASES)
def test_route_info_reports_table_12_figures(name, pattern):
    info = _plan(name, pattern).info
    assert info["operation"] == "tillage" and info["pattern"] == pattern.value
    assert info["n_h"] >= 1 and info["n_i"] >= 1
    assert 0.07 <= info["w_o_m"] < 2.2
    assert info["plan_ms"] > 0.0
    assert info["field_area_m2"] == pytest.approx(reference_field(name).area_m2, abs=1e-3)
    time_s, distance_m = info["predicted_time_s"], info["predicted_distance_m"]
    assert time_s["total"] == pytest.approx(
        time_s["inner_work"] + time_s["headland_turning"] + time_s["outer_work"], abs=0.01
    )
    assert distance_m["total"] > 0.0
    assert 0.0 < info["field_efficiency_time_pct"] < 100.0


def test_x_pattern_turns_reverse_and_c_pattern_turns_do_not():
    def turns_reverse(route):
        return any(w.reverse for w in route.waypoints if w.kind is SegmentKind.HEADLAND_TURN)

    assert turns_reverse(_plan("rectangle", TurnPattern.X))
    assert not turns_reverse(_plan("rectangle", TurnPattern.C))


def test_headland_passes_lie_at_the_eq_3_4_offsets():
    config = TillageConfig(implement=IMPLEMENT, tractor=TRACTOR, shift_out=False)
    field = reference_field("rectangle")
    route = plan_tillage(field, config)
    n_h = route.info["n_h"]
    # L_c = 0.05 + 0.5 w + j (w - w_o-init): 1.15, 3.25, 5.35, ...
    offsets = 0.05 + 1.1 + 2.1 * np.arange(n_h)
    passes = np.array([(w.x, w.y) for w in route.waypoints if w.kind is SegmentKind.HEADLAND_PASS])
    # signed distance of each pass waypoint to every edge line; one of them is an L_c
    to_edges = ConvexField(field.vertices).distances(passes)
    gap = np.abs(to_edges[:, :, None] - offsets[None, None, :]).min(axis=(1, 2))
    assert gap.max() < 1e-6


def test_outermost_passes_shift_out_to_work_the_margin_from_the_levee():
    field = reference_field("rectangle")
    config = TillageConfig(implement=IMPLEMENT, tractor=TRACTOR)
    shifted, plain = plan_tillage(field, config), plan_tillage(
        field, replace(config, shift_out=False)
    )
    cf = ConvexField(field.vertices)

    def worked_at(route, offset):
        """Length (m) of worked segments whose implement centre runs `offset` from a levee."""
        xy, down = route.xy, route.column("hitch").astype(bool)
        near = np.abs(cf.distances(xy).min(axis=1) - offset) < 1e-6
        step = np.hypot(*np.diff(xy, axis=0).T)
        return float(step[down[1:] & near[1:] & near[:-1]].sum())

    # reversed onto 0.05 m from the levee, then an S out to the 0.01 m margin
    assert worked_at(plain, 0.5 * IMPLEMENT.width_m + 0.01) == 0.0
    assert worked_at(shifted, 0.5 * IMPLEMENT.width_m + 0.01) > 100.0
    gain = (ideal_coverage(field, shifted, IMPLEMENT).covered_pct
            - ideal_coverage(field, plain, IMPLEMENT).covered_pct)
    assert gain > 0.15
    assert_route_drivable(field, shifted, TRACTOR, IMPLEMENT)


# --- options --------------------------------------------------------------------------


def test_explicit_driving_angle_sets_the_track_direction():
    field = reference_field("field_test")
    angle = math.radians(30.0)
    route = plan_tillage(field, TillageConfig(pattern=TurnPattern.X, driving_angle_rad=angle))
    assert route.info["driving_angle_deg"] == pytest.approx(30.0)
    tracks = np.array([w.heading for w in route.waypoints if w.kind is SegmentKind.INNER_TRACK])
    assert np.abs(np.sin(tracks - angle)).max() < 1e-9


def _searched(name: str, pattern: TurnPattern, **options) -> Route:
    config = TillageConfig(
        implement=IMPLEMENT, tractor=TRACTOR, pattern=pattern, search_driving_angle=True,
        **options,
    )
    return plan_tillage(reference_field(name), config)


@pytest.mark.parametrize("pattern", PATTERNS)
@pytest.mark.parametrize("name", ["triangle", "field_test"])
def test_angle_search_is_no_slower_than_the_longest_edge(name, pattern):
    searched = _searched(name, pattern)
    default = _plan(name, pattern).info["predicted_time_s"]["total"]
    assert searched.info["predicted_time_s"]["total"] <= default + 1e-6
    assert_route_drivable(reference_field(name), searched, TRACTOR, IMPLEMENT)


def test_screened_angle_search_finds_the_exhaustive_searchs_plan():
    # field_test X (57 x 55 m): tracks at 90 deg beat the longest edge's 0 deg
    screened = _searched("field_test", TurnPattern.X)
    exhaustive = _searched("field_test", TurnPattern.X, search_full_plans=99)
    assert screened.info["driving_angle_deg"] == exhaustive.info["driving_angle_deg"] == 90.0
    assert screened.info["rounding"] == exhaustive.info["rounding"]
    assert screened.info["predicted_time_s"] == exhaustive.info["predicted_time_s"]
    default = _plan("field_test", TurnPattern.X).info["predicted_time_s"]["total"]
    assert screened.info["predicted_time_s"]["total"] < default


def test_candidate_angles_hold_every_edge_direction():
    field = Field.from_vertices([(0, 0), (50, 0), (40, 30), (5, 35)])
    edges = field.edge_vectors()
    candidates = np.array(candidate_angles(field))
    assert candidates[0] == pytest.approx(field.longest_edge_angle())
    for e in np.arctan2(edges[:, 1], edges[:, 0]):
        assert np.abs(np.sin(candidates - e)).min() < 1e-9


def test_fixed_headland_passes_that_do_not_fit_are_refused():
    with pytest.raises(PlanningError, match="n_h <= 1"):
        plan_tillage(reference_field("rectangle"), TillageConfig(headland_passes=1))


@pytest.mark.parametrize(("work", "total", "expected"), [(30.0, 40.0, 75.0), (0.0, 0.0, 0.0)])
def test_field_efficiency_is_work_over_total(work, total, expected):
    assert field_efficiency_pct(work, total) == pytest.approx(expected)  # eqs. 3.11-3.12


# --- refusals -------------------------------------------------------------------------


def test_concave_field_is_refused_with_a_clear_message():
    with pytest.raises(PlanningError, match="concave fields are not supported"):
        plan_tillage(notched(), TillageConfig())


def test_implement_wider_than_the_field_is_refused():
    config = TillageConfig(implement=replace(IMPLEMENT, width_m=9.0), overlap_init_m=0.1)
    with pytest.raises(PlanningError, match=r"implement width 9\.0 m does not fit"):
        plan_tillage(rectangle(60.0, 8.0), config)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"overlap_min_m": 0.2}, "overlap_min_m 0.2"),
        ({"overlap_init_m": 3.0}, "overlap_init_m 3.0"),
        ({"work_speed_mps": 0.0}, "speeds must be positive"),
        ({"levee_margin_m": 0.1}, "levee_margin_m 0.1"),
        ({"headland_passes": 0}, "headland_passes 0"),
        ({"driving_angle_rad": 0.3, "search_driving_angle": True}, "not both"),
        ({"search_full_plans": -1}, "search_full_plans must be >= 0"),
        ({"pattern": "X"}, "must be a TurnPattern"),
        ({"lbo_m": 0.0}, "lbo_m 0.0"),
    ],
)
def test_impossible_configs_are_refused(options, message):
    with pytest.raises(ConfigError, match=message):
        TillageConfig(**options)


def test_minimum_headland_passes_hold_a_turn_at_a_square_border():
    # rear axle 1.6 m past the border + front corner swing hypot(2.9, 4 + 1.0) = 5.78 m
    # + margin 0.01 = 7.39 m <= d_HL = n_h 2.1 + 0.1 + 0.05 -> n_h = 4 (8.55 m; 3 gives 6.45)
    assert min_headland_passes(TillageConfig()) == 4


@pytest.mark.parametrize("pattern", PATTERNS)
def test_a_field_too_small_for_inner_tracks_is_worked_in_headland_rounds(pattern):
    # the 586.7 m2 trapezoid (16 m wide): 4 rounds of 2.1 m from both long edges cover it,
    # the fewest passes that hold a headland turn; worked with corner turns only (sec. 3.3)
    field = reference_field("trapezoid")
    route = _plan("trapezoid", pattern)
    assert route.info["headland_only"] and "X and C give the same route" in route.info["note"]
    assert (route.info["n_h"], route.info["n_i"]) == (4, 0)
    assert {w.kind for w in route.waypoints} == {SegmentKind.HEADLAND_PASS, SegmentKind.CORNER_TURN}
    assert_route_drivable(field, route, TRACTOR, IMPLEMENT)
    other = PATTERNS[1 - PATTERNS.index(pattern)]
    assert route.xy.tolist() == _plan("trapezoid", other).xy.tolist()
    raster = CoverageRaster(field)
    raster.sweep_route(route, IMPLEMENT)
    report = raster.report()
    assert report.outside_m2 == 0.0
    # below 99 %, as any route must be: with the implement centre 0.5 w inside the levee
    # and the outlines 0.01 m from it, 99.08 % is reachable at all (`paddy.planning.reach`);
    # this plan reverses onto its outermost passes 0.05 m off the levee (0.25 m along the
    # short left edge) and its corner clean-ups reach their passes 0.05-0.2 m farther in
    bound = coverage_bound_pct(field, TRACTOR, IMPLEMENT, margin_m=0.01)
    assert bound == pytest.approx(99.08, abs=0.02)
    assert report.covered_pct == pytest.approx(97.89, abs=0.05)
    # the corner notches are tilled by clean-ups (passes driven back out of the corner the
    # outermost pass ran into): 15.1 m2 lay untilled farther than 0.3 m from the levee
    # without them, what is left is the acute corners' wedges and specks between rounds
    rows, cols = np.nonzero((raster.intensity == 0) & raster.inside)
    cells = np.column_stack([raster.x0 + (cols + 0.5) * raster.cell_m,
                             raster.y0 + (rows + 0.5) * raster.cell_m])
    deep = ConvexField(field.vertices).clearance(cells) > 0.3
    assert raster.cell_m**2 * deep.sum() < 3.5


def test_corner_clean_ups_trade_route_time_for_coverage():
    field = reference_field("trapezoid")
    plain = plan_tillage(
        field, TillageConfig(implement=IMPLEMENT, tractor=TRACTOR, corner_clean_ups=False)
    )
    cleaned = _plan("trapezoid", TurnPattern.X)
    coverage = {}
    for name, route in (("plain", plain), ("cleaned", cleaned)):
        assert_route_drivable(field, route, TRACTOR, IMPLEMENT)
        coverage[name] = ideal_coverage(field, route, IMPLEMENT).covered_pct
    # without them every corner keeps its notch; with them the clean-ups' work and their
    # half turns and reversing make the route half as long again
    assert coverage["plain"] == pytest.approx(95.49, abs=0.05)
    assert coverage["cleaned"] - coverage["plain"] > 2.0
    plain_s, cleaned_s = plain.info["predicted_time_s"], cleaned.info["predicted_time_s"]
    assert cleaned_s["headland_pass"] > plain_s["headland_pass"]
    assert cleaned_s["total"] > 1.4 * plain_s["total"]


def _bench_planner_rows(paddy, field: str) -> list[dict]:
    """The rows `paddy bench planner --json` prints for one field, no angle search."""
    run = paddy("bench", "planner", "--json", "--fields", field, "--no-search", "--repeat", "1")
    assert run.code == 0, run.err
    return json.loads(run.out)


def test_bench_planner_prints_the_output_contract(paddy):
    rows = _bench_planner_rows(paddy, "rectangle")
    assert [(r["field"], r["pattern"]) for r in rows] == [("rectangle", "X"), ("rectangle", "C")]
    for row in rows:
        assert {"plan_ms", "n_h", "n_i", "w_o_m", "coverage_pct", "skipped_pct"} <= set(row)
        for key in ("predicted_time_s", "predicted_distance_m"):
            assert {"inner_work", "headland_turning", "outer_work", "total"} <= set(row[key])
        assert row["coverage_pct"] >= 99.0
        assert row["coverage_pct"] < row["coverage_bound_pct"] < 100.0
        assert not row["headland_only"] and row["meets_coverage_target"]


def test_bench_planner_reports_a_headland_only_plan_below_the_coverage_target(paddy):
    rows = _bench_planner_rows(paddy, "trapezoid")
    assert [(r["n_h"], r["n_i"], r["headland_only"]) for r in rows] == [(4, 0, True)] * 2
    assert all(not r["meets_coverage_target"] and r["coverage_pct"] > 97.5 for r in rows)
    assert all(r["coverage_bound_pct"] < 99.1 for r in rows)


def _random_fields(seed: int, count: int) -> list[Field]:
    """Convex hulls of 3-6 random points 35-60 m from the origin: paddies with corners of
    at least 55 deg and edges of at least 20 m."""
    rng = np.random.default_rng(seed)
    fields: list[Field] = []
    while len(fields) < count:
        n = int(rng.integers(3, 7))
        angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, n))
        points = rng.uniform(35.0, 60.0, n)[:, None] * np.column_stack(
            [np.cos(angles), np.sin(angles)]
        )
        hull = MultiPoint(points).convex_hull
        field = Field.from_vertices(
            np.asarray(hull.exterior.coords)[:-1], name=f"random{len(fields)}"
        )
        edges = np.hypot(*field.edge_vectors().T)
        if field.interior_angles().min() >= math.radians(55.0) and edges.min() >= 20.0:
            fields.append(field)
    return fields


@pytest.mark.parametrize("field", _random_fields(4242, 3), ids=lambda f: f.name)
def test_seeded_random_fields_plan_inside_the_levee(field):
    route = plan_tillage(field, TillageConfig(pattern=TurnPattern.X))
    assert_route_drivable(field, route, TRACTOR, IMPLEMENT)
    assert_covers(field, route, IMPLEMENT, at_least_pct=98.0)


def _square_layout():
    """Inner tracks of an 80 x 60 m rectangle, running east (4 headland passes' border)."""
    return inner_tracks(rectangle(80.0, 60.0), width_m=2.2, inner_border_m=8.55, overlap_init_m=0.1,
                        overlap_min_m=0.07, angle_rad=0.0)


def test_connect_tracks_joins_any_order_with_alternating_directions():
    layout = _square_layout()
    order = [0, 6, 1, 2]  # 1 -> 2 is closer than 2R: the X fallback joins it
    legs = connect_tracks(
        layout.tracks,
        order,
        first_forward=False,
        turn=CTurn(R),
        offset_m=1.6,
        fallback=XTurn(R),
    )
    tracks = [leg for leg in legs if leg.kind is SegmentKind.INNER_TRACK]
    assert len(tracks) == 4
    headings = [math.cos(leg.poses[0, 2]) for leg in tracks]
    assert headings == pytest.approx([-1.0, 1.0, -1.0, 1.0])  # first driven end -> start
    # rear axle 1.6 m ahead of the implement centre at the track's entry end
    entry_end = np.asarray(layout.tracks[0].end)
    assert tracks[0].poses[0, :2] == pytest.approx(entry_end - np.array([1.6, 0.0]))
    turns = [leg for leg in legs if leg.kind is SegmentKind.HEADLAND_TURN]
    assert any(leg.reverse for leg in turns)  # the X turn between tracks 1 and 2
    assert_joined([leg.poses for leg in legs])


def test_connect_tracks_without_fallback_refuses_close_tracks():
    layout = _square_layout()
    with pytest.raises(PlanningError, match="no headland turn joins track 0 to track 1"):
        connect_tracks(layout.tracks, [0, 1], first_forward=True, turn=CTurn(R), offset_m=1.6)


# --- the C pattern's track order from the sequence optimiser (issue 4) --------------------


def _inner_track_order(route: Route) -> list[tuple[float, float]]:
    """Inner-track starting points (implement centre, rounded) in driving order."""
    kinds = [w.kind for w in route.waypoints]
    return [
        (round(route.waypoints[k].x, 3), round(route.waypoints[k].y, 3))
        for k in range(len(kinds))
        if kinds[k] is SegmentKind.INNER_TRACK and (k == 0 or kinds[k - 1] is not kinds[k])
    ]


@pytest.mark.parametrize("name", ["rectangle", "field_test"])
def test_a_genetic_track_order_shortens_the_c_patterns_headland_turning(name):
    from paddy.planning.sequence.genetic import GeneticOrder

    field = reference_field(name)
    gathering = _plan(name, TurnPattern.C)
    config = TillageConfig(implement=IMPLEMENT, tractor=TRACTOR, pattern=TurnPattern.C,
                           orderer=GeneticOrder(seed=0))
    optimised = plan_tillage(field, config)
    assert_route_drivable(field, optimised, TRACTOR, IMPLEMENT)
    turning = {r is optimised: r.info["predicted_distance_m"]["headland_turn"]
               for r in (gathering, optimised)}
    assert turning[True] < 0.85 * turning[False]
    assert optimised.info["predicted_time_s"]["total"] < gathering.info["predicted_time_s"]["total"]
    # every track once
    assert optimised.info["n_i"] == gathering.info["n_i"]
    assert len(set(_inner_track_order(optimised))) == optimised.info["n_i"]


def test_a_track_order_is_refused_for_the_x_pattern():
    from paddy.planning.sequence.genetic import GeneticOrder

    with pytest.raises(ConfigError, match="X drives the tracks one way"):
        TillageConfig(pattern=TurnPattern.X, orderer=GeneticOrder())
