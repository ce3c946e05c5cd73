"""Headland passes (eq. 3.4), corner turns with reversing (eqs. 3.5-3.8), connection path."""

import itertools
import math

import numpy as np
import pytest
from builders import rectangle
from checkers import assert_arcs_at_least, assert_inside_levee, assert_joined

from paddy.errors import PlanningError
from paddy.field import Field
from paddy.geometry.arcs import arc_radii
from paddy.geometry.clearance import ConvexField
from paddy.planning.headland import (
    SEARCH_STEP_M,
    SHORTEST_WINDOW_M,
    ManoeuvreLimits,
    _latest_turn,
    connection_start,
    corner_turn,
    headland_legs,
    headland_offsets,
    headland_passes,
    line_extent,
    operating_limit_m,
    reversing_gap_m,
    s_curve_length_m,
)
from paddy.planning.tillage import TillageConfig
from paddy.route import SegmentKind

W, WO, R = 2.2, 0.1, 4.0
LIMITS = TillageConfig().limits()
CF = ConvexField(rectangle(60.0, 50.0).vertices)
"""A 60 x 50 m paddy's half-planes."""


def test_operating_limit_follows_eq_3_3():
    assert operating_limit_m(W, WO) == pytest.approx(1.15)  # 0.5 (2.2 - 0.1) + 0.1


@pytest.mark.parametrize(
    ("n_h", "clearance", "expected"),
    [
        (1, 0.0, [1.1]),  # 0.5 w
        (3, 0.0, [1.1, 3.2, 5.3]),  # 0.5 w + j (2.2 - 0.1), outermost first
        (3, 0.05, [1.15, 3.25, 5.35]),
    ],
)
def test_headland_offsets_follow_eq_3_4_outermost_first(n_h, clearance, expected):
    assert headland_offsets(n_h, W, WO, clearance) == pytest.approx(expected)


def test_innermost_pass_ends_at_the_inner_border_of_eq_3_1():
    # innermost swath edge = L_1 + 0.5 w = (n_h - 1)(w - w_o) + w = n_h (w - w_o) + w_o = d_HL
    assert headland_offsets(4, W, WO)[-1] + 0.5 * W == pytest.approx(4 * (W - WO) + WO)


@pytest.mark.parametrize(
    ("theta_deg", "expected"),
    [
        (90.0, 0.45),  # square corner: only half the implement depth 0.9
        (60.0, 1.085085),  # 1.1 cot 60 + 0.45 = 0.635085 + 0.45
        (120.0, 1.085085),  # |cot| : the other rear corner touches first
        (76.8, 0.708003),  # 1.1 cot 76.8 + 0.45 = 1.1 * 0.234548 + 0.45 (trapezoid corner 3)
    ],
)
def test_reversing_gap_is_half_width_cot_plus_half_depth(theta_deg, expected):
    gap = reversing_gap_m(W, math.radians(theta_deg), depth_m=0.9)
    assert gap == pytest.approx(expected, abs=1e-6)


def test_reversing_gap_matches_the_half_plane_extent():
    implement_only = ManoeuvreLimits(
        radius_m=R, lookahead_m=3.0, margin_m=0.0, offset_m=1.6, centre_margin_m=0.0,
        body=LIMITS.body[4:],  # the implement's four corners
    )
    for theta in np.radians([60.0, 75.0, 90.0, 110.0, 130.0]):
        cf = ConvexField(_corner_field(theta).vertices)
        offset = 3.25
        # the pass along +x at height `offset`; the previous edge crosses it at offset cot(theta)
        t_min, _ = line_extent(cf, np.array([0.0, offset]), np.array([1.0, 0.0]), implement_only)
        centre = t_min - 1.6
        assert centre - offset / math.tan(theta) == pytest.approx(
            reversing_gap_m(W, theta, depth_m=0.9)
        )


