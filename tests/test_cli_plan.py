"""`paddy plan`: the four output files, their headers, and one-line errors (exit 2)."""

import csv
import json

import numpy as np
import pytest

from paddy.cli import main
from paddy.commands.plan import OUTPUTS
from paddy.route import CSV_COLUMNS, read_csv

SUMMARY_KEYS = {
    "plan_ms", "n_h", "n_i", "w_o_m", "predicted_time_s", "predicted_distance_m",
    "field_area_m2", "coverage_pct", "skipped_pct",
}


def test_plan_default_field_writes_route_geojson_summary_and_plot(tmp_path, capsys):
    out = tmp_path / "plan"
    code = main(["plan", "default", "--operation", "tillage", "--pattern", "X",
                 "--out", str(out)])
    assert code == 0
    written = {p.name for p in out.iterdir()}
    assert written == {"route.csv", "route.geojson", "summary.json", "plan.png"}
    with (out / "route.csv").open() as fh:
        header = next(csv.reader(fh))
    assert tuple(header) == CSV_COLUMNS  # x,y,lat,lon,lbo,speed_kmh,hitch,wings,reverse,segment,...
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) >= SUMMARY_KEYS
    assert summary["predicted_time_s"]["total"] > 0
    assert "inner_work" in summary["predicted_distance_m"]
    # The default keeps the clearance the closed loop needs (PlanRequest.levee_clearance_m);
    # the ideal-geometry figure (99 %, issue 3) is checked below with the planner's own gaps.
    assert summary["coverage_pct"] >= 98.5
    assert summary["field_area_m2"] == pytest.approx(4361.3, abs=0.1)
    geojson = json.loads((out / "route.geojson").read_text())
    assert geojson["type"] == "FeatureCollection" and geojson["features"]
    assert (out / "plan.png").read_bytes()[:4] == b"\x89PNG"
    assert "planned tillage of pentagon" in capsys.readouterr().out


def test_plan_of_a_projected_text_field_keeps_projected_coordinates(tmp_path):
    field = tmp_path / "field.txt"
    field.write_text("# 60 x 50 m\n212000 410000\n212060 410000\n212060 410050\n212000 410050\n")
    out = tmp_path / "out"
    code = main(["plan", str(field), "--crs", "EPSG:5186", "--pattern", "C", "--out", str(out)])
    assert code == 0
    with (out / "route.csv").open() as fh:
        *rows, end = csv.DictReader(fh)
    assert end["index"] == f"# end rows={len(rows)}"
    assert all(212000 < float(r["x"]) < 212060 and 410000 < float(r["y"]) < 410050 for r in rows)
    assert rows[0]["lat"] and rows[0]["lon"]
    assert {r["hitch"] for r in rows} == {"0", "1"}
    route = read_csv(out / "route.csv")
    assert len(route) == len(rows)
    # summary.json names the frame: local + origin is what route.csv holds
    assert json.loads((out / "summary.json").read_text())["frame"] == {
        "coordinates": "projected", "crs": "EPSG:5186", "local_origin_e": 212000.0,
        "local_origin_n": 410000.0}


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["no/such/field.txt"], "cannot read field file"),
        (["default", "--implement", "plank"], "has no implement 'plank'; it has harrow, rotary"),
        (["default", "--machine", "no/such/machine.yaml"], "machine file no/such/machine.yaml: "),
        (["default", "--overlap", "0.05", "--headland-passes", "0"], "headland_passes must be"),
        (["default", "--pattern", "X", "--sequence", "ga"], "X drives the tracks one way"),
        (["default", "--sequence", "ga", "--seed", "-1"], "--seed must be >= 0, got -1"),
        (["default", "--crs", "EPSG:4326"], "CRS 'EPSG:4326' (WGS 84) is geographic"),
    ],
)
def test_bad_input_exits_2_with_a_one_line_error(tmp_path, capsys, arguments, message):
    code = main(["plan", *arguments, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("paddy plan: error:") and message in err
    assert err.count("\n") == 1


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"implements.rotary.width_m": -1}, "implement width_m must be positive, got -1.0"),
        ({"implements.rotary.width_m": 60.0}, "does not fit"),
        ({"tractor.wheelbase_m": None}, "missing tractor.wheelbase_m"),
    ],
)
def test_a_machine_the_planner_cannot_use_exits_2_with_a_one_line_error(
    tmp_path, paddy, machine_file, changes, message
):
    machine = machine_file(changes)
    paddy("plan", "default", "--machine", machine, "--out", tmp_path / "out").assert_refused(
        "plan", message
    )


