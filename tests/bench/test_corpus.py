"""The seeded field corpus of `paddy bench fields`: reproducible, and every field of each
kind has the shape its kind promises."""

import math

import numpy as np
import pytest
from shapely.geometry import LinearRing, LineString, Point, Polygon

from paddy.bench import corpus
from paddy.bench.corpus import KINDS, generate
from paddy.errors import ConfigError
from paddy.field import Field

COUNT = 30
FIELDS = generate(COUNT, seed=11)
BY_KIND = {kind: [f for f in FIELDS if f.kind == kind] for kind in KINDS}
CLEAN = {f.name: f for f in BY_KIND["clean"]}


def _steps(ring: np.ndarray) -> np.ndarray:
    return np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)


# --- reproducible, counted, named -----------------------------------------------------------


def test_the_same_seed_gives_the_same_corpus_and_another_seed_another():
    again, other = generate(COUNT, seed=11), generate(COUNT, seed=12)
    assert [f.name for f in again] == [f.name for f in FIELDS]
    for a, b in zip(FIELDS, again, strict=True):
        np.testing.assert_array_equal(a.vertices, b.vertices)
        np.testing.assert_array_equal(a.reference, b.reference)
    assert not np.array_equal(FIELDS[0].vertices, other[0].vertices)


def test_each_kind_has_count_fields_named_by_kind_and_index():
    assert [len(BY_KIND[k]) for k in KINDS] == [COUNT] * 4
    assert [f.name for f in BY_KIND["surveyed"][:2]] == ["surveyed-000", "surveyed-001"]
    assert [f.kind for f in FIELDS] == [k for k in KINDS for _ in range(COUNT)]


def test_a_kind_asked_for_alone_is_the_same_as_in_the_whole_corpus():
    alone = generate(COUNT, seed=11, kinds=["kinked", "dense"])
    assert [f.kind for f in alone] == ["dense"] * COUNT + ["kinked"] * COUNT  # KINDS order
    for field in alone:
        twin = next(f for f in FIELDS if f.name == field.name)
        np.testing.assert_array_equal(field.vertices, twin.vertices)


@pytest.mark.parametrize(("count", "kinds", "match"), [
    (-1, KINDS, "count must be >= 0"),
    (2, ["clean", "round"], "unknown corpus kind"),
])
def test_a_bad_request_is_refused_by_name(count, kinds, match):
    with pytest.raises(ConfigError, match=match):
        generate(count, kinds=kinds)


# --- clean: convex paddies, no slivers --------------------------------------------------------


@pytest.mark.parametrize("item", BY_KIND["clean"], ids=lambda f: f.name)
def test_a_clean_polygon_is_a_convex_paddy_of_3_to_12_corners_and_0_1_to_5_ha(item):
    field = Field.from_vertices(item.vertices, tolerance_m=0.0)
    assert field.is_convex()
    assert 3 <= len(field.vertices) == len(item.vertices) <= 12
    assert 1_000.0 <= field.area_m2 <= 50_000.0
    angles = np.degrees(field.interior_angles())
    assert angles.min() >= 45.0 - 1e-9 and angles.max() <= 170.0 + 1e-9
    assert corpus.aspect_ratio(item.vertices) <= 4.0
    assert _steps(item.vertices).min() >= 5.0
    np.testing.assert_array_equal(item.reference, item.vertices)
    assert item.source == item.name


def test_clean_polygons_spread_over_corners_and_areas():
    corners = {len(f.vertices) for f in BY_KIND["clean"]}
    areas = [Polygon(f.vertices).area for f in BY_KIND["clean"]]
    assert len(corners) >= 6
    assert min(areas) < 3_000.0 and max(areas) > 20_000.0  # log-uniform over 1000-50000 m2


# --- surveyed: the rover walk of clean polygon i ---------------------------------------------


