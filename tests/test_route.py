"""route.csv: what `write_csv` writes, what `read_csv` refuses; predicted figures; jumps;
properties: any route round trips, a file cut anywhere is refused."""

import dataclasses
import math
import re

import numpy as np
import pytest
from builders import moved
from hypothesis import given, settings
from hypothesis import strategies as st

from paddy.errors import RouteError
from paddy.geo import Georeference
from paddy.machine import ROTARY, default_machine
from paddy.route import (
    CSV_COLUMNS,
    END_LINE,
    KMH,
    MAX_STEP_M,
    Route,
    SegmentKind,
    Waypoint,
    read_csv,
    write_csv,
)

ROTARY_CULTIVATOR = default_machine().implement(ROTARY)

# --- what write_csv writes -------------------------------------------------------------------


def test_route_csv_is_the_header_one_row_per_waypoint_and_an_end_line_with_the_count(route_file):
    header, *rows, end = route_file.path.read_text().splitlines()
    assert header == ",".join(CSV_COLUMNS)
    assert len(rows) == len(route_file.route) == 26  # 25 m at 1 m spacing, both ends
    assert end == f"{END_LINE}26" == "# end rows=26"


def test_a_route_csv_reads_back_into_the_same_route(route_file):
    route, written = read_csv(route_file.path), route_file.route
    assert np.allclose(route.xy, written.xy, atol=1e-4)
    assert [w.kind for w in route] == [w.kind for w in written]
    assert route.column("hitch").tolist() == written.column("hitch").tolist()


def test_no_temporary_file_is_left_beside_the_route(route_file):
    assert [p.name for p in route_file.path.parent.iterdir()] == ["route_in.csv"]


# --- what read_csv refuses -------------------------------------------------------------------
# each message names the file; a damaged row also its line (line 1 is the header)


def test_a_file_cut_short_has_no_end_line_and_is_refused(route_file):
    cut = route_file.with_lines(route_file.lines[:10], "cut.csv")
    with pytest.raises(RouteError, match=r"cut\.csv: no '# end rows=N' line at its end"):
        read_csv(cut)


def test_a_file_cut_inside_a_row_is_refused(route_file):
    text = route_file.path.read_text()
    cut = route_file.path.with_name("cut.csv")
    cut.write_text(text[: len(text) // 2])
    with pytest.raises(RouteError, match="no '# end rows=N' line"):
        read_csv(cut)


def test_an_end_line_with_another_count_is_refused(route_file):
    lines = route_file.lines
    dropped = route_file.with_lines([*lines[:5], *lines[6:]], "dropped.csv")  # row 4 lost
    with pytest.raises(RouteError, match="line 27: says 26 rows, the file has 25"):
        read_csv(dropped)


def test_a_file_from_before_the_end_line_is_refused_with_what_to_do(route_file):
    old = route_file.with_lines(route_file.lines[:-1], "old.csv")
    with pytest.raises(RouteError, match=r"older than that line \(plan it again\)"):
        read_csv(old)


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("x", "abc", "line 5: x 'abc' is not a number"),
        ("heading", "", "line 5: heading '' is not a number"),
        ("speed_kmh", "nan", "line 5: waypoint has a non-finite value"),
        ("lbo", "0", "m/s must be >= 0 and LBO 0.0 m > 0"),
        ("hitch", "2", "line 5: hitch '2' must be 0 or 1"),
        ("wings", "yes", "line 5: wings 'yes' must be 0 or 1"),
        ("reverse", "-1", "line 5: reverse '-1' must be 0 or 1"),
        ("segment", "u_turn", "line 5: segment 'u_turn' is not one of inner_track, "),
        ("index", "7", "line 5: index '7' where 3 was expected: rows are missing or out of order"),
    ],
)
def test_a_bad_value_is_refused_naming_file_line_and_value(route_file, column, value, message):
    edited = route_file.with_cell(3, column, value)  # waypoint 3 is on line 5
    with pytest.raises(RouteError, match=re.escape("edited.csv line 5: ")) as refused:
        read_csv(edited)
    assert message in str(refused.value)


