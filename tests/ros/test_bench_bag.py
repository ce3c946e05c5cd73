"""`paddy bench bag --json`: its output contract on short runs (no timing asserted), and the
rules by which it counts lost messages."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from paddy_bag.bench import sequence_gaps, stamp_gaps

from paddy.cli import main

pytestmark = pytest.mark.ros

CONTRACT = ("msgs_per_s", "mb_per_s", "dropped", "recorder_cpu_pct", "bag_mb_per_hour",
            "recoverable_fraction")


def test_a_sequence_loses_the_numbers_missing_between_its_ends_not_its_repeats():
    assert sequence_gaps(np.array([3, 4, 4, 7, 5])) == 1  # 6
    assert sequence_gaps(np.array([], dtype=np.int64)) == 0


def test_a_periodic_topic_loses_the_periods_missing_between_its_stamps():
    period = 50
    assert stamp_gaps(np.array([0, 50, 100, 250, 300, 300]), period) == 2  # 150, 200
    assert stamp_gaps(np.array([0, 20, 50, 99]), period) == 0  # a shorter step, rounding


def test_the_bag_bench_prints_the_recorders_figures(domain_id, capfd):
    assert main(["bench", "bag", "--json", "--record-s", "5", "--field-s", "30",
                 "--kill-after-s", "5", "--synthetic-hz", "200"]) == 0
    figures = json.loads(capfd.readouterr().out)
    for key in CONTRACT:
        assert isinstance(figures[key], int | float) and not math.isnan(figures[key]), key
    assert figures["dropped"] == 0
    assert figures["msgs_per_s"] > 200.0  # the synthetic topic alone gives that much
    assert 0.0 < figures["recorder_cpu_pct"] < 100.0
    assert figures["bag_mb_per_hour"] > 0.0 and figures["field_s"] >= 30.0
    # killed after 5 s: at most the open chunk (0.5 s) and what was in flight is lost
    assert 0.8 < figures["recoverable_fraction"] <= 1.0


def test_a_bad_duration_is_refused_with_one_line(capsys):
    assert main(["bench", "bag", "--json", "--record-s", "0"]) == 2
    err = capsys.readouterr().err
    assert "--record-s must be positive" in err and "Traceback" not in err
