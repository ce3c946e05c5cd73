"""`paddy report BAG --out DIR`: the figures and files of `paddy simulate` from a bag, and
one-line refusals of bags it cannot report on."""

from __future__ import annotations

import dataclasses
import json

import pytest

from paddy.bag.report import REPORT_FILES
from paddy.commands.simulate import OUTPUTS as SIMULATE_FILES

RUN_FILES = {"route.csv", "trajectory.csv", "metrics.json", "report.png", "errors.png",
             "coverage.png"}


def report(paddy, bag, out, *options):
    """Run `paddy report`; the metrics written."""
    result = paddy("report", bag, "--out", out, *options)
    assert result.code == 0, result.err
    return json.loads((out / "metrics.json").read_text())


# --- what it writes ---------------------------------------------------------------------

def test_the_report_has_every_key_of_paddy_simulate_and_its_files(paddy, field_run, bags,
                                                                  route_file, tmp_path):
    simulated = paddy("simulate", route_file.path, "--out", tmp_path / "sim")
    simulate_keys = json.loads((tmp_path / "sim" / "metrics.json").read_text()).keys()

    metrics = report(paddy, bags.of_run(field_run), tmp_path / "out")

    assert simulated.code == 0, simulated.err
    assert "errors_by_kind" in simulate_keys and "stops" in simulate_keys
    assert set(simulate_keys) <= set(metrics)
    assert set(SIMULATE_FILES) <= set(REPORT_FILES)
    assert {p.name for p in (tmp_path / "out").iterdir()} == RUN_FILES
    assert all((tmp_path / "out" / name).stat().st_size > 0 for name in RUN_FILES)


def test_the_report_says_where_its_figures_came_from(paddy, field_run, bags, tmp_path):
    metrics = report(paddy, bags.of_run(field_run), tmp_path / "out")

    assert metrics["trajectory_source"] == "ground_truth"
    assert metrics["machine_source"] == "bag" and metrics["implement"] == "rotary"
    assert metrics["frame"] == {"coordinates": "projected", "crs": "EPSG:5186",
                                "local_origin_e": 212911.0, "local_origin_n": 410115.0}
    assert metrics["lateral_rmse_m"] == pytest.approx(field_run.metrics()["lateral_rmse_m"])
    assert metrics["stops"] == 0 and metrics["safety_events"] == []
    assert metrics["traffic"]["max_intensity"] >= 1


def test_a_safe_stop_is_reported_with_its_reason(paddy, stopped_run, bags, tmp_path):
    metrics = report(paddy, bags.of_run(stopped_run), tmp_path / "out")

    assert metrics["final_state"] == "SAFE_STOP" and not metrics["finished"]
    assert metrics["safe_stops"] == 1
    assert [e["reason"] for e in metrics["safety_events"]] == [stopped_run.reason]
    # standing still in SAFE_STOP is no stop while following
    assert metrics["stops"] == 0


def test_a_bag_without_its_field_has_no_field_figures(paddy, field_run, bags, tmp_path):
    metrics = report(paddy, bags.of_run(field_run, omit={"/field_boundary"}), tmp_path / "out")

    assert metrics["covered_pct"] is None and metrics["traffic"] is None
    assert metrics["frame"]["crs"] == "EPSG:5186"  # the route's
    assert not (tmp_path / "out" / "coverage.png").exists()


def test_a_time_limit_reports_the_first_seconds_of_the_run_only(paddy, field_run, bags,
                                                                tmp_path):
    whole = report(paddy, bags.of_run(field_run), tmp_path / "whole")
    first = report(paddy, bags.of_run(field_run), tmp_path / "first", "--max-time-s", "30")

    assert first["time_s"] == pytest.approx(30.0, abs=0.06)
    assert first["time_s"] < whole["time_s"]
    assert first["distance_m"] < whole["distance_m"]
    paddy("report", bags.of_run(field_run), "--out", tmp_path / "x", "--max-time-s",
          "0").assert_refused("report", "--max-time-s must be positive")