def test_a_row_with_missing_fields_is_refused(route_file):
    lines = route_file.lines
    lines[4] = ",".join(lines[4].split(",")[:4]) + "\r\n"  # waypoint 3 cut after its lat
    short = route_file.with_lines(lines, "short.csv")
    with pytest.raises(RouteError, match=r"short\.csv line 5: 4 fields where the header has 14"):
        read_csv(short)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe", "not a route.csv (not UTF-8 text)"),
        (b"index,x,y\x00\n", "not a route.csv (binary data)"),
        (b"", "empty file, not a route.csv"),
        (b"index,x,y\r\n# end rows=0\r\n", "missing columns ['lbo', 'speed_kmh', 'heading', "),
        (",".join(CSV_COLUMNS).encode() + b"\r\n# end rows=0\r\n",
         "a route needs at least 2 waypoint rows, got 0"),
    ],
)
def test_what_is_not_a_route_csv_is_refused(tmp_path, content, message):
    path = tmp_path / "route.csv"
    path.write_bytes(content)
    with pytest.raises(RouteError, match=re.escape(message)):
        read_csv(path)


def test_a_missing_file_is_refused_by_name(tmp_path):
    with pytest.raises(RouteError, match=r"cannot read route .*nothing\.csv"):
        read_csv(tmp_path / "nothing.csv")


# --- predicted figures and jumps ---------------------------------------------------------------


def entry_work_exit() -> Route:
    """10 m of entry at 2 km/h, 20 m of work at 4 km/h, 5 m of exit at 2 km/h, the
    coverage figures in its info as a planner leaves them before entry and exit join."""
    def wp(x, kind, kmh):
        return Waypoint(x=x, y=0.0, heading=0.0, kind=kind, speed_mps=kmh / 3.6)

    return Route((
        wp(0.0, SegmentKind.ENTRY, 2.0), wp(10.0, SegmentKind.ENTRY, 2.0),
        wp(20.0, SegmentKind.INNER_TRACK, 4.0), wp(30.0, SegmentKind.INNER_TRACK, 4.0),
        wp(35.0, SegmentKind.EXIT, 2.0),
    ), {"predicted_time_s": {"total": 18.0}, "n_h": 1})


def test_with_predicted_counts_the_entry_and_exit_paths_in():
    route = entry_work_exit().with_predicted()
    time, distance = route.info["predicted_time_s"], route.info["predicted_distance_m"]
    assert distance["entry"] == 10.0 and distance["exit"] == 5.0
    assert distance["entry_exit"] == 15.0 and distance["total"] == 35.0
    assert time["entry"] == pytest.approx(18.0)  # 10 m at 2 km/h: 10 / (2 / 3.6)
    assert time["total"] == pytest.approx(18.0 + 18.0 + 9.0)  # 20 m at 4 km/h, 5 m at 2
    assert route.info["n_h"] == 1  # the rest of the info stays


def test_jumps_are_steps_longer_than_the_limit(route_file):
    line = route_file.route
    assert line.jumps().size == 0
    moved = list(line.waypoints)
    moved[10] = dataclasses.replace(moved[10], y=MAX_STEP_M + 1.0)  # out and back: 2 steps
    assert Route(tuple(moved)).jumps().tolist() == [10, 11]
    assert Route(tuple(moved)).jumps(max_step_m=math.inf).size == 0


def test_projected_route_csv_reads_back_in_the_local_frame(tmp_path, route_file):
    from paddy.field import reference_field

    field = reference_field("rectangle")
    route = moved(route_file.route, dx=10.0, dy=10.0)
    write_csv(route, tmp_path / "route.csv", implement=ROTARY_CULTIVATOR, georef=field.georef)
    assert np.allclose(read_csv(tmp_path / "route.csv", georef=field.georef).xy, route.xy,
                       atol=1e-4)


