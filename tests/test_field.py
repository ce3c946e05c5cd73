"""Field input: reference fields, GeoJSON and projected text readers, refusals by message;
properties: random convex fields parse and round trip, random garbage is refused in one line."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, MultiPoint, Point, Polygon
from shapely.geometry.polygon import orient

from paddy.errors import FieldError
from paddy.field import (
    MIN_AREA_M2,
    REFERENCE_FIELDS,
    SURVEY_TOLERANCE_M,
    Field,
    default_field,
    field_from_geojson,
    field_from_text,
    read_field,
    reference_field,
)

FIXTURES = Path(__file__).parent / "fixtures"
SQUARE = "212900 410200\n212950 410200\n212950 410250\n212900 410250\n"
"""A 50 x 50 m field in the projected text format."""


def square_lonlat(*, size_deg: float = 0.0005) -> list[list[float]]:
    """A closed ring of about 45 x 55 m near the dissertation's fields (lon, lat)."""
    lon, lat = 127.144, 36.289
    return [[lon, lat], [lon + size_deg, lat], [lon + size_deg, lat + size_deg],
            [lon, lat + size_deg], [lon, lat]]


def polygon(ring, *holes):
    return {"type": "Polygon", "coordinates": [ring, *holes]}


def write(tmp_path: Path, name: str, content: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return path


# --- reference fields ----------------------------------------------------------------------

@pytest.mark.parametrize(
    ("name", "area_m2"),
    [
        ("triangle", 3020.3),
        ("quadrilateral", 3451.3),
        ("pentagon", 4361.3),
        ("trapezoid", 586.7),
        ("rectangle", 3167.3),
        ("field_test", 57.3 * 55.3),
        ("ten_ha", 100_000.0),
    ],
)
def test_reference_field_loads_with_its_stated_area(name, area_m2):
    field = reference_field(name)
    assert field.name == name
    assert field.area_m2 == pytest.approx(area_m2, abs=0.1)
    assert field.georef is not None and field.georef.crs == "EPSG:5186"


@pytest.mark.parametrize("name", REFERENCE_FIELDS)
def test_reference_field_is_a_plausible_paddy(name):
    field = reference_field(name)
    angles = np.degrees(field.interior_angles())
    edges = np.hypot(*field.edge_vectors().T)
    assert field.is_convex()
    assert angles.min() > 55.0 and angles.max() < 125.0
    assert edges.min() > 15.0  # no sliver edges
    entrance = Point(field.entrance.x, field.entrance.y)
    assert field.boundary.exterior.distance(entrance) == pytest.approx(0.0, abs=1e-9)
    corners = [Point(v).distance(entrance) for v in field.vertices]
    assert min(corners) >= 4.0  # on an edge, clear of the corners
    lon, lat = field.georef.to_lonlat(field.vertices)
    assert np.all((lon > 126.9) & (lon < 127.4) & (lat > 36.1) & (lat < 36.5))  # Chungnam


def test_trapezoid_has_the_dissertations_corner_angles():
    angles = np.degrees(reference_field("trapezoid").interior_angles())
    assert angles == pytest.approx([61.6, 102.3, 76.8, 119.3], abs=0.01)


def test_field_test_rectangle_is_57_3_by_55_3_m_with_its_entrance_near_a_corner():
    field = reference_field("field_test")
    assert np.hypot(*field.edge_vectors().T) == pytest.approx([57.3, 55.3, 57.3, 55.3], abs=1e-3)
    assert np.degrees(field.interior_angles()) == pytest.approx([90.0] * 4, abs=1e-3)
    assert min(Point(v).distance(Point(field.entrance.xy)) for v in field.vertices) < 10.0


def test_reference_field_origin_is_the_floor_of_the_smallest_coordinates():
    field = reference_field("pentagon")
    absolute = field.georef.to_projected(field.vertices)
    assert (field.georef.origin_e, field.georef.origin_n) == tuple(np.floor(absolute.min(axis=0)))
    assert field.vertices.min(axis=0) == pytest.approx([0.5, 0.5], abs=0.5)


def test_default_field_is_the_pentagon():
    field = default_field()
    assert field.name == "pentagon"
    assert field.area_m2 == pytest.approx(4361.3, abs=0.1)


def test_unknown_reference_field_is_refused_with_the_known_names():
    with pytest.raises(FieldError, match="unknown reference field 'hexagon'; known: triangle"):
        reference_field("hexagon")


# --- GeoJSON -------------------------------------------------------------------------------

def test_geojson_pentagon_round_trips_the_projected_area_and_entrance():
    projected = reference_field("pentagon")
    field = read_field(FIXTURES / "pentagon.geojson")
    assert field.name == "pentagon"
    assert field.area_m2 == pytest.approx(projected.area_m2, rel=0.005)
    assert field.entrance.edge == projected.entrance.edge
    assert field.georef.origin_e == 0.0 and "+proj=tmerc" in field.georef.crs
    centroid = field.boundary.centroid  # the projection is tangent at the polygon centroid
    assert (centroid.x, centroid.y) == pytest.approx((0.0, 0.0), abs=0.01)
    lon, lat = field.georef.to_lonlat(field.vertices)
    expected_lon, expected_lat = projected.georef.to_lonlat(projected.vertices)
    assert lon == pytest.approx(expected_lon, abs=1e-8)
    assert lat == pytest.approx(expected_lat, abs=1e-8)


@pytest.mark.parametrize(
    "wrap",
    [
        pytest.param(lambda g: g, id="Polygon"),
        pytest.param(lambda g: {"type": "Feature", "properties": {}, "geometry": g}, id="Feature"),
        pytest.param(
            lambda g: {"type": "FeatureCollection", "features": [
                {"type": "Feature", "properties": {"note": "gate"},
                 "geometry": {"type": "Point", "coordinates": [127.1, 36.2]}},
                {"type": "Feature", "properties": {}, "geometry": g},
            ]},
            id="FeatureCollection with one polygon",
        ),
        pytest.param(
            lambda g: {"type": "MultiPolygon", "coordinates": [g["coordinates"]]},
            id="single-part MultiPolygon",
        ),
    ],
)
def test_geojson_forms_give_the_same_field(wrap):
    field = field_from_geojson(wrap(polygon(square_lonlat())))
    reference = field_from_geojson(polygon(square_lonlat()))
    assert field.area_m2 == pytest.approx(reference.area_m2)
    # 0.0005 deg: 44.9 m east (cos 36.289 deg) x 55.5 m north
    assert field.area_m2 == pytest.approx(44.86 * 55.46, rel=0.005)


def test_geojson_entrance_option_overrides_the_property():
    ring = square_lonlat()
    feature = {"type": "Feature", "properties": {"entrance": [127.14425, 36.289], "name": "sq"},
               "geometry": polygon(ring)}
    from_property = field_from_geojson(feature)
    from_option = field_from_geojson(feature, entrance=(127.1445, 36.28925), name="other")
    assert from_property.name == "sq" and from_option.name == "other"
    assert from_property.entrance.edge == 0  # on the south edge
    assert from_option.entrance.edge == 1  # on the east edge


# --- projected text ------------------------------------------------------------------------

@pytest.mark.parametrize(
    "text",
    [
        pytest.param(SQUARE, id="whitespace"),
        pytest.param(SQUARE.replace(" ", ", "), id="comma separated"),
        pytest.param("easting,northing\n" + SQUARE.replace(" ", ","), id="CSV header"),
        pytest.param("# levee corners, RTK\n\n" + SQUARE.replace("\n", "  # corner\n"),
                     id="comments and blank lines"),
        pytest.param(SQUARE + "212900 410200\n", id="closing vertex repeated"),
        pytest.param("".join(reversed(SQUARE.splitlines(keepends=True))), id="clockwise"),
        pytest.param(SQUARE.replace("410200\n", "410200\n212950.0004 410200\n", 1),
                     id="duplicate vertex"),
    ],
)
def test_text_variants_give_the_same_normalised_field(text):
    field = field_from_text(text)
    assert field.area_m2 == pytest.approx(2500.0, abs=0.05)
    assert len(field.vertices) == 4
    assert field.boundary.exterior.is_ccw
    assert (field.georef.origin_e, field.georef.origin_n) == (212900.0, 410200.0)
    assert field.georef.crs is None


def test_text_crs_and_entrance_lines_are_read_and_options_override_them(tmp_path):
    path = write(tmp_path, "square.txt", "crs EPSG:5186\n" + SQUARE + "entrance 212920 410200\n")
    from_file = read_field(path)
    assert from_file.name == "square"
    assert from_file.georef.crs == "EPSG:5186"
    assert (from_file.entrance.x, from_file.entrance.y) == pytest.approx((20.0, 0.0))
    overridden = read_field(path, crs="EPSG:5179", entrance=(212950.0, 410230.0), name="sq")
    assert overridden.name == "sq" and overridden.georef.crs == "EPSG:5179"
    assert overridden.entrance.edge == 1


@pytest.mark.parametrize(
    ("entrance_en", "edge"),
    [
        ((212925.0, 410199.7), 0),  # 0.3 m outside the south edge
        ((212950.2, 410230.0), 1),  # 0.2 m outside the east edge
        ((212930.0, 410249.6), 2),  # 0.4 m inside the north edge
        ((212900.0, 410210.0), 3),  # on the west edge
    ],
)
def test_entrance_is_snapped_onto_the_right_edge(entrance_en, edge):
    field = field_from_text(SQUARE, entrance=entrance_en)
    assert field.entrance.edge == edge
    start, end = field.vertices[edge], field.vertices[(edge + 1) % 4]
    assert LineString([start, end]).distance(Point(field.entrance.xy)) == pytest.approx(0.0)


def test_concave_field_is_accepted_at_construction():
    l_shape = "0 0\n60 0\n60 20\n30 20\n30 50\n0 50\n"
    field = field_from_text(l_shape)
    assert not field.is_convex()
    assert field.area_m2 == pytest.approx(60 * 20 + 30 * 30)


# --- refusals ------------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        # files
        ("field.txt", None, r"cannot read field file .*field\.txt"),
        ("field.bin", b"\x89PNG\r\n\x1a\n\xff\xfe\x00", "unknown field format"),
        ("field.kml", "<kml><Placemark/></kml>", "unknown field format '.kml'"),
        ("notes.txt", "# just a comment\n", "no 'easting northing' vertex lines"),
        # projected text
        ("two.txt", "212900 410200\n212950 410200\n", "at least 3 vertices, got 2"),
        ("bowtie.txt", "0 0\n60 0\n0 50\n60 50\n",
         "self-intersection: the edge line 2 -> line 3 crosses the edge line 4 -> line 1"),
        ("touching.txt", "0 0\n60 0\n60 50\n30 0\n0 50\n",
         r"not a simple polygon: Ring Self-intersection\[30 0\]"),  # a vertex on an edge
        ("tiny.txt", "212900 410200\n212905 410200\n212905 410205\n",
         "field area 12.5 m2 is below 50 m2; are the coordinates in metres"),
        ("nan.txt", "212900 410200\n212950 nan\n212950 410250\n", r"line 2: \(212950.0, nan\)"),
        ("inf.txt", "212900 410200\ninf 410200\n212950 410250\n",
         r"line 2: \(inf, 410200.0\) is not a finite point"),
        ("degrees.txt", "127.1438 36.2889\n127.1446 36.2890\n127.1447 36.2894\n",
         "line 1: .* looks like lon/lat degrees"),
        ("latlon.txt", "36.2889 127.1438\n36.2890 127.1446\n36.2894 127.1447\n",
         "looks like lon/lat degrees"),
        ("words.txt", SQUARE + "212900 north\n", "line 5: cannot read '212900 north'"),
        ("three.txt", "212900 410200 12.5\n", "line 1: expected 'easting northing'"),
        ("entrance.txt", SQUARE + "entrance 212920\n", "line 5: expected 'entrance E N'"),
        ("far.txt", SQUARE + "entrance 212925 410225\n", "entrance .* from the levee"),
        # GeoJSON
        ("bad.geojson", '{"type": "Polygon", "coordinates": [[', "not valid JSON"),
        ("point.geojson", json.dumps({"type": "Point", "coordinates": [127.1, 36.2]}),
         "'Point' is not a field"),
        ("hole.geojson", json.dumps(polygon(square_lonlat(), square_lonlat(size_deg=0.0001))),
         r"1 hole\(s\): holes \(in-field obstacles\) are not supported"),
        ("multi.geojson", json.dumps({"type": "MultiPolygon", "coordinates": [
            [square_lonlat()], [square_lonlat(size_deg=0.0002)]]}),
         "MultiPolygon with 2 parts"),
        ("two.geojson", json.dumps({"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {}, "geometry": polygon(square_lonlat())}] * 2}),
         "exactly one polygon feature, found 2"),
        ("metres.geojson", json.dumps(polygon([[212900, 410200], [212950, 410200],
                                               [212950, 410250], [212900, 410200]])),
         r"vertex 0 \(212900.0, 410200.0\) is not WGS84 lon/lat"),
        ("nan.geojson", '{"type": "Polygon", "coordinates": [[[127.1, 36.2], [NaN, 36.2], '
                        '[127.2, 36.3], [127.1, 36.2]]]}', r"vertex 1 \(nan, 36.2\) is not finite"),
        ("bowtie.geojson", json.dumps(polygon([[127.144, 36.289], [127.145, 36.289],
                                               [127.144, 36.2895], [127.145, 36.2895]])),
         "self-intersection: the edge vertex 1 -> vertex 2 crosses the edge vertex 3 -> vertex 0"),
        ("line.geojson", json.dumps(polygon([[127.144, 36.289], [127.145, 36.289]])),
         "at least 3 vertices, got 2"),
        ("tiny.geojson", json.dumps(polygon(square_lonlat(size_deg=0.00005))),
         "area .* is below 50 m2"),
        ("crs.geojson", json.dumps({**polygon(square_lonlat()), "crs": {
            "type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::5186"}}}),
         "is not WGS84"),
        ("crs_string.geojson", json.dumps({**polygon(square_lonlat()), "crs": "EPSG:4326"}),
         "GeoJSON crs must be an object"),
        ("properties.geojson", json.dumps({"type": "Feature", "properties": [["name", "a"]],
                                           "geometry": polygon(square_lonlat())}),
         "GeoJSON Feature properties must be an object"),
    ],
)
def test_bad_field_input_is_refused_with_a_message_naming_the_problem(
    tmp_path, name, content, message
):
    path = tmp_path / name if content is None else write(tmp_path, name, content)
    with pytest.raises(FieldError, match=message) as error:
        read_field(path)
    assert str(path) in str(error.value)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("self_intersecting.txt", "self-intersection: the edge line 3 -> line 4 crosses"),
        ("degrees.txt", "line 2: .* looks like lon/lat degrees"),
    ],
)
def test_bad_fixture_files_are_refused(name, message):
    with pytest.raises(FieldError, match=message):
        read_field(FIXTURES / name)


