"""Boundary conditioning: a surveyed levee becomes the polygon the planner works on."""

import math
from importlib.resources import files

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPoint, Point, Polygon
from shapely.geometry.polygon import orient

from paddy import field as field_module
from paddy.bench.corpus import generate
from paddy.errors import FieldError, PlanningError
from paddy.field import (
    MIN_AREA_M2,
    REFERENCE_FIELDS,
    SURVEY_TOLERANCE_M,
    BoundaryReport,
    Field,
    _survey_noise,
    condition_boundary,
    field_from_geojson,
    field_from_text,
    reference_field,
)
from paddy.geo import Georeference
from paddy.planning.tillage import TillageConfig, plan_tillage

RECTANGLE = [(0.0, 0.0), (60.0, 0.0), (60.0, 50.0), (0.0, 50.0)]
"""The true corners of a 60 x 50 m paddy, counter-clockwise, metres."""
L_SHAPE = [(0.0, 0.0), (60.0, 0.0), (60.0, 20.0), (30.0, 20.0), (30.0, 50.0), (0.0, 50.0)]
"""A really concave field: its inner corner at (30, 20) is 270 deg."""


def surveyed(
    corners, *, seed: int, spacing_m=(2.0, 3.0), noise_m=(0.01, 0.02)
) -> np.ndarray:
    """An RTK walk along the levee `corners` (counter-clockwise): a point every `spacing_m`
    metres along each edge, starting at its corner, each `noise_m` metres off in a random
    direction."""
    rng = np.random.default_rng(seed)
    corners = np.asarray(corners, dtype=float)
    walk = []
    for start, end in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        length = math.dist(start, end)
        along = 0.0
        while along < length - 1.0:
            walk.append(start + (end - start) * along / length)
            along += rng.uniform(*spacing_m)
    walk = np.array(walk)
    bearing = rng.uniform(0.0, 2.0 * math.pi, len(walk))
    offset = rng.uniform(*noise_m, len(walk))
    return walk + offset[:, None] * np.column_stack([np.cos(bearing), np.sin(bearing)])


def as_recorded(walk: np.ndarray, *, clockwise: bool) -> np.ndarray:
    """The walk as a rover file holds it: either way round, one point logged twice (0.4 mm
    apart) and the first point repeated at the end."""
    walk = walk[::-1] if clockwise else walk
    return np.vstack([walk[:5], walk[4] + [0.0004, 0.0], walk[5:], walk[:1]])


def vertices(polygon: Polygon) -> np.ndarray:
    return np.asarray(polygon.exterior.coords)[:-1]


def interior_angles_deg(polygon: Polygon) -> np.ndarray:
    return np.degrees(Field(polygon).interior_angles())


def assert_inner_approximation(raw_ring, polygon: Polygon) -> None:
    """`polygon` is a simple counter-clockwise polygon on or inside the raw levee."""
    raw = Polygon(raw_ring)
    assert polygon.is_valid and polygon.exterior.is_ccw
    assert raw.buffer(1e-9).contains(polygon)


def assert_passes_through(polygon: Polygon) -> None:
    """Conditioning `polygon` again, or its mirror image (as the tillage planner's clockwise
    frame builds it), changes no coordinate."""
    again, report = condition_boundary(vertices(polygon))
    assert np.array_equal(vertices(again), vertices(polygon))
    assert report == BoundaryReport(len(vertices(polygon)), len(vertices(polygon)), 0.0)
    mirrored = vertices(polygon) * [-1.0, 1.0]
    expected = vertices(orient(Polygon(mirrored), sign=1.0))
    assert np.array_equal(Field.from_vertices(mirrored).vertices, expected)


# --- a surveyed rectangle ----------------------------------------------------------------

