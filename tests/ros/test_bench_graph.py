"""`paddy bench graph --json`: its output contract, on a short drive (no timing asserted)."""

from __future__ import annotations

import json
import numbers

import pytest

from paddy.cli import main

pytestmark = pytest.mark.ros

FIGURES = {
    "graph_realtime_factor": float,
    "in_process_realtime_factor": float,
    "ratio": float,
    "graph_lateral_rmse_m": float,
    "in_process_lateral_rmse_m": float,
    "graph_boundary_violations": int,
    "in_process_boundary_violations": int,
    "time_s": float,
}


@pytest.mark.parametrize(("flags", "mode"), [([], "composed"), (["--processes"], "processes")],
                         ids=["composed", "processes"])
def test_the_graph_bench_prints_both_runs_side_by_side(domain_id, capfd, flags, mode):
    assert main(["bench", "graph", "--json", "--max-time-s", "20", "--seed", "2", *flags]) == 0
    (row,) = json.loads(capfd.readouterr().out)
    assert row["graph_mode"] == mode
    for key, kind in FIGURES.items():
        assert isinstance(row[key], numbers.Real) and not isinstance(row[key], bool), key
        assert kind is float or isinstance(row[key], int), key
    assert row["field"] == "pentagon" and row["seed"] == 2 and row["soil"] == "wet"
    assert row["graph_realtime_factor"] > 0.0 and row["in_process_realtime_factor"] > 0.0
    assert row["ratio"] == pytest.approx(
        row["graph_realtime_factor"] / row["in_process_realtime_factor"]
    )
    # both runs drove the same 20 s of the same route
    assert row["time_s"] == pytest.approx(20.0, abs=0.1)
    assert row["graph_lateral_rmse_m"] >= 0.0 and row["in_process_lateral_rmse_m"] >= 0.0
    assert row["graph_boundary_violations"] == row["in_process_boundary_violations"] == 0


def test_a_bad_time_limit_is_refused_with_one_line(capsys):
    assert main(["bench", "graph", "--json", "--max-time-s", "-3"]) == 2
    err = capsys.readouterr().err
    assert "max-time-s must be positive" in err and "Traceback" not in err
