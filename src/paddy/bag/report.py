"""The report of a field run from its bag (`paddy report`): the metrics and files of
`paddy simulate` for the recorded run (`paddy.bag.run.read_run`), plus what only a recording
tells (where the trajectory came from, the safety events), and figures of the errors over
distance and of the coverage.

Files (`REPORT_FILES`), each whole or not at all: route.csv, trajectory.csv, metrics.json and
report.png as `paddy simulate` writes them (`paddy.sim.plots.write_run`, in the projected
frame of the bag's field or route where it has one), errors.png (`plot_errors_over_distance`)
and, when the bag has the field, coverage.png (`paddy.report.plot_coverage`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

from paddy.bag.run import RecordedRun, read_run

REPORT_FILES = ("route.csv", "trajectory.csv", "metrics.json", "report.png", "errors.png",
                "coverage.png")
"""Every file `write_report` may write."""


def report_metrics(run: RecordedRun, bag: str | Path) -> dict[str, Any]:
    """metrics.json's figures (without `frame`, which `write_run` adds): `paddy simulate`'s
    keys (the simulator's soil and seed are null: a bag does not say them; `lookahead_m` is
    the tracker's median), then `trajectory_source` (`ground_truth` or `ins`), the machine,
    its implement and where the machine came from, and the safety events by time."""
    result = run.result
    return {
        "source": str(bag), "soil": None, "seed": None, "lookahead_m": run.lookahead_m,
        **result.metrics(),
        "trajectory_source": run.source.value,
        "machine": result.vehicle_config.machine.name,
        "machine_source": run.machine_source,
        "implement": result.vehicle_config.implement.name,
        "safe_stops": sum(e.source == "tracker" for e in run.safety_events),
        "safety_events": [dataclasses.asdict(e) for e in run.safety_events],
    }


def write_report(
    bag: str | Path, out: Path, *, machine_file: str | Path | None = None,
    max_time_s: float | None = None, progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Read the run in `bag` and write the report's files into the folder `out`; returns the
    metrics written. `machine_file`, `max_time_s` and `progress` go to `read_run`."""
    run = read_run(bag, machine_file=machine_file, max_time_s=max_time_s, progress=progress)
    return write_run_report(run, bag, out)


def write_run_report(run: RecordedRun, bag: str | Path, out: Path) -> dict[str, Any]:
    """The report's files of `run`, read from `bag`, in the folder `out`; the metrics
    written."""
    from paddy.report import plot_coverage  # matplotlib only when drawing
    from paddy.sim.plots import plot_errors_over_distance, write_run

    result = run.result
    metrics = report_metrics(run, bag)
    name = Path(bag).name
    write_run(result, out, metrics, title=f"{name}: recorded run ({run.source.value})",
              georef=run.georef)
    plot_errors_over_distance(result, out / "errors.png", title=f"{name}: errors over distance")
    if result.field is not None:
        plot_coverage(result.coverage, out / "coverage.png",
                      title=f"{name}: coverage of the {result.vehicle_config.implement.name}")
    return metrics