def test_the_machine_file_sets_the_implement_the_route_is_planned_for(tmp_path, machine_file):
    wide = machine_file({"implements.rotary.width_m": 3.0})
    assert main(["plan", "default", "--machine", str(wide), "--out", str(tmp_path / "w")]) == 0
    assert main(["plan", "default", "--out", str(tmp_path / "d")]) == 0
    inner = [json.loads((tmp_path / d / "summary.json").read_text())["n_i"] for d in "wd"]
    assert inner[0] < inner[1]


def test_with_the_planners_own_levee_gaps_ideal_coverage_reaches_99_percent(tmp_path):
    code = main(["plan", "default", "--pattern", "C", "--levee-clearance", "0.05",
                 "--levee-margin", "0.01", "--out", str(tmp_path)])
    assert code == 0
    assert json.loads((tmp_path / "summary.json").read_text())["coverage_pct"] >= 99.0


def test_a_reference_field_is_named_like_default_and_takes_a_projected_entrance(tmp_path):
    from paddy.field import reference_field

    rectangle = reference_field("rectangle")
    gap = 0.5 * (rectangle.vertices[0] + rectangle.vertices[1])  # mid first edge, map frame
    east, north = rectangle.georef.to_projected(gap[None, :])[0]
    out = tmp_path / "out"
    code = main(["plan", "rectangle", "--entrance", str(east), str(north), "--entry-exit",
                 "--out", str(out)])
    assert code == 0
    route = read_csv(out / "route.csv", georef=rectangle.georef)
    assert route.xy[0] == pytest.approx(gap, abs=0.01)  # the entry path starts in the gap
    assert route.xy[-1] == pytest.approx(gap, abs=0.01)  # and the exit path ends there
    assert json.loads((out / "summary.json").read_text())["field_area_m2"] == pytest.approx(
        3167.3, abs=0.1
    )


def test_an_unknown_field_name_says_which_file_it_looked_for(tmp_path, capsys):
    assert main(["plan", "hexagon", "--out", str(tmp_path)]) == 2
    assert "cannot read field file hexagon" in capsys.readouterr().err


@pytest.mark.parametrize(("field", "operation"), [("trapezoid", "tillage"),
                                                   ("field_test", "puddling")])
def test_corner_clean_ups_trade_route_time_for_coverage_and_can_be_left_out(
    tmp_path, field, operation
):
    summaries = {}
    for flags in ([], ["--no-corner-clean-ups"]):
        out = tmp_path / ("without" if flags else "with")
        assert main(["plan", field, "--operation", operation, *flags, "--out", str(out)]) == 0
        summaries[bool(flags)] = json.loads((out / "summary.json").read_text())
    cleaned, plain = summaries[False], summaries[True]
    assert cleaned["coverage_pct"] > plain["coverage_pct"]
    assert cleaned["predicted_time_s"]["total"] > plain["predicted_time_s"]["total"]


def test_tillage_with_the_c_pattern_takes_the_optimised_track_order(tmp_path):
    times = {}
    for sequence in ("gathering", "ga"):
        out = tmp_path / sequence
        assert main(["plan", "field_test", "--pattern", "C", "--sequence", sequence,
                     "--out", str(out)]) == 0
        times[sequence] = json.loads((out / "summary.json").read_text())["predicted_time_s"]
    assert times["ga"]["headland_turn"] < 0.85 * times["gathering"]["headland_turn"]