@pytest.mark.parametrize("clockwise", [False, True], ids=["ccw", "cw"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_surveyed_rectangle_conditions_to_its_four_corners(seed, clockwise):
    walk = surveyed(RECTANGLE, seed=seed)
    polygon, report = condition_boundary(as_recorded(walk, clockwise=clockwise))
    corners = vertices(polygon)
    assert len(corners) == 4
    # each edge ends up at most 2 cm (the noise) inside its true line, plus the fitted
    # line's tilt: a corner moves about 2 cm * sqrt(2) = 2.8 cm inward
    errors = [min(math.dist(true, corner) for corner in corners) for true in RECTANGLE]
    assert max(errors) < 0.04
    assert interior_angles_deg(polygon) == pytest.approx([90.0] * 4, abs=0.1)
    assert Field(polygon).is_convex()
    assert_inner_approximation(walk, polygon)
    assert report.vertices_in == len(walk)  # the duplicate and the closing point not counted
    assert report.vertices_out == 4
    # raw points 2 cm outside a line 2 cm inside the true edge, plus the corners
    assert 0.02 < report.max_shift_m < SURVEY_TOLERANCE_M
    assert_passes_through(polygon)


def test_surveyed_rectangle_file_gives_a_convex_field_with_its_report_and_raw_levee():
    walk = surveyed(RECTANGLE, seed=3)
    origin = np.array([212900.0, 410200.0])
    text = "crs EPSG:5186\n" + "".join(f"{e:.4f} {n:.4f}\n" for e, n in walk + origin)
    field = field_from_text(text + "entrance 212920 410200\n", name="surveyed")
    assert len(field.vertices) == 4 and field.is_convex()
    assert field.boundary_report.vertices_in == len(walk)
    assert field.boundary_report.vertices_out == 4
    assert len(field.raw_boundary.exterior.coords) - 1 == len(walk)
    assert field.raw_boundary.buffer(1e-9).contains(field.boundary)
    # the entrance snaps onto the conditioned south edge, a few cm from where it was given
    edge = field.entrance.edge
    ends_en = field.georef.to_projected(field.vertices[[edge, (edge + 1) % 4]])
    assert ends_en[:, 1] == pytest.approx([410200.0] * 2, abs=0.05)
    assert field.boundary.exterior.distance(Point(field.entrance.xy)) < 1e-9
    assert math.dist(field.georef.to_projected(field.entrance.xy), (212920.0, 410200.0)) < 0.05


def test_surveyed_rectangle_as_geojson_conditions_the_same_way():
    georef = Georeference.centred_on(127.144, 36.289)
    lon, lat = georef.to_lonlat(surveyed(RECTANGLE, seed=4) - [30.0, 25.0])
    ring = [[x, y] for x, y in zip(lon, lat, strict=True)]
    field = field_from_geojson({"type": "Polygon", "coordinates": [[*ring, ring[0]]]})
    assert len(field.vertices) == 4 and field.is_convex()
    assert field.area_m2 == pytest.approx(3000.0, rel=0.005)


# --- what merges and what stays ----------------------------------------------------------

def test_an_exactly_collinear_vertex_is_removed():
    polygon, report = condition_boundary([(0, 0), (30, 0), (60, 0), (60, 50), (0, 50)])
    assert report == BoundaryReport(vertices_in=5, vertices_out=4, max_shift_m=0.0)
    assert sorted(map(tuple, vertices(polygon).round(9).tolist())) == sorted(RECTANGLE)


@pytest.mark.parametrize(
    ("offset_m", "kept"),
    [
        (-0.10, True),  # 10 cm out of the south edge: a bend beyond the tolerance
        (0.10, True),  # 10 cm into the field: a real (small) dent
        (-0.04, False),  # within the 5 cm tolerance: merged into the straight edge
        (0.04, False),
    ],
)
def test_a_vertex_off_a_straight_edge_stays_only_beyond_the_tolerance(offset_m, kept):
    ring = [(0.0, 0.0), (30.0, offset_m), *RECTANGLE[1:]]
    polygon, report = condition_boundary(ring)
    assert_inner_approximation(ring, polygon)
    if kept:
        assert np.array_equal(vertices(polygon), np.array(ring))
    else:
        assert report.vertices_out == 4
        # the merged edge lies on the chord (bulge out) or 4 cm in (dent in): inside
        assert report.max_shift_m == pytest.approx(abs(offset_m), abs=1e-9)


def test_a_noise_dent_disappears_but_a_real_inner_corner_stays():
    walk = surveyed(L_SHAPE, seed=5)
    polygon, report = condition_boundary(walk)
    assert report.vertices_out == 6
    angles = sorted(interior_angles_deg(polygon))
    assert angles == pytest.approx([90.0] * 5 + [270.0], abs=0.2)
    assert_inner_approximation(walk, polygon)
    assert_passes_through(polygon)


def test_a_real_concave_field_is_still_refused_by_the_tillage_planner():
    field = Field.from_vertices(surveyed(L_SHAPE, seed=6), name="ell")
    assert not field.is_convex()
    with pytest.raises(PlanningError, match=r"field 'ell' is concave \(interior angle 27\d"):
        plan_tillage(field, TillageConfig())


GENTLE_BEND = [(-1.92, -77.35), (68.57, -20.87), (5.96, 13.24), (-4.41, 18.4), (-49.6, -18.14)]
"""A pentagon whose levee bends by only 2.1 deg at (5.96, 13.24) (interior angle 177.9 deg):
one the generator of the property test below turned up, corners rounded to cm."""


def test_a_gentle_bend_that_the_noise_split_in_two_comes_back_as_one_corner():
    walk = surveyed(GENTLE_BEND, seed=57, noise_m=(0.0, 0.02))
    polygon, report = condition_boundary(walk)
    # merging within 5 cm plus the noise allowance (4 x 0.8 cm), Douglas-Peucker keeps a
    # point 1.2 m before the bend; the corner then moves to the surveyed point at the bend,
    # where the run splits best into two fitted edges (at 5 cm alone it kept that point and
    # one 2.8 m after the bend, and the point at the bend replaced both)
    assert report.vertices_out == 5
    assert interior_angles_deg(polygon) == pytest.approx(
        np.degrees(Field(Polygon(GENTLE_BEND)).interior_angles()), abs=0.2
    )
    assert_inner_approximation(walk, polygon)
    assert_passes_through(polygon)


def test_a_walk_that_crosses_itself_at_a_sliver_tip_is_refused_not_conditioned():
    # the old property strategy's falsifying example: a 133 m2 sliver with a 1.4 deg tip at
    # (-22.79, 49.59), where 2 cm of noise crosses the two sides of the walk
    sliver = [(18.356, -57.102), (-22.794, 49.589), (10.21, -42.442)]
    walk = surveyed(sliver, seed=25524, spacing_m=(0.3046875, 3.0), noise_m=(0.0, 0.02))
    with pytest.raises(FieldError, match=r"not a simple polygon: Self-intersection\[-22\.52"):
        condition_boundary(walk)


def test_a_dense_circle_keeps_its_roundness():
    bearing = np.linspace(0.0, 2.0 * math.pi, 400, endpoint=False)
    circle = 40.0 * np.column_stack([np.cos(bearing), np.sin(bearing)])
    polygon, report = condition_boundary(circle)
    assert report.vertices_in == 400 and report.vertices_out < 100
    # chords 5 cm deep (the tolerance) cut about 2/3 * 0.05 m * 251 m = 8 m2 of 5027 m2
    assert polygon.area == pytest.approx(Polygon(circle).area, rel=0.005)
    assert Field(polygon).is_convex()
    assert_inner_approximation(circle, polygon)
    assert_passes_through(polygon)


def test_zero_tolerance_only_normalises():
    recorded = as_recorded(surveyed(RECTANGLE, seed=7), clockwise=True)
    field = Field.from_vertices(recorded, tolerance_m=0.0)
    distinct = len(recorded) - 2  # the duplicate and the closing point
    assert field.boundary_report == BoundaryReport(distinct, distinct, 0.0)
    assert field.boundary.exterior.is_ccw
    assert np.array_equal(field.vertices, vertices(field.raw_boundary))


# --- surveyed rings of the bench corpus -------------------------------------------------

SURVEYED = generate(20, kinds=["surveyed"])
"""The first 20 surveyed rings of the bench corpus (seed 0): RTK walks of clean convex
paddies, points every 2-3 m with noise of sigma 1-2 cm per axis clipped at 3 sigma (so
single points lie up to 8.5 cm off the line, beyond the 5 cm tolerance), a third of them
with points logged twice."""


@pytest.mark.parametrize("item", SURVEYED, ids=lambda item: item.name)
def test_a_surveyed_corpus_ring_conditions_to_its_clean_corners_convex_and_inside(item):
    polygon, report = condition_boundary(item.vertices)
    assert report.vertices_out == len(item.reference)
    assert Field(polygon).is_convex()
    assert_inner_approximation(item.vertices, polygon)
    # the deepest point of an edge sets its line, the farthest outward one lies up to the
    # noise band beyond it: 2 * 3 sqrt(2) sigma (the clip); an acute corner moves in more,
    # which the tolerance covers here (at worst 0.82 of this bound over 800 corpus rings)
    assert report.max_shift_m < SURVEY_TOLERANCE_M + 6.0 * math.sqrt(2.0) * item.noise_sigma_m
    # the true levee within 15 cm: each edge at most the deepest noise (8.5 cm) inside its
    # line, an acute corner more, by 1 / sin(half its angle)
    assert Polygon(item.reference).exterior.hausdorff_distance(polygon.exterior) < 0.15
    assert_passes_through(polygon)


def test_the_noise_estimate_finds_the_survey_sigma_and_none_on_a_noise_free_ring():
    for item in SURVEYED:
        assert 0.5 < _survey_noise(item.vertices) / item.noise_sigma_m < 2.0, item.name
    bearing = np.linspace(0.0, 2.0 * math.pi, 120, endpoint=False)
    ellipse = np.column_stack([50.0 * np.cos(bearing), 35.0 * np.sin(bearing)])
    noise_free = [item.reference for item in SURVEYED] + [ellipse, np.array(L_SHAPE)] + [
        reference_field(name).vertices for name in REFERENCE_FIELDS
    ]
    assert [_survey_noise(ring) for ring in noise_free] == [0.0] * len(noise_free)


def test_where_fitted_edges_would_leave_the_levee_only_those_keep_their_points(
    monkeypatch, caplog
):
    # without the noise allowance, 5 cm merges only part of the noise: the fitted edges
    # meet at reflex vertices of 180-184 deg, some outside the levee; those edges keep
    # their surveyed points, the rest of the ring is merged (the whole ring used to stay)
    monkeypatch.setattr(field_module, "NOISE_ALLOWANCE_SIGMA", 0.0)
    item = SURVEYED[7]  # a triangle walked with 63 points, sigma 1.9 cm
    polygon, report = condition_boundary(item.vertices)
    assert_inner_approximation(item.vertices, polygon)
    assert report.vertices_in == 63 and report.vertices_out < 63 // 2
    assert "would leave the levee or break the polygon" in caplog.text


# --- behaviour kept ----------------------------------------------------------------------

def data_file_vertices(name: str) -> np.ndarray:
    """A reference field's vertices read straight from its data file, in the local frame
    (origin: floor of the smallest coordinates), oriented counter-clockwise."""
    text = (files("paddy") / "data" / f"{name}.txt").read_text(encoding="utf-8")
    rows = [line.split("#", 1)[0].split() for line in text.splitlines()]
    en = np.array([[float(e), float(n)] for e, n, *_ in (r for r in rows if len(r) == 2)
                   if e not in ("crs", "entrance")])
    local = en - np.floor(en.min(axis=0))
    return vertices(orient(Polygon(local), sign=1.0))


@pytest.mark.parametrize("name", REFERENCE_FIELDS)
def test_reference_fields_keep_their_vertices_bitwise(name):
    field = reference_field(name)
    assert np.array_equal(field.vertices, data_file_vertices(name))
    assert field.boundary_report == BoundaryReport(len(field.vertices), len(field.vertices), 0.0)
    assert np.array_equal(vertices(field.raw_boundary), field.vertices)
    assert_passes_through(field.boundary)


def test_report_as_dict_is_what_summary_json_holds():
    report = BoundaryReport(vertices_in=87, vertices_out=4, max_shift_m=0.031)
    assert report.as_dict() == {"vertices_in": 87, "vertices_out": 4, "max_shift_m": 0.031}


@pytest.mark.parametrize(
    ("ring", "message"),
    [
        ([(0, 0), (60, 0), (60, 50), (30, 0), (0, 50)],
         r"not a simple polygon: Ring Self-intersection\[30 0\]"),
        ([(0, 0), (60, 0), (float("nan"), 50), (0, 50)], r"vertex 2 \(nan, 50.0\) is not finite"),
        ([(0, 0), (60, 0)], "at least 3 distinct vertices, got 2"),
    ],
)
def test_unusable_rings_are_refused_quoting_the_given_coordinates(ring, message):
    with pytest.raises(FieldError, match=message):
        condition_boundary(ring)


@pytest.mark.parametrize("tolerance_m", [-0.01, math.nan])
def test_a_negative_or_nan_tolerance_is_refused(tolerance_m):
    with pytest.raises(FieldError, match=r"boundary tolerance .* must be a finite value >= 0"):
        condition_boundary(RECTANGLE, tolerance_m=tolerance_m)


# --- property: random convex fields, surveyed -------------------------------------------

NOISE_M = 0.02
"""Largest survey noise the property strategy draws, metres."""
MIN_CORNER_DEG = 30.0
"""Sharpest corner the property strategy draws: no paddy has a sliver tip, and at one of a
degree or two 2 cm of noise makes the walk cross itself (a ring refused, not conditioned)."""


@st.composite
def surveyed_convex_fields(draw):
    """A random convex paddy of 3-8 corners, 20-160 m across, at least 2 * MIN_AREA_M2 (its
    inner approximation must still be a field) with no corner sharper than MIN_CORNER_DEG,
    walked with 0.3-4 m spacing and up to NOISE_M of noise, either way round: (raw ring,
    true corners)."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(3, 8))
    corners = np.array(RECTANGLE)
    for _ in range(100):  # corners drawn from the seed until they make a paddy
        bearing = np.sort(rng.uniform(0.0, 2.0 * math.pi, n))
        radius = rng.uniform(10.0, 80.0, n)
        hull = MultiPoint(radius[:, None] * np.column_stack([np.cos(bearing), np.sin(bearing)]))
        hull = hull.convex_hull
        if isinstance(hull, Polygon) and hull.area >= 2.0 * MIN_AREA_M2:
            hull = orient(hull, sign=1.0)
            if interior_angles_deg(hull).min() >= MIN_CORNER_DEG:
                corners = vertices(hull)
                break
    spacing = (draw(st.floats(0.3, 2.0)), draw(st.floats(2.0, 4.0)))
    walk = surveyed(corners, seed=seed, spacing_m=spacing, noise_m=(0.0, NOISE_M))
    return (walk[::-1] if draw(st.booleans()) else walk), corners


@settings(max_examples=200, deadline=None, derandomize=True)
@given(surveyed_convex_fields())
def test_conditioning_a_surveyed_convex_field_is_valid_inside_and_idempotent(case):
    ring, corners = case
    assert Polygon(ring).is_valid  # the strategy's promise: a simple levee walk
    polygon, report = condition_boundary(ring)
    assert_inner_approximation(ring, polygon)
    assert report.vertices_out <= len(corners)
    # what an inner approximation may lose is a strip along the levee: each edge lies at
    # most the noise inside its true line, a merged dent at most the tolerance more
    field = Polygon(corners)
    assert field.area - polygon.area <= field.length * (NOISE_M + SURVEY_TOLERANCE_M)
    assert_passes_through(polygon)
