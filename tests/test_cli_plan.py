"""`paddy plan`: the four output files, their headers, and one-line errors (exit 2)."""

import csv
import json

import pytest

from paddy.cli import main
from paddy.route import CSV_COLUMNS, read_csv

SUMMARY_KEYS = {
    "plan_ms", "n_h", "n_i", "w_o_m", "predicted_time_s", "predicted_distance_m",
    "field_area_m2", "coverage_pct", "skipped_pct",
}


def test_plan_default_field_writes_route_geojson_summary_and_plot(tmp_path, capsys):
    out = tmp_path / "plan"
    code = main(["plan", "default", "--operation", "tillage", "--pattern", "X",
                 "--implement-width", "2.2", "--min-turn-radius", "4", "--out", str(out)])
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
        rows = list(csv.DictReader(fh))
    assert all(212000 < float(r["x"]) < 212060 and 410000 < float(r["y"]) < 410050 for r in rows)
    assert rows[0]["lat"] and rows[0]["lon"]
    assert {r["hitch"] for r in rows} == {"0", "1"}
    route = read_csv(out / "route.csv")
    assert len(route) == len(rows)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["no/such/field.txt"], "cannot read field file"),
        (["default", "--implement-width", "-1"], "implement_width_m must be a positive number"),
        (["default", "--implement-width", "60"], "does not fit"),
        (["default", "--overlap", "0.05", "--headland-passes", "0"], "headland_passes must be"),
        (["default", "--pattern", "X", "--sequence", "ga"], "X drives the tracks one way"),
    ],
)
def test_bad_input_exits_2_with_a_one_line_error(tmp_path, capsys, arguments, message):
    code = main(["plan", *arguments, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("paddy plan: error:") and message in err
    assert err.count("\n") == 1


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