def test_shift_out_works_the_outermost_passes_nearer_the_levee_for_more_coverage(tmp_path):
    summaries = {}
    for flags in ([], ["--shift-out"]):
        out = tmp_path / ("shifted" if flags else "plain")
        args = ["plan", "rectangle", "--levee-clearance", "0.05", "--levee-margin", "0.01"]
        assert main([*args, *flags, "--out", str(out)]) == 0
        summaries[bool(flags)] = json.loads((out / "summary.json").read_text())
    # off by default: the closed loop needs the clearance on the straights too
    assert summaries[True]["coverage_pct"] > summaries[False]["coverage_pct"] + 0.15


# --- entry and exit in the figures (issue 10) -------------------------------------------------


def test_entry_and_exit_time_and_distance_are_in_the_summary_geojson_and_printed_line(
    tmp_path, paddy
):
    out = tmp_path / "out"
    run = paddy("plan", "default", "--pattern", "C", "--entry-exit", "--out", out)
    assert run.code == 0
    summary = json.loads((out / "summary.json").read_text())
    time, distance = summary["predicted_time_s"], summary["predicted_distance_m"]
    assert time["entry"] > 0 and time["exit"] > 0 and distance["entry"] > 0
    ms = 0.001  # each figure is rounded to ms (mm)
    assert time["entry_exit"] == pytest.approx(time["entry"] + time["exit"], abs=2 * ms)
    groups = ("inner_work", "headland_turning", "outer_work", "entry_exit")
    assert time["total"] == pytest.approx(sum(time[g] for g in groups), abs=4 * ms)
    assert distance["total"] == pytest.approx(sum(distance[g] for g in groups), abs=4 * ms)
    # the figures are the route's own: read back, it predicts the same
    route = read_csv(out / "route.csv")
    assert route.predicted()["time_s"]["total"] == pytest.approx(time["total"], abs=0.01)
    geojson = json.loads((out / "route.geojson").read_text())
    assert geojson["properties"]["predicted_time_s"] == time
    assert f"{time['total']:.0f} s (entry {time['entry']:.0f} s / {distance['entry']:.0f} m, " \
           f"exit {time['exit']:.0f} s / {distance['exit']:.0f} m)" in run.out
    # route.csv ends with its row count, which the summary gives too
    assert (out / "route.csv").read_text().splitlines()[-1] == f"# end rows={len(route)}"
    assert summary["waypoints"] == len(route)


# --- the output folder ---------------------------------------------------------------------------


def test_a_failed_plan_into_a_used_folder_leaves_none_of_the_previous_runs_files(tmp_path, paddy):
    out = tmp_path / "out"
    out.mkdir()
    for name in (*OUTPUTS, "notes.txt"):
        (out / name).write_text("from the previous run")
    paddy("plan", "default", "--implement", "plank", "--out", out).assert_refused(
        "plan", "has no implement 'plank'"
    )
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


def test_the_help_of_out_says_which_files_are_removed(capsys):
    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "route.csv, route.geojson, summary.json, plan.png" in text
    assert "removed from it first, and again if the plan fails" in text


@pytest.mark.parametrize("under", ["a_file", "a_file/out"])
def test_an_out_that_cannot_be_a_folder_is_refused_in_one_line(tmp_path, paddy, under):
    (tmp_path / "a_file").write_text("")
    paddy("plan", "default", "--out", tmp_path / under).assert_refused("plan", "output folder")


# --- fields as typed: CRS and entrance ---------------------------------------------------------

SQUARE_EN = "212000 410000\n212060 410000\n212060 410050\n212000 410050\n"
"""A 60 x 50 m field in projected metres (EPSG:5186)."""


def test_a_text_fields_crs_line_that_is_geographic_is_refused_naming_the_file(tmp_path, paddy):
    field = tmp_path / "field.txt"
    field.write_text("crs EPSG:4326\n" + SQUARE_EN)
    paddy("plan", field, "--out", tmp_path / "out").assert_refused(
        "plan", f"{field}: CRS 'EPSG:4326' (WGS 84) is geographic (lon/lat degrees)"
    )


