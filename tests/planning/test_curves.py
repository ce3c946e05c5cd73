"""Gently curving levees: headland rounds follow them with forward arcs (`CurveJoin`), and a
plan changes little when a vertex moves a little (issue 10)."""

import math

import numpy as np
import pytest
from checkers import assert_rear_axle_arcs_at_least, assert_route_drivable, ideal_coverage

from paddy.errors import PlanningError
from paddy.field import Field
from paddy.geometry.clearance import ConvexField
from paddy.machine import default_machine
from paddy.planning.headland import CURVE_MAX_TURN_DEG, headland_offsets, headland_passes
from paddy.planning.request import PlanRequest, plan
from paddy.planning.tillage import TillageConfig
from paddy.route import Route, SegmentKind

W, WO = 2.2, 0.1
REQUEST = PlanRequest()
"""The CLI's and the planner service's defaults."""


def rectangle(*, kink_m: float | None = None) -> Field:
    """A 60 x 50 m paddy; with `kink_m` its south edge bends out by that much at its middle."""
    south = [] if kink_m is None else [(30.0, -kink_m)]
    return Field.from_vertices([(0.0, 0.0), *south, (60.0, 0.0), (60.0, 50.0), (0.0, 50.0)],
                               name=f"kinked {kink_m}")


def ellipse(a_m: float, b_m: float, vertices: int) -> Field:
    """A levee surveyed as an ellipse of half-axes a, b (m) with `vertices` points."""
    t = np.linspace(0.0, 2.0 * math.pi, vertices, endpoint=False)
    return Field.from_vertices(np.column_stack([a_m * np.cos(t), b_m * np.sin(t)]),
                               name=f"ellipse {a_m} x {b_m}, {vertices}")


def reversing_manoeuvres(route: Route) -> int:
    """Corner turns (and connection turns) that reverse: runs of reversing waypoints."""
    reverse = np.array([wp.reverse for wp in route.waypoints])
    return int(np.count_nonzero(reverse[1:] & ~reverse[:-1]))


def total_time_s(route: Route) -> float:
    return route.info["predicted_time_s"]["total"]


def assert_plan_holds(field: Field, route: Route) -> None:
    """Every diagnostic passes, the tractor path keeps radius >= R, the swaths stay inside."""
    config = REQUEST.tillage_config(default_machine())
    tractor, implement = config.tractor, config.implement
    assert_route_drivable(field, route, tractor, implement)
    assert_rear_axle_arcs_at_least(route, implement, tractor.min_turn_radius_m)
    assert ideal_coverage(field, route, implement).outside_m2 < 0.5


@pytest.mark.parametrize("vertices", [40, 400])
def test_a_dense_circle_is_worked_in_continuous_rounds_not_a_corner_turn_per_vertex(vertices):
    field = ellipse(40.0, 40.0, vertices)
    route = plan(field, REQUEST)
    assert_plan_holds(field, route)
    # no corner turn at the vertices, and the rounds change by spiralling in: only the
    # connection from the inner tracks reverses onto the outermost round
    kinds = {wp.kind for wp in route.waypoints}
    assert SegmentKind.CORNER_TURN not in kinds
    assert reversing_manoeuvres(route) == 1
    assert SegmentKind.HEADLAND_PASS in kinds and route.info["n_i"] > 0


def test_a_levee_bending_too_tightly_for_r_is_refused_not_planned_without_a_round():
    field = ellipse(28.5, 28.5, 87)  # 2 m edges: the outermost round has no straight to reach
    with pytest.raises(PlanningError, match="bends too tightly"):
        plan(field, REQUEST)


def test_an_ellipse_plans_with_its_tight_bends_moved_in_locally():
    field = ellipse(50.0, 35.0, 120)  # bends of 24.5 m radius at its ends
    for pattern in ("C", "X"):
        route = plan(field, PlanRequest(pattern=pattern))
        assert_plan_holds(field, route)


def test_headland_rounds_join_passes_with_forward_arcs_at_gentle_vertices_only():
    corners = [(0.0, 0.0), (80.0, 0.0), (80.0, 60.0), (0.0, 60.0)]
    bent = Field.from_vertices([corners[0], (40.0, -2.0), *corners[1:]], name="bent")
    # the south edge bends by 5.7 deg at (40, -2); the other four corners are real ones
    assert math.degrees(2.0 * math.atan2(2.0, 40.0)) < CURVE_MAX_TURN_DEG
    cf, limits = ConvexField(bent.vertices), TillageConfig().limits()
    passes = headland_passes(cf, headland_offsets(2, W, WO, 0.05), 0, limits)
    assert [p.edge for p in passes if p.curve_in is not None] == [1, 1]  # both rounds
    arc = passes[1].curve_in
    assert np.all(np.diff(arc.poses[:, 2]) > 0.0)  # one forward left arc
    route = plan(bent, REQUEST)
    assert_plan_holds(bent, route)
    plain = plan(Field.from_vertices(corners, name="plain"), REQUEST)
    assert reversing_manoeuvres(route) == reversing_manoeuvres(plain)


@pytest.mark.parametrize("pattern", ["C", "X"])
def test_walking_a_vertex_outward_changes_the_plan_by_a_few_percent_never_its_kind(pattern):
    request = PlanRequest(pattern=pattern)
    clean = plan(rectangle(), request)
    for kink_m in np.arange(0.0, 0.55, 0.05):
        field = rectangle(kink_m=float(kink_m))
        route = plan(field, request)
        assert route.info["n_h"] == clean.info["n_h"], kink_m
        assert abs(route.info["n_i"] - clean.info["n_i"]) <= 1, kink_m
        assert total_time_s(route) == pytest.approx(total_time_s(clean), rel=0.03), kink_m
        assert reversing_manoeuvres(route) <= reversing_manoeuvres(clean), kink_m
    assert_plan_holds(field, route)


def test_a_round_is_numbered_by_its_place_in_the_plan_however_its_passes_were_found_before():
    # the joined rounds are kept between calls; a second plan whose rounds start one offset
    # further in must still number them from 0 (puddling's stage 4 plans offsets[1:])
    cf = ConvexField(ellipse(40.0, 30.0, 60).vertices)
    offsets = headland_offsets(3, W, WO, 0.05)
    limits = TillageConfig().limits()
    first = headland_passes(cf, offsets, 0, limits)
    inner = headland_passes(cf, offsets[1:], 0, limits)
    assert {p.loop for p in first} == {0, 1, 2}
    assert {p.loop for p in inner} == {0, 1}
