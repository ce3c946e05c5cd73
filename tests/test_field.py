"""Field input: reference fields, GeoJSON and projected text readers, refusals by message."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import LineString, Point

from paddy.errors import FieldError
from paddy.field import (
    REFERENCE_FIELDS,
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