def test_crs_option_is_refused_for_geojson():
    with pytest.raises(FieldError, match="GeoJSON, which is always WGS84"):
        read_field(FIXTURES / "pentagon.geojson", crs="EPSG:5186")


def test_geojson_degrees_check_names_the_vertex_on_the_entrance_too():
    feature = {"type": "Feature", "properties": {"entrance": [212900.0, 410200.0]},
               "geometry": polygon(square_lonlat())}
    with pytest.raises(FieldError, match=r"entrance .* is not WGS84 lon/lat"):
        field_from_geojson(feature)


def test_field_area_uses_metres_not_degrees():
    field = field_from_geojson(polygon(square_lonlat()))
    assert field.area_m2 > 1000.0
    assert math.isclose(field.georef.origin_n, 0.0)


# --- properties: random convex rings parse, round trip, and garbage is refused in one line -------

PROPERTY = settings(max_examples=100, deadline=None, derandomize=True)


@st.composite
def convex_rings(draw, *, min_radius: float = 10.0, max_radius: float = 100.0) -> np.ndarray:
    """A convex ring (n, 2) of 3-8 corners about the origin, counter-clockwise, no corner
    sharper than 20 deg, at least twice MIN_AREA_M2 in the drawn units (metres, or degrees
    scaled by the caller)."""
    n = draw(st.integers(3, 8))
    angles = sorted(draw(st.lists(st.floats(0.0, 2.0 * math.pi, exclude_max=True),
                                  min_size=n, max_size=n, unique=True)))
    radii = draw(st.lists(st.floats(min_radius, max_radius), min_size=n, max_size=n))
    hull = MultiPoint([(r * math.cos(a), r * math.sin(a))
                       for r, a in zip(radii, angles, strict=True)]).convex_hull
    assume(isinstance(hull, Polygon) and hull.area >= 2.0 * MIN_AREA_M2 * (min_radius / 10.0)**2)
    ring = np.asarray(orient(hull, sign=1.0).exterior.coords)[:-1]
    edges = np.roll(ring, -1, axis=0) - ring
    incoming = np.roll(edges, 1, axis=0)
    turn = np.arctan2(incoming[:, 0] * edges[:, 1] - incoming[:, 1] * edges[:, 0],
                      np.einsum("ij,ij->i", incoming, edges))
    assume(np.degrees(math.pi - turn).min() >= 20.0)
    return ring


