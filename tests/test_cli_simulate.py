"""`paddy simulate`: bad routes refused in one line (exit 2), failed runs exit 3 after
writing their files, and the output folder never mixes two runs."""

import csv
import json
import math

import pytest
from builders import moved, route_through

from paddy.commands.simulate import EXIT_RUN_FAILED, OUTPUTS
from paddy.machine import ROTARY, default_machine
from paddy.route import MAX_STEP_M, write_csv
from paddy.sim.scenario import straight_route

ROTARY_CULTIVATOR = default_machine().implement(ROTARY)

FIELD_40_BY_20 = "crs EPSG:5186\n212900 410200\n212940 410200\n212940 410220\n212900 410220\n"
"""A 40 x 20 m field; its local frame starts at the south-west corner."""


@pytest.fixture
def field_file(tmp_path):
    path = tmp_path / "field.txt"
    path.write_text(FIELD_40_BY_20)
    return path


def write_route(path, route, field_file=None):
    from paddy.field import read_field

    georef = None if field_file is None else read_field(field_file).georef
    write_csv(route, path, implement=ROTARY_CULTIVATOR, georef=georef)
    return path


def simulate(paddy, source, out, *extra):
    return paddy("simulate", source, "--soil", "dry", "--noiseless", *extra, "--out", out)


# --- refused routes: one line, exit 2 ------------------------------------------------------------


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("x", "12,5", "line 5: x '12,5' is not a number"),  # a decimal comma, quoted
        ("y", "north", "line 5: y 'north' is not a number"),
        ("hitch", "2", "line 5: hitch '2' must be 0 or 1"),
        ("wings", "true", "line 5: wings 'true' must be 0 or 1"),
        ("reverse", "", "line 5: reverse '' must be 0 or 1"),
    ],
)
def test_a_route_with_a_bad_value_is_refused_naming_the_line(
    tmp_path, paddy, route_file, column, value, message
):
    edited = route_file.with_cell(3, column, value)
    simulate(paddy, edited, tmp_path / "out").assert_refused("simulate", f"edited.csv {message}")


def test_a_route_cut_short_is_refused(tmp_path, paddy, route_file):
    cut = route_file.with_lines(route_file.lines[:7], "cut.csv")
    simulate(paddy, cut, tmp_path / "out").assert_refused(
        "simulate", "cut.csv: no '# end rows=N' line at its end"
    )


def test_a_header_only_route_with_a_field_is_refused(tmp_path, paddy, route_file, field_file):
    header_only = route_file.with_lines(route_file.lines[:1], "header.csv")
    simulate(paddy, header_only, tmp_path / "out", "--field", field_file).assert_refused(
        "simulate", "header.csv: no '# end rows=N' line"
    )
    counted = route_file.with_lines([route_file.lines[0], "# end rows=0\r\n"], "counted.csv")
    simulate(paddy, counted, tmp_path / "out", "--field", field_file).assert_refused(
        "simulate", "counted.csv: a route needs at least 2 waypoint rows, got 0"
    )


def test_a_binary_file_is_refused(tmp_path, paddy):
    binary = tmp_path / "route.csv"
    binary.write_bytes(bytes(range(256)) * 4)
    simulate(paddy, binary, tmp_path / "out").assert_refused(
        "simulate", "route.csv: not a route.csv"
    )


def test_a_jump_between_consecutive_waypoints_is_refused(tmp_path, paddy, route_file):
    # waypoint 10 of the 1 m spaced line moved 30 m sideways: a lost row or a typo
    jumped = route_file.with_cell(10, "y", "30.0000", name="jumped.csv")
    run = simulate(paddy, jumped, tmp_path / "out")
    run.assert_refused("simulate", "jumped.csv: waypoint 10 is 30.0 m from waypoint 9")
    assert f"more than {MAX_STEP_M:g} m" in run.err and "1.00 m in the median" in run.err


def test_a_planned_straight_at_the_planners_longest_spacing_is_no_jump(tmp_path, paddy):
    sparse = write_route(tmp_path / "sparse.csv", straight_route(30.0, spacing_m=10.0))
    assert simulate(paddy, sparse, tmp_path / "out").code == 0


def test_a_negative_seed_is_refused(tmp_path, paddy, route_file):
    simulate(paddy, route_file.path, tmp_path / "out", "--seed", "-3").assert_refused(
        "simulate", "--seed must be >= 0, got -3"
    )


def test_an_out_under_a_regular_file_is_refused(tmp_path, paddy, route_file):
    (tmp_path / "a_file").write_text("")
    simulate(paddy, route_file.path, tmp_path / "a_file" / "out").assert_refused(
        "simulate", "cannot create output folder"
    )


# --- runs that end badly: files written, exit 3 ------------------------------------------------


def test_a_run_ending_in_safe_stop_writes_its_files_and_exits_3(tmp_path, paddy):
    line = straight_route(12.0, speed_kmh=4.0)
    # a 6 m sidestep at the end of the line: no tractor follows it, the lateral error grows
    # past TrackerConfig.max_lateral_error_m and the tracker stops safe
    kinked = line.then(route_through([(12.0, 6.0), (14.0, 6.0)], hitch=True))
    run = simulate(paddy, write_route(tmp_path / "kink.csv", kinked), tmp_path / "out")
    assert run.code == EXIT_RUN_FAILED == 3
    assert {p.name for p in (tmp_path / "out").iterdir()} == set(OUTPUTS)
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["final_state"] == "SAFE_STOP"
    assert run.err.startswith("paddy simulate: the run ended in SAFE_STOP (lateral error")
    assert run.err.count("\n") == 1


