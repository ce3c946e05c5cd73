"""`paddy bench drivers --json`: one JSON object with the output contract's figures, on a
short run (no timing asserted)."""

from __future__ import annotations

import json
import numbers

import pytest

from paddy.cli import main

pytestmark = pytest.mark.ros

CONTRACT = ("sbg_frames_per_s", "sbg_mb_per_s", "latency_p50_ms", "latency_p99_ms",
            "watchdog_ms", "reconnect_s", "fuzz_bytes", "fuzz_rejected_frames", "fuzz_crashes",
            "hil_lateral_rmse_m", "direct_lateral_rmse_m")


@pytest.mark.usefixtures("can_between_processes")
def test_the_drivers_bench_prints_one_object_with_the_contracts_figures(domain_id, capfd):
    assert main(["bench", "drivers", "--json", "--fuzz-bytes", "20000", "--stream-s", "2",
                 "--hil-time-s", "20"]) == 0
    figures = json.loads(capfd.readouterr().out)
    assert isinstance(figures, dict)
    for key in CONTRACT:
        assert isinstance(figures[key], numbers.Real) and not isinstance(figures[key], bool), key
    # each decoder got its bytes, and none crashed or took a corrupted frame
    for decoder in ("sbg", "dxl", "eps"):
        assert figures[f"fuzz_{decoder}_bytes"] >= 20000
        assert figures[f"fuzz_{decoder}_crashes"] == 0
    assert figures["fuzz_bytes"] == sum(figures[f"fuzz_{d}_bytes"] for d in ("sbg", "dxl", "eps"))
    assert figures["fuzz_crashes"] == 0 and figures["fuzz_rejected_frames"] > 0
    assert 0.0 < figures["latency_p50_ms"] <= figures["latency_p99_ms"]
    assert figures["latency_epochs"] == 400
    assert figures["watchdog_limit_ms"] == pytest.approx(300.0)  # 0.25 s + one 20 Hz period
    assert figures["hil_time_s"] == pytest.approx(20.0, abs=0.1)
    assert figures["hil_boundary_violations"] == figures["direct_boundary_violations"] == 0


def test_a_bad_figure_size_is_refused_with_one_line(capsys):
    assert main(["bench", "drivers", "--json", "--fuzz-bytes", "0"]) == 2
    err = capsys.readouterr().err
    assert "--fuzz-bytes must be positive" in err and "Traceback" not in err