def test_route_geojson_without_a_crs_is_in_route_csvs_projected_metres(tmp_path, route_file):
    from paddy.route import to_geojson

    georef = Georeference(212900.0, 410200.0)  # a text field without a 'crs' line
    write_csv(route_file.route, tmp_path / "route.csv", implement=ROTARY_CULTIVATOR,
              georef=georef)
    geojson = to_geojson(route_file.route, georef)
    first = geojson["features"][0]["geometry"]["coordinates"][0]
    header, row = (tmp_path / "route.csv").read_text().splitlines()[:2]
    cells = dict(zip(header.split(","), row.split(","), strict=True))
    assert first == pytest.approx([float(cells["x"]), float(cells["y"])]) == [212900.0, 410200.0]
    assert geojson["properties"]["crs"] == "projected (CRS unknown)"


# --- properties: route.csv round trips and truncation --------------------------------------------

PROPERTY = settings(max_examples=100, deadline=None, derandomize=True)


def at_precision(decimals: int, low: float, high: float) -> st.SearchStrategy[float]:
    """Floats that route.csv holds exactly: `decimals` places, within [low, high]."""
    scale = 10**decimals
    return st.integers(round(low * scale), round(high * scale)).map(
        lambda k: float(f"{k / scale:.{decimals}f}"))


WAYPOINTS = st.builds(
    Waypoint,
    x=at_precision(4, -1e5, 1e5), y=at_precision(4, -1e5, 1e5),
    heading=at_precision(6, -math.pi, math.pi), kind=st.sampled_from(SegmentKind),
    speed_mps=at_precision(3, 0.0, 20.0).map(lambda kmh: kmh * KMH),
    lbo_m=st.floats(0.001, 5.0).map(lambda v: float(f"{v:g}")),
    hitch=st.booleans(), wings=st.booleans(), reverse=st.booleans(),
)
ROUTES = st.lists(WAYPOINTS, min_size=2, max_size=30).map(lambda w: Route(tuple(w)))
GEOREFS = st.none() | st.builds(Georeference, st.integers(0, 10**6).map(float),
                                st.integers(0, 10**7).map(float))


def written(route: Route, path, georef=None) -> bytes:
    write_csv(route, path, implement=ROTARY_CULTIVATOR, georef=georef)
    return path.read_bytes()


@PROPERTY
@given(ROUTES)
def test_a_route_at_the_files_precision_reads_back_float_exact(tmp_path_factory, route):
    path = tmp_path_factory.mktemp("route") / "route.csv"
    written(route, path)
    back = read_csv(path)
    for a, b in zip(route, back, strict=True):
        assert (a.x, a.y, a.heading, a.lbo_m) == (b.x, b.y, b.heading, b.lbo_m)
        assert (a.kind, a.hitch, a.wings, a.reverse) == (b.kind, b.hitch, b.wings, b.reverse)
        assert f"{a.speed_mps / KMH:.3f}" == f"{b.speed_mps / KMH:.3f}"


@PROPERTY
@given(ROUTES, GEOREFS)
def test_any_route_csv_read_and_written_again_is_the_same_file_byte_for_byte(
    tmp_path_factory, route, georef
):
    folder = tmp_path_factory.mktemp("route")
    first = written(route, folder / "first.csv", georef)
    again = written(read_csv(folder / "first.csv", georef=georef), folder / "again.csv", georef)
    assert again == first


@PROPERTY
@given(ROUTES, st.data())
def test_a_route_csv_cut_anywhere_is_refused(tmp_path_factory, route, data):
    folder = tmp_path_factory.mktemp("route")
    whole = written(route, folder / "route.csv")
    cut = data.draw(st.integers(0, len(whole) - 1), label="bytes kept")
    path = folder / "cut.csv"
    path.write_bytes(whole[:cut])
    if cut >= len(whole) - len(b"\r\n"):  # only the end line's line break lost
        assert read_csv(path) == read_csv(folder / "route.csv")
    else:
        with pytest.raises(RouteError):
            read_csv(path)