def field_text(points: np.ndarray, *, separator: str = " ", closed: bool = False) -> str:
    """The projected text format of `points` (E, N metres), exact (repr) coordinates."""
    rows = [*points, points[0]] if closed else list(points)
    return "".join(f"{float(e)!r}{separator}{float(n)!r}\n" for e, n in rows)


@PROPERTY
@given(convex_rings(), st.floats(1e5, 9e5), st.floats(1e5, 9e5), st.sampled_from([" ", ",", "\t"]),
       st.booleans(), st.booleans())
def test_a_random_convex_field_in_the_text_format_parses_and_round_trips(
    ring, east, north, separator, clockwise, closed
):
    points = (ring[::-1] if clockwise else ring) + np.array([east, north])
    field = field_from_text(field_text(points, separator=separator, closed=closed))
    assert field.is_convex() and field.boundary.exterior.is_ccw
    assert (field.georef.origin_e, field.georef.origin_n) == tuple(np.floor(points.min(axis=0)))
    # conditioned: on or inside the levee as given, a strip of the 5 cm tolerance at most less
    drawn = Polygon(ring)
    assert field.area_m2 <= drawn.area + 1e-6
    assert field.area_m2 >= drawn.area - drawn.length * SURVEY_TOLERANCE_M
    # written back in the format (projected coordinates) it reads as the same field
    again = field_from_text(field_text(field.georef.to_projected(field.vertices)))
    assert again.georef == field.georef
    assert again.vertices == pytest.approx(field.vertices, abs=1e-9)