def test_an_entrance_off_the_levee_is_reported_in_the_projected_coordinates_typed(
    tmp_path, paddy
):
    field = tmp_path / "field.txt"
    field.write_text("crs EPSG:5186\n" + SQUARE_EN)
    run = paddy("plan", field, "--entrance", "212030", "409995", "--out", tmp_path / "out")
    # 5 m south of the levee's south edge (y = 410000), whose nearest point is straight north
    run.assert_refused("plan", "entrance E/N (212030.00, 409995.00) is 5.00 m from the levee "
                               "(nearest levee point E/N (212030.00, 410000.00)); it must lie "
                               "on the boundary (within 0.5 m)")
    assert "(30.00, -5.00)" not in run.err  # not the local map frame


def test_an_entrance_off_the_levee_of_a_geojson_field_is_reported_in_lon_lat(tmp_path, paddy):
    from pathlib import Path

    geojson = Path(__file__).parent / "fixtures" / "pentagon.geojson"
    run = paddy("plan", geojson, "--entrance", "127.0", "36.0", "--out", tmp_path / "out")
    run.assert_refused("plan", "entrance lon/lat (127.0000000, 36.0000000) is ")
    assert "nearest levee point lon/lat (127.14" in run.err


def test_a_second_entrance_line_in_a_text_field_is_an_error_not_an_override(tmp_path, paddy):
    field = tmp_path / "field.txt"
    field.write_text(SQUARE_EN + "entrance 212030 410000\nentrance 212060 410025\n")
    paddy("plan", field, "--out", tmp_path / "out").assert_refused(
        "plan", "line 6: a second 'entrance' line (the first is line 5)"
    )


def test_a_plan_past_its_time_budget_stops_with_one_line_and_leaves_no_files(
    tmp_path, paddy, machine_file
):
    # R = 1000 m leaves the corner-turn searches nothing to find: minutes without a budget
    out = tmp_path / "out"
    slow = machine_file({"tractor.min_turn_radius_m": 1000.0})
    run = paddy("plan", "default", "--machine", slow, "--time-budget", "1", "--out", out)
    run.assert_refused("plan", "planning exceeded its time budget of 1 s")
    assert not any(out.iterdir())


@pytest.mark.parametrize("clockwise", [False, True])
def test_a_surveyed_levee_plans_like_its_clean_polygon_and_reports_its_conditioning(
    tmp_path, paddy, clockwise
):
    from paddy.bench.corpus import surveyed_ring

    origin = np.array([212000.0, 410000.0])
    corners = origin + np.array([[0.0, 0.0], [70.0, 0.0], [70.0, 55.0], [0.0, 55.0]])
    ring, _, _ = surveyed_ring(corners, np.random.default_rng(7))  # a point every 2-3 m
    ring = ring[::-1] if clockwise else ring
    surveyed, clean = tmp_path / "surveyed.txt", tmp_path / "clean.txt"
    for path, points in ((surveyed, np.vstack([ring, ring[:1]])), (clean, corners)):
        path.write_text("crs EPSG:5186\n" + "".join(f"{e:.3f} {n:.3f}\n" for e, n in points))
    summaries = {}
    for path in (surveyed, clean):
        out = tmp_path / path.stem
        assert paddy("plan", path, "--out", out).code == 0
        summaries[path.stem] = json.loads((out / "summary.json").read_text())
    boundary = summaries["surveyed"]["boundary"]
    assert boundary["vertices_in"] == len(ring) and boundary["vertices_out"] == 4
    assert 0.0 < boundary["max_shift_m"] < 0.1
    assert set(summaries["surveyed"]) >= set(summaries["clean"])
    time_s = {k: s["predicted_time_s"]["total"] for k, s in summaries.items()}
    assert time_s["surveyed"] == pytest.approx(time_s["clean"], rel=0.05)