@pytest.mark.parametrize(
    ("shift", "r1", "r2", "expected"),
    [
        (1.0, R, R, math.sqrt(15.0)),  # sqrt(4 R H - H^2) = sqrt(16 - 1)
        (8.0, R, R, 8.0),  # H = 2R: two quarter circles, 2R long
        (2.0, R, 12.0, math.sqrt(60.0)),  # sqrt(2 (4 + 12) 2 - 4)
    ],
)
def test_s_curve_length_is_the_dimensionally_consistent_eq_3_7(shift, r1, r2, expected):
    assert s_curve_length_m(shift, r1, r2) == pytest.approx(expected)
    assert s_curve_length_m(3 * shift, 3 * r1, 3 * r2) == pytest.approx(3 * expected)  # a length


# --- corner turns in the corner's canonical frame ---------------------------------------


def _corner_field(theta: float) -> Field:
    """A wide field whose corner at the origin has interior angle theta: the next edge runs
    along +x, the previous one arrives along the direction theta."""
    far = 70.0
    return Field.from_vertices([
        (0.0, 0.0), (far, 0.0), (far, far * 0.8), (far * math.cos(theta), far * math.sin(theta)),
    ])


@pytest.mark.parametrize("theta_deg", [60, 70, 80, 90, 100, 110, 120, 130])
@pytest.mark.parametrize("loop", [0, 3])
def test_corner_turn_reverses_into_the_corner_inside_the_levee(theta_deg, loop):
    theta = math.radians(theta_deg)
    field = _corner_field(theta)
    assert field.is_convex()
    cf = ConvexField(field.vertices)
    offsets = headland_offsets(4, W, WO, 0.05)
    previous_edge = 3  # arrives at the origin
    passes = [p for p in headland_passes(cf, offsets, previous_edge, LIMITS) if p.loop == loop]
    into, out = passes[0], passes[1]
    assert (into.edge, out.edge) == (3, 0)
    target = out.pose(out.t_start)
    line = (into.origin, into.direction, into.t_start + 1, into.t_max)
    t_end, legs = corner_turn(cf, LIMITS, line, target)
    poses = np.vstack([leg.poses for leg in legs])
    # starts where the pass ends, ends reversing onto the next pass's start
    assert legs[0].poses[0] == pytest.approx(into.pose(t_end))
    assert legs[-1].reverse
    assert legs[-1].end[:2] == pytest.approx(target[:2], abs=1e-9)
    assert math.cos(legs[-1].end[2] - target[2]) == pytest.approx(1.0)
    # outlines keep the margin, the implement centre 0.5 w, from the levee; every arc of the
    # rear-axle path has radius >= R
    assert_inside_levee(cf, poses, LIMITS)
    assert_arcs_at_least([leg.poses for leg in legs], R)
    # the implement centre on the next pass starts p_k past the previous edge's crossing
    # (or 0.5 w from it where the centre rule binds)
    start_centre = target[:2] - 1.6 * np.array([math.cos(target[2]), math.sin(target[2])])
    gap = start_centre[0] - start_centre[1] / math.tan(theta)
    expected = max(reversing_gap_m(W, theta, depth_m=0.9, margin_m=LIMITS.margin_m),
                   0.5 * W / math.sin(theta))
    assert gap == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize("theta_deg", [70, 90, 110])
def test_shortest_corner_turn_ends_no_later_and_drives_no_farther(theta_deg):
    theta = math.radians(theta_deg)
    field = _corner_field(theta)
    cf = ConvexField(field.vertices)
    passes = [p for p in headland_passes(cf, headland_offsets(4, W, WO, 0.05), 3, LIMITS)
              if p.loop == 2]
    into, out = passes[0], passes[1]
    target = out.pose(out.t_start)
    line = (into.origin, into.direction, into.t_start + 1, into.t_max)
    latest, latest_legs = corner_turn(cf, LIMITS, line, target)
    t, legs = corner_turn(cf, LIMITS, line, target, shortest=True)
    assert latest - SHORTEST_WINDOW_M - 1e-9 <= t <= latest
    assert t + sum(leg.length_m for leg in legs) <= (
        latest + sum(leg.length_m for leg in latest_legs) + 1e-9
    )
    assert_inside_levee(cf, np.vstack([leg.poses for leg in legs]), LIMITS)
    assert legs[-1].end[:2] == pytest.approx(target[:2], abs=1e-9)