def test_progress_goes_to_stderr(paddy, field_run, bags, tmp_path):
    result = paddy("report", bags.of_run(field_run), "--out", tmp_path / "out")

    lines = result.err.splitlines()
    assert lines[-1].startswith("paddy report: read ") and lines[-1].endswith("(100 %)")
    assert len(lines) == 10
    assert "reported " in result.out


def test_a_bag_without_a_machine_takes_the_one_given(paddy, field_run, bags, tmp_path,
                                                      machine_file):
    bag = bags.of_run(field_run, omit={"/machine_description"})
    refused = paddy("report", bag, "--out", tmp_path / "out")

    metrics = report(paddy, bag, tmp_path / "out", "--machine",
                     machine_file({"name": "given"}))

    refused.assert_refused("report", "/machine_description")  # before reading: no progress
    assert "--machine" in refused.err
    assert metrics["machine"] == "given"


# --- what it refuses --------------------------------------------------------------------

def cut_short(bag):
    mcap = next(bag.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2])
    return bag


def never_closed(bag):
    (bag / "metadata.yaml").unlink()
    return bag


def never_following(bags, run):
    """The bag of `run` with every status of the tracker's replaced by its first: READY."""
    messages = bags.run_messages(run)
    ready = next(m for m in messages if m.topic == "/tracking_status")
    return bags.of([dataclasses.replace(m, data=ready.data) if m.topic == ready.topic else m
                    for m in messages])


def cut_first(bags, run, topic):
    """The bag of `run` with its first message on `topic` cut short."""
    messages = bags.run_messages(run)
    first = next(m for m in messages if m.topic == topic)
    return bags.of([dataclasses.replace(m, data=m.data[:30]) if m is first else m
                    for m in messages])


@pytest.mark.parametrize(("make", "message"), [
    (lambda bags, run, tmp: tmp / "nothing", "no bag at"),
    (lambda bags, run, tmp: cut_short(bags.of_run(run)), "cannot be read"),
    (lambda bags, run, tmp: never_closed(bags.of_run(run)), "was not closed"),
    (lambda bags, run, tmp: bags.of([bags.text("/chatter", "hello")]),
     "has no messages on /route, /tracking_status, /ins/odometry, /cmd_safe, /joint_states"),
    (lambda bags, run, tmp: bags.of_run(run, omit={"/route"}), "has no messages on /route"),
    (lambda bags, run, tmp: bags.of_run(run, ins=True, omit={"/cmd_safe"}),
     "has no messages on /cmd_safe"),
    (lambda bags, run, tmp: never_following(bags, run), "never followed a route"),
    (lambda bags, run, tmp: cut_first(bags, run, "/sim/ground_truth"),
     "on /sim/ground_truth at"),
    (lambda bags, run, tmp: cut_first(bags, run, "/sim/joint_states"),
     "on /sim/joint_states at"),
    (lambda bags, run, tmp: cut_first(bags, run, "/tracking_status"),
     "on /tracking_status at"),
    (lambda bags, run, tmp: bags.of_run(run, omit={"/route"}) / "metadata.yaml",
     "has no messages on /route"),
], ids=["missing", "truncated", "not closed", "foreign", "no route", "no commands",
        "no following", "corrupt pose", "corrupt joints", "corrupt status", "metadata.yaml"])
def test_a_bag_it_cannot_report_on_is_refused_in_one_line(paddy, field_run, bags, tmp_path,
                                                          make, message):
    out = tmp_path / "out"
    out.mkdir()
    for name in REPORT_FILES:  # an earlier report's
        (out / name).write_text("earlier")

    refused = paddy("report", make(bags, field_run, tmp_path), "--out", out)

    *progress, error = refused.err.splitlines(keepends=True)
    assert all(line.startswith("paddy report: read ") for line in progress)
    dataclasses.replace(refused, err=error).assert_refused("report", message)
    assert not any(out.iterdir())  # the earlier report's files are gone, none written