@pytest.mark.parametrize("item", BY_KIND["surveyed"], ids=lambda f: f.name)
def test_a_surveyed_ring_is_its_clean_polygon_sampled_every_2_to_3_m_with_cm_noise(item):
    clean = CLEAN[item.source]
    assert item.source == item.name.replace("surveyed", "clean")
    np.testing.assert_array_equal(item.reference, clean.vertices)
    assert 0.01 <= item.noise_sigma_m <= 0.02
    clip = 3.0 * item.noise_sigma_m  # per axis
    # every point lies within the clipped noise of the clean levee
    levee = LinearRing(clean.vertices)
    offsets = np.array([levee.distance(Point(p)) for p in item.vertices])
    assert offsets.max() <= math.sqrt(2.0) * clip + 1e-9
    assert 0.2 * item.noise_sigma_m < np.sqrt(np.mean(offsets**2))  # noise there is
    # steps 2-3 m apart (moved by the noise at both ends), but for the points logged twice
    steps = _steps(item.vertices)
    twice = steps < 1.0
    assert np.count_nonzero(twice) == item.duplicates
    assert steps[twice].max(initial=0.0) <= 2.0 * math.sqrt(2.0) * clip
    assert 2.0 - 2.0 * math.sqrt(2.0) * clip <= steps[~twice].min()
    assert steps[~twice].max() <= 3.0 + 2.0 * math.sqrt(2.0) * clip
    # every corner walked; a valid ring of the same area to the noise
    assert Polygon(item.vertices).is_valid
    assert Polygon(item.vertices).area == pytest.approx(Polygon(clean.vertices).area, rel=1e-3)
    Field.from_vertices(item.vertices, tolerance_m=0.0)


def test_about_one_surveyed_ring_in_three_has_points_logged_twice():
    with_duplicates = sum(f.duplicates > 0 for f in generate(90, seed=5, kinds=["surveyed"]))
    assert 15 <= with_duplicates <= 45


# --- dense: circles and ellipses -------------------------------------------------------------


@pytest.mark.parametrize("item", BY_KIND["dense"], ids=lambda f: f.name)
def test_a_dense_field_is_a_convex_circle_or_ellipse_of_40_to_400_vertices(item):
    assert 40 <= len(item.vertices) <= 400
    field = Field.from_vertices(item.vertices, tolerance_m=0.0)
    assert field.is_convex() and len(field.vertices) == len(item.vertices)
    radii = np.hypot(*(item.vertices - item.vertices.mean(axis=0)).T)
    assert radii.min() >= 25.0 - 1e-6 and radii.max() <= 60.0 + 1e-6
    np.testing.assert_array_equal(item.reference, item.vertices)


def test_dense_fields_are_both_circles_and_ellipses():
    spread = [np.ptp(np.hypot(*(f.vertices - f.vertices.mean(axis=0)).T))
              for f in BY_KIND["dense"]]
    assert min(spread) < 1e-6 < 1.0 < max(spread)


# --- kinked: one vertex just outside an edge's midpoint --------------------------------------


@pytest.mark.parametrize("item", BY_KIND["kinked"], ids=lambda f: f.name)
def test_a_kinked_field_is_its_clean_polygon_with_one_vertex_outside_an_edge_midpoint(item):
    clean = CLEAN[item.source]
    assert len(item.vertices) == len(clean.vertices) + 1
    added = [p for p in item.vertices if not (np.abs(clean.vertices - p).sum(axis=1) == 0).any()]
    assert len(added) == 1
    kink = Point(added[0])
    assert not Polygon(clean.vertices).contains(kink)
    assert LinearRing(clean.vertices).distance(kink) == pytest.approx(item.kink_offset_m)
    assert 0.05 <= item.kink_offset_m <= 0.5
    # it sits across from the midpoint of the edge its neighbours span
    k = next(i for i, p in enumerate(item.vertices) if np.array_equal(p, added[0]))
    a, b = item.vertices[k - 1], item.vertices[(k + 1) % len(item.vertices)]
    edge = LineString([a, b])
    foot = np.asarray(edge.interpolate(edge.project(kink)).coords[0])
    np.testing.assert_allclose(foot, 0.5 * (a + b), atol=1e-6)
    assert Field.from_vertices(item.vertices, tolerance_m=0.0).is_convex()
    np.testing.assert_array_equal(item.reference, item.vertices)