def test_headland_legs_alternate_work_and_corner_turns_and_stay_inside():
    cf = CF
    offsets = headland_offsets(4, W, WO, 0.05)
    passes = headland_passes(cf, offsets, 0, LIMITS)
    assert len(passes) == 16  # 4 rounds x 4 edges
    legs = headland_legs(cf, passes, LIMITS, cover_band_m=8.55)
    work = [leg for leg in legs if leg.kind is SegmentKind.HEADLAND_PASS]
    assert len(work) == 16 and all(leg.hitch for leg in work)
    assert all(not leg.hitch for leg in legs if leg.kind is SegmentKind.CORNER_TURN)
    assert_joined([leg.poses for leg in legs])
    assert_inside_levee(cf, np.vstack([leg.poses for leg in legs]), LIMITS)


def test_headland_too_narrow_for_a_corner_turn_is_refused():
    cf = CF
    passes = headland_passes(cf, headland_offsets(1, W, WO, 0.05), 0, LIMITS)
    with pytest.raises(PlanningError, match="headland is too narrow"):
        headland_legs(cf, passes, LIMITS, cover_band_m=2.25)  # n_h = 1: d_HL = 2.2 + 0.05


def test_connection_turns_to_run_along_the_edge_ahead():
    cf = CF
    exit_pose = np.array([45.0, 25.0, 0.0])  # heading east into edge 1 (x = 60)
    first_edge, legs, (_, direction, _, t_hi) = connection_start(cf, exit_pose, LIMITS)
    assert first_edge == 2  # the round starts on the edge after the one ahead
    assert direction == pytest.approx([0.0, 1.0])  # counter-clockwise along edge 1: north
    assert legs[0].end[:2] == pytest.approx([45.0 + R, 25.0 + R])  # a left quarter circle of R
    assert t_hi > 0.0


def test_a_clean_up_drives_each_outermost_pass_back_from_the_corner_it_ran_into():
    cf = CF
    offsets = headland_offsets(4, W, WO, 0.05)
    plain = headland_passes(cf, offsets, 0, LIMITS)
    passes = headland_passes(cf, offsets, 0, LIMITS, clean_ups=True)
    assert [(p.loop, p.edge, p.t_start) for p in passes if not p.clean_up] == [
        (p.loop, p.edge, p.t_start) for p in plain
    ]
    clean_ups = [(a, b) for a, b in itertools.pairwise(passes) if b.clean_up]
    assert len(clean_ups) == 4 and all(a.loop == 0 for a, _ in clean_ups)
    for outer, clean_up in clean_ups:
        assert clean_up.edge == outer.edge and clean_up.offset_m == outer.offset_m
        assert clean_up.direction == pytest.approx(-outer.direction)
        # it starts in the corner the outer pass runs into, as deep as the outlines allow
        assert (clean_up.t_start, clean_up.t_max) == pytest.approx(
            line_extent(cf, clean_up.origin, clean_up.direction, LIMITS)
        )
        assert clean_up.pose(clean_up.t_start)[:2] @ outer.direction > (
            outer.pose(outer.t_max)[:2] @ outer.direction
        )


def test_a_clean_up_moved_in_moves_away_from_its_edge():
    cf = CF
    passes = headland_passes(cf, headland_offsets(4, W, WO, 0.05), 0, LIMITS, clean_ups=True)
    clean_up = passes[1]
    moved = clean_up.moved(cf, 0.2, LIMITS)
    assert moved.clean_up and moved.offset_m == pytest.approx(clean_up.offset_m + 0.2)
    assert cf.distances(moved.origin)[moved.edge] == pytest.approx(
        cf.distances(clean_up.origin)[clean_up.edge] + 0.2
    )


