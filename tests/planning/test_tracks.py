"""Inner area (eq. 3.1), adaptive overlap (Fig. 9) and over-covered lengths (eq. 3.2)."""

import math

import pytest
import shapely
from builders import rectangle

from paddy.errors import ConfigError
from paddy.field import Field
from paddy.planning.tracks import (
    adaptive_overlap,
    inner_border_distance_m,
    inner_tracks,
    over_covered_length_m,
)

W, WO, W_MIN = 2.2, 0.1, 0.07


@pytest.mark.parametrize(
    ("n_h", "expected"),
    [
        (1, 2.2),  # 1 (2.2 - 0.1) + 0.1
        (3, 6.4),  # 3 (2.2 - 0.1) + 0.1
        (4, 8.5),  # 4 (2.2 - 0.1) + 0.1
    ],
)
def test_inner_border_distance_follows_eq_3_1(n_h, expected):
    assert inner_border_distance_m(n_h, W, WO) == pytest.approx(expected)


def test_inner_border_distance_adds_the_levee_clearance():
    assert inner_border_distance_m(3, W, WO, 0.05) == pytest.approx(6.45)


@pytest.mark.parametrize(
    ("span", "n", "overlap"),
    [
        # remaining width spread over all overlaps (Fig. 9 (b))
        (20.0, 10, 0.2222222),  # n = ceil(19.9 / 2.1) = 10; w_o = (10 * 2.2 - 20) / 9
        (19.9, 10, 0.2333333),  # w_o = (22 - 19.9) / 9
        # one track fewer still overlaps >= 0.07 m (Fig. 9 (c))
        (19.2, 9, 0.075),  # 9 tracks: w_o = (9 * 2.2 - 19.2) / 8 = 0.075 >= 0.07
        (27.2, 13, 0.1166667),  # 12 tracks would leave a gap: w_o = (13 * 2.2 - 27.2) / 12
        # a single track
        (2.0, 1, 0.0),
    ],
)
def test_adaptive_overlap_drops_a_track_or_spreads_the_remaining_width(span, n, overlap):
    tracks, w_o = adaptive_overlap(span, W, WO, W_MIN)
    assert (tracks, w_o) == (n, pytest.approx(overlap, abs=1e-6))
    if tracks > 1:
        assert tracks * W - (tracks - 1) * w_o == pytest.approx(span)  # covers w_m exactly
        assert w_o >= W_MIN


@pytest.mark.parametrize(
    ("angle_deg", "expected"),
    [
        (90.0, 0.0),  # perpendicular border: no extension
        (45.0, 1.1),  # 0.5 * 2.2 * cot 45
        (30.0, 1.905256),  # 0.5 * 2.2 * cot 30 = 1.1 * sqrt(3)
        (150.0, 1.905256),  # obtuse: the other implement end reaches the border last
    ],
)
def test_over_covered_length_is_half_width_times_cot(angle_deg, expected):
    assert over_covered_length_m(W, math.radians(angle_deg)) == pytest.approx(expected, abs=1e-6)


def test_tracks_of_a_rectangle_fill_the_inner_area_edge_to_edge():
    field = rectangle(60.0, 40.0)
    layout = inner_tracks(field, width_m=W, inner_border_m=6.4, overlap_init_m=WO,
                          overlap_min_m=W_MIN, angle_rad=0.0)
    # inner area 47.2 x 27.2 m: 13 tracks, w_o = (13 * 2.2 - 27.2) / 12
    assert len(layout.tracks) == 13
    assert layout.overlap_m == pytest.approx(0.1166667, abs=1e-6)
    first, last = layout.tracks[0], layout.tracks[-1]
    assert first.start == pytest.approx((6.4, 6.4 + 1.1))
    assert first.end == pytest.approx((53.6, 6.4 + 1.1))
    assert last.start[1] == pytest.approx(40 - 6.4 - 1.1)
    assert all(t.direction == 0.0 for t in layout.tracks)


def test_track_runs_half_width_cot_past_an_oblique_inner_border():
    # right levee leaning in at 60 deg: the inner border is parallel to it
    lean = 40.0 / math.tan(math.radians(60.0))
    field = Field.from_vertices([(0, 0), (60, 0), (60 - lean, 40), (0, 40)])
    layout = inner_tracks(field, width_m=W, inner_border_m=6.4, overlap_init_m=WO,
                          overlap_min_m=W_MIN, angle_rad=0.0)
    inner = layout.inner_area
    middle = layout.tracks[len(layout.tracks) // 2]
    y = middle.end[1]
    crossing = shapely.intersection(inner.exterior, shapely.LineString([(30, y), (80, y)]))
    # the lower implement end meets the border 0.5 w cot 60 later than the centre line
    assert middle.end[0] - crossing.x == pytest.approx(over_covered_length_m(W, math.radians(60)))


def test_swaths_cover_the_whole_inner_area():
    field = Field.from_vertices([(0, 0), (70, 5), (60, 50), (5, 45)])
    layout = inner_tracks(field, width_m=W, inner_border_m=6.4, overlap_init_m=WO,
                          overlap_min_m=W_MIN, angle_rad=0.3)
    c, s = math.cos(0.3), math.sin(0.3)
    swaths = shapely.union_all([
        shapely.LineString([t.start, t.end]).buffer(0.5 * W, cap_style="flat")
        for t in layout.tracks
    ])
    assert all(t.direction == pytest.approx(0.3) for t in layout.tracks)
    assert all(t.end[0] - t.start[0] == pytest.approx(c * t.length_m) for t in layout.tracks)
    assert all(t.end[1] - t.start[1] == pytest.approx(s * t.length_m) for t in layout.tracks)
    assert layout.inner_area.difference(swaths).area == pytest.approx(0.0, abs=1e-6)


def test_empty_inner_area_gives_no_tracks():
    field = rectangle(20.0, 10.0)
    layout = inner_tracks(field, width_m=W, inner_border_m=6.4, overlap_init_m=WO,
                          overlap_min_m=W_MIN)
    assert layout.tracks == ()


def test_impossible_overlaps_are_refused():
    field = rectangle(60.0, 40.0)
    with pytest.raises(ConfigError, match="overlaps must satisfy"):
        inner_tracks(field, width_m=W, inner_border_m=6.4, overlap_init_m=0.05, overlap_min_m=0.07)