@PROPERTY
@given(convex_rings(min_radius=1e-4, max_radius=1e-3), st.floats(126.0, 129.5),
       st.floats(34.0, 38.5))
def test_a_random_convex_field_in_geojson_parses_and_round_trips(ring, lon, lat):
    lonlat = ring + np.array([lon, lat])  # 10-100 m across in Korea
    field = field_from_geojson(polygon([*lonlat.tolist(), lonlat[0].tolist()]))
    assert field.is_convex() and field.area_m2 >= MIN_AREA_M2
    assert field.georef.lonlat_input and field.georef.origin_e == 0.0
    # the field's own corners as GeoJSON give the same corners again
    corners = np.column_stack(field.georef.to_lonlat(field.vertices))
    again = field_from_geojson(polygon([*corners.tolist(), corners[0].tolist()]))
    assert len(again.vertices) == len(field.vertices)
    assert again.area_m2 == pytest.approx(field.area_m2, rel=1e-6)
    assert np.column_stack(again.georef.to_lonlat(again.vertices)) == pytest.approx(
        corners, abs=1e-9)


@PROPERTY
@given(convex_rings(), st.booleans())
def test_a_random_convex_ring_makes_a_field_whose_vertices_make_it_again(ring, clockwise):
    field = Field.from_vertices(ring[::-1] if clockwise else ring)
    assert field.is_convex() and field.boundary.exterior.is_ccw
    assert np.array_equal(Field.from_vertices(field.vertices).vertices, field.vertices)