def test_clean_ups_till_the_notch_each_outermost_pass_leaves_and_stay_inside():
    cf = CF
    passes = headland_passes(cf, headland_offsets(4, W, WO, 0.05), 0, LIMITS, clean_ups=True)
    legs = headland_legs(cf, passes, LIMITS, cover_band_m=8.55)
    work = [leg for leg in legs if leg.kind is SegmentKind.HEADLAND_PASS]
    heading = [math.atan2(*(leg.end[:2] - leg.poses[0][:2])[::-1]) for leg in work]
    back = [i for i in range(1, len(work)) if math.cos(heading[i] - heading[i - 1]) < -0.99]
    assert len(work) == 16 + len(back) and len(back) == 4  # a clean-up in every corner
    for i in back:
        ahead = np.array([math.cos(heading[i - 1]), math.sin(heading[i - 1])])
        # the implement (1.6 m behind the rear axle) starts deeper in the corner than the
        # outer pass's implement ended and works back at least to there
        ended = (work[i - 1].end[:2] - 1.6 * ahead) @ ahead
        assert (work[i].poses[0][:2] + 1.6 * ahead) @ ahead > ended + 2.0
        assert (work[i].end[:2] + 1.6 * ahead) @ ahead <= ended + 1e-9
    assert_joined([leg.poses for leg in legs])
    assert_inside_levee(cf, np.vstack([leg.poses for leg in legs]), LIMITS)
    assert_arcs_at_least([leg.poses for leg in legs], R)


@pytest.mark.parametrize("threshold", [9.9, 7.3, 4.0, 0.6, 0.0])
def test_the_end_search_finds_the_latest_step_with_a_turn_trying_few(threshold):
    # a turn fits wherever the pass ends at or before `threshold` (earlier leaves more room)
    tried = []

    def turn_at(t):
        tried.append(t)
        return [t] if t <= threshold + 1e-9 else None

    t, legs = _latest_turn(turn_at, 0.0, 10.0)
    assert t == pytest.approx(math.floor(threshold / SEARCH_STEP_M + 1e-9) * SEARCH_STEP_M)
    assert legs == [t]
    assert len(tried) <= 10  # the fine grid has 41 steps


def test_the_end_search_reports_no_turn_after_a_coarse_sweep():
    tried = []
    assert _latest_turn(lambda t: tried.append(t), 0.0, 10.0) is None
    assert len(tried) == 6  # every 2 m from 10 down to 0


def test_outermost_passes_shift_out_to_the_margin_and_back_before_their_corner_turn():
    cf = CF
    offsets = headland_offsets(4, W, WO, 0.05)
    work_offset = 0.5 * W + LIMITS.margin_m
    passes = headland_passes(cf, offsets, 0, LIMITS, outermost_work_offset_m=work_offset)
    outer = [p for p in passes if p.loop == 0]
    assert all(p.shift is not None for p in outer)
    assert all(p.shift is None for p in passes if p.loop > 0)
    for p in outer:
        # the S starts where the pass is reversed onto and ends on the work line
        assert p.shift.poses[0] == pytest.approx(p.pose(p.t_start))
        assert cf.distances(p.shift.poses[-1, :2])[p.edge] == pytest.approx(work_offset)
        assert arc_radii(p.shift.poses[:, :2]).min() >= 8 * R - 1e-6
    legs = headland_legs(cf, passes, LIMITS, cover_band_m=8.55)
    work = [leg for leg in legs if leg.kind is SegmentKind.HEADLAND_PASS]
    assert len(work) == 16
    for leg, p in zip(work[:4], outer, strict=True):
        # the implement (1.6 m behind the rear axle) works `margin_m` from the levee
        implement = leg.poses[-1, :2] - 1.6 * p.direction
        assert cf.distances(implement)[p.edge] == pytest.approx(work_offset)
    # each is followed by the S back, reversing, onto the line it was reversed onto
    after = [legs[k + 1] for k, leg in enumerate(legs[:-1]) if any(leg is w for w in work[:4])]
    for back, p in zip(after, outer, strict=True):
        assert back.reverse and back.kind is SegmentKind.CORNER_TURN
        assert cf.distances(back.end[:2])[p.edge] == pytest.approx(p.offset_m)
    assert_joined([leg.poses for leg in legs])
    assert_inside_levee(cf, np.vstack([leg.poses for leg in legs]), LIMITS)