def test_a_run_that_crosses_the_levee_exits_3(tmp_path, paddy, field_file):
    # from x = 20 m to 41 m of the 40 m long field: over the east levee at the end
    past = moved(straight_route(21.0, speed_kmh=4.0), dx=20.0, dy=10.0)
    source = write_route(tmp_path / "past.csv", past, field_file)
    run = simulate(paddy, source, tmp_path / "out", "--field", field_file)
    assert run.code == EXIT_RUN_FAILED
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["finished"] and metrics["boundary_violations"] > 0
    assert "boundary violations" in run.err


# --- the output folder ---------------------------------------------------------------------------


def test_a_failed_run_leaves_none_of_the_previous_runs_files_but_keeps_its_input(
    tmp_path, paddy, route_file
):
    out = tmp_path / "out"
    out.mkdir()
    for name in OUTPUTS:
        (out / name).write_text("from the previous run")
    source = route_file.with_cell(3, "hitch", "2")
    source = source.rename(out / "route.csv")  # simulating out/route.csv into out/
    simulate(paddy, source, out).assert_refused("simulate", "hitch '2' must be 0 or 1")
    assert [p.name for p in out.iterdir()] == ["route.csv"]
    assert "hitch" in source.read_text()  # the input, untouched


# --- one frame for the files of a run ------------------------------------------------------------


def first_rows(path, n: int) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return [row for _, row in zip(range(n), csv.DictReader(fh), strict=False)]


def test_route_csv_and_trajectory_csv_of_one_run_overlay_in_the_fields_projected_frame(
    tmp_path, paddy, field_file
):
    inside = moved(straight_route(20.0, speed_kmh=4.0), dx=8.0, dy=10.0)
    source = write_route(tmp_path / "in.csv", inside, field_file)
    out = tmp_path / "out"
    assert simulate(paddy, source, out, "--field", field_file).code == 0
    route, trajectory = first_rows(out / "route.csv", 1)[0], first_rows(out / "trajectory.csv", 5)
    # the implement starts on the route's first waypoint, both in EPSG:5186 metres
    for row in trajectory:
        gap = math.hypot(float(row["impl_x"]) - float(route["x"]),
                         float(row["impl_y"]) - float(route["y"]))
        assert gap < 0.1, (row, route)
        assert 212900.0 < float(row["x"]) < 212940.0 and 410200.0 < float(row["y"]) < 410220.0
    frame = json.loads((out / "metrics.json").read_text())["frame"]
    assert frame == {"coordinates": "projected", "crs": "EPSG:5186",
                     "local_origin_e": 212900.0, "local_origin_n": 410200.0}


def test_a_route_csv_without_its_field_is_simulated_in_its_own_local_frame(
    tmp_path, paddy, route_file
):
    out = tmp_path / "out"
    assert simulate(paddy, route_file.path, out).code == 0
    route, trajectory = first_rows(out / "route.csv", 1)[0], first_rows(out / "trajectory.csv", 1)
    assert (float(route["x"]), float(route["y"])) == (0.0, 0.0)  # `a_route()` starts there
    assert math.hypot(float(trajectory[0]["impl_x"]), float(trajectory[0]["impl_y"])) < 0.1
    frame = json.loads((out / "metrics.json").read_text())["frame"]
    assert frame["coordinates"] == "local" and frame["local_origin_e"] is None
# --- the harrow behind the rotary ----------------------------------------------------------------


def test_the_harrow_is_simulated_behind_the_rotary_with_its_own_outline(
    tmp_path, paddy, field_file
):
    # the rotary's line 1.17 m from the south levee: its edge 0.07 m inside, the folded
    # harrow's (2.4 m) 0.03 m over the levee
    along = moved(straight_route(25.0, speed_kmh=4.0), dx=5.0, dy=1.17)
    source = write_route(tmp_path / "along.csv", along, field_file)
    rotary = simulate(paddy, source, tmp_path / "rotary", "--field", field_file)
    harrow = simulate(paddy, source, tmp_path / "harrow", "--field", field_file,
                      "--implement", "harrow")
    assert rotary.code == 0, rotary.err
    assert harrow.code == EXIT_RUN_FAILED and "boundary violations" in harrow.err
    metrics = {run: json.loads((tmp_path / run / "metrics.json").read_text())
               for run in ("rotary", "harrow")}
    assert metrics["rotary"]["boundary_violations"] == 0 < metrics["harrow"]["boundary_violations"]
    # the harrow sweeps its own, wider swath
    assert metrics["harrow"]["covered_pct"] > metrics["rotary"]["covered_pct"]
    # the route followed is the harrow's centre, 0.1 m behind the rotary's on the same
    # rear-axle poses
    rows = {run: list(csv.DictReader((tmp_path / run / "route.csv").open()))[:-1]
            for run in ("rotary", "harrow")}
    for r, h in zip(rows["rotary"], rows["harrow"], strict=True):
        assert float(r["x"]) - float(h["x"]) == pytest.approx(0.1)
        assert (h["tractor_x"], h["tractor_y"]) == (r["tractor_x"], r["tractor_y"])