def assert_refused_in_one_line(parse) -> None:
    """`parse()` gives a field or raises a FieldError of one line; nothing else."""
    try:
        parse()
    except FieldError as exc:
        assert "\n" not in str(exc) and str(exc), repr(str(exc))


JSON = st.recursive(
    st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(
        st.sampled_from(["type", "coordinates", "geometry", "features", "properties", "crs",
                         "entrance", "name", "Polygon", "Feature"]), inner, max_size=5),
    max_leaves=30,
)
GEOJSON_TYPES = st.sampled_from(["Polygon", "MultiPolygon", "Feature", "FeatureCollection",
                                 "Point", ""])


@PROPERTY
@given(st.text(max_size=300))
def test_random_text_is_a_field_or_a_one_line_field_error(text):
    assert_refused_in_one_line(lambda: field_from_text(text))


@PROPERTY
@given(st.binary(max_size=300), st.sampled_from(["field.txt", "field.geojson", "field.kml", "f"]))
def test_random_bytes_in_a_file_are_a_field_or_a_one_line_field_error(tmp_path_factory, content,
                                                                       name):
    path = tmp_path_factory.mktemp("garbage") / name
    path.write_bytes(content)
    assert_refused_in_one_line(lambda: read_field(path))


@PROPERTY
@given(JSON, GEOJSON_TYPES, JSON)
def test_random_json_is_a_field_or_a_one_line_field_error(obj, kind, coordinates):
    assert_refused_in_one_line(lambda: field_from_geojson(obj))
    geometry = {"type": kind, "coordinates": coordinates}
    assert_refused_in_one_line(lambda: field_from_geojson(geometry))
    feature = {"type": "Feature", "geometry": geometry, "properties": obj}
    assert_refused_in_one_line(lambda: field_from_geojson(feature))
    assert_refused_in_one_line(lambda: field_from_geojson({**geometry, "crs": obj}))


@PROPERTY
@given(st.lists(st.lists(st.floats() | st.integers(-10**6, 10**6), max_size=3), max_size=8))
def test_random_vertices_are_a_field_or_a_one_line_field_error(vertices):
    assert_refused_in_one_line(lambda: Field.from_vertices(vertices))
