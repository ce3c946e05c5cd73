"""`paddy bench fields`: the output contract, the time budget and the summary's pairing and
targets."""

import json

import numpy as np
import pytest

from paddy.bench import fields
from paddy.bench.corpus import CorpusField
from paddy.bench.fields import ROW_KEYS, BudgetExceeded, Settings, bench, summarise, time_budget
from paddy.cli import main
from paddy.machine import default_machine
from paddy.planning.request import PlanRequest

CONFIG = PlanRequest().tillage_config(default_machine())
RECTANGLE = np.array([(0.0, 0.0), (45.0, 0.0), (45.0, 30.0), (0.0, 30.0)])


def _item(name: str, kind: str, vertices) -> CorpusField:
    ring = np.asarray(vertices, dtype=float)
    return CorpusField(name, kind, ring, ring, name)


# --- the contract: a JSON list on stdout, one object per field and pattern ---------------------


def test_a_small_run_prints_a_json_list_of_one_object_per_field_and_pattern(capsys):
    status = main(["bench", "fields", "--json", "--count", "1", "--kinds", "clean", "surveyed",
                   "--budget-s", "60"])
    out, err = capsys.readouterr()
    rows = json.loads(out)
    assert isinstance(rows, list)
    assert [(r["field"], r["pattern"]) for r in rows] == [
        ("clean-000", "X"), ("clean-000", "C"), ("surveyed-000", "X"), ("surveyed-000", "C")]
    for row in rows:
        assert tuple(row) == ROW_KEYS
        assert isinstance(row["ok"], bool) and isinstance(row["reason"], str)
        assert row["ok"] == (row["reason"] == "")
        assert row["plan_ms"] > 0.0 and row["area_ha"] > 0.1 and row["vertices"] >= 3
        assert 95.0 < row["bound_pct"] < 100.0
        if row["ok"]:
            assert row["outside"] == 0 and row["outside_m2"] == 0.0
            assert 0.0 < row["coverage_pct"] <= 100.0 and row["time_s"] > 0.0
            assert row["coverage_gap_pp"] == pytest.approx(
                row["bound_pct"] - row["coverage_pct"], abs=2e-3)
    assert rows[0]["ok"]  # clean-000 of seed 0, 0.34 ha, plans
    assert status == 0
    assert "fields [2/2] surveyed-000" in err and "targets:" in err


def test_worker_processes_give_the_rows_of_one_process_in_corpus_order():
    corpus = [_item("clean-000", "clean", RECTANGLE),
              _item("clean-001", "clean", [(0, 0), (50, 0), (20, 40)])]
    settings = Settings(budget_s=60.0)
    one, two = bench(corpus, settings), bench(corpus, settings, jobs=2)
    strip = [{k: v for k, v in r.items() if k != "plan_ms"} for r in one]
    assert strip == [{k: v for k, v in r.items() if k != "plan_ms"} for r in two]
    assert [r["field"] for r in two] == ["clean-000"] * 2 + ["clean-001"] * 2


def test_a_ring_the_field_refuses_is_a_refused_row_with_the_reason():
    bowtie = _item("clean-000", "clean", [(0, 0), (40, 40), (40, 0), (0, 40)])
    rows = bench([bowtie], Settings(budget_s=60.0))
    assert [r["ok"] for r in rows] == [False, False]
    assert "not a simple polygon" in rows[0]["reason"]
    assert rows[0]["coverage_pct"] is None and rows[0]["outside"] == 0


# --- the time budget --------------------------------------------------------------------------


def test_the_time_budget_interrupts_a_plan_that_runs_on():
    with pytest.raises(BudgetExceeded, match="time budget"), time_budget(0.05):
        while True:
            pass
    with time_budget(5.0):  # and leaves a quick one alone, alarm disarmed after
        sum(range(1000))


# --- the summary -------------------------------------------------------------------------------


def _row(field, kind, pattern, *, ok=True, time_s=100.0, gap=0.2, outside=0, source=None,
         area_ha=0.5, plan_ms=200.0, reason=""):
    row = dict.fromkeys(ROW_KEYS)
    row.update(field=field, kind=kind, pattern=pattern, source=source or field, ok=ok,
               reason=reason, timed_out=False, outside=outside if ok else 0, outside_m2=0.0,
               coverage_pct=99.0 if ok else None, bound_pct=99.0 + gap,
               coverage_gap_pp=gap if ok else None, time_s=time_s if ok else None,
               plan_ms=plan_ms, area_ha=area_ha, vertices=4)
    return row


def test_surveyed_time_is_paired_with_its_clean_polygon_by_source_and_pattern():
    rows = [_row("clean-000", "clean", "X", time_s=100.0),
            _row("clean-000", "clean", "C", time_s=200.0),
            _row("surveyed-000", "surveyed", "X", time_s=103.0, source="clean-000"),
            _row("surveyed-000", "surveyed", "C", time_s=220.0, source="clean-000")]
    fields._pair_surveyed_with_clean(rows)
    assert [r["surveyed_vs_clean_time_pct"] for r in rows] == [None, None, 3.0, 10.0]
    summary = summarise(rows)
    assert summary["surveyed_vs_clean_time_pct"]["within_5"] == 1
    assert not summary["targets"]["surveyed_time_within_5pct_of_clean"]["pass"]
    assert summary["targets"]["every_field_plans"]["pass"]


def test_the_targets_fail_on_a_refusal_a_gap_a_slow_small_plan_and_a_route_outside():
    rows = [_row("clean-000", "clean", "X", gap=0.7, plan_ms=1500.0),
            _row("clean-000", "clean", "C", ok=False, reason="field 'clean-000' is concave (1.0)"),
            _row("clean-001", "clean", "X", outside=2, area_ha=3.0, plan_ms=5000.0)]
    summary = summarise(rows)
    targets = {name: t["pass"] for name, t in summary["targets"].items()}
    assert targets == {
        "every_field_plans": False, "nothing_outside": False,
        "coverage_within_0.5pp_of_bound": False, "surveyed_time_within_5pct_of_clean": None,
        "plan_p95_below_1s_up_to_1ha": False,
    }
    assert summary["refusals"] == {"is concave (...)": 1}
    assert summary["outside"] == ["clean-001 X"]
    assert fields.exit_status(rows) == 1 and fields.exit_status(rows[:2]) == 0
    text = fields.format_summary(summary)
    assert "FAIL  nothing_outside" in text and "n/a   surveyed_time" in text
