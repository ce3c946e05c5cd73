"""`paddy report BAG --out DIR [--machine FILE]`.

Reads a field run from a rosbag2 bag (recorded by the project's recorder or by
`ros2 bag record`, MCAP or sqlite3) and writes what `paddy simulate` writes for a run, from
the bag alone (`paddy.bag.report.write_report`): DIR/metrics.json with `paddy simulate`'s
keys plus the trajectory's source, the safety events and the machine, DIR/route.csv,
DIR/trajectory.csv, DIR/report.png, DIR/errors.png (errors over distance) and, with the
bag's field, DIR/coverage.png. The poses are the simulator's ground truth when the bag has
it, else the tractor's GNSS/INS (`paddy.bag.run`). The machine is the bag's
/machine_description unless --machine gives one (needed for a bag without it).

A progress line goes to stderr every 10 % of the messages read. A bag that is missing,
not a bag, never closed, cut short, without the topics the report needs (named) or without
the tracker following a route is refused with one line (exit 2), and DIR is left without
any of the report's files, as after any failure (`paddy.outputs.OutputFolder`). Exit status
0 whenever the report is written, whatever the run's outcome (metrics.json's `finished`,
`final_state`, `reason` and `boundary_violations` say it).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from paddy.bag.report import REPORT_FILES, write_report
from paddy.errors import ConfigError
from paddy.outputs import OutputFolder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", metavar="BAG", type=Path,
                        help="rosbag2 folder (with metadata.yaml), or its metadata.yaml")
    parser.add_argument("--machine", type=Path, default=None, metavar="FILE",
                        help="machine description (YAML) instead of the bag's "
                             "/machine_description")
    parser.add_argument("--max-time-s", type=float, default=None, metavar="S",
                        help="report the run's first S simulated seconds from the tracker's "
                             "start (default: all it recorded)")
    parser.add_argument(
        "--out", type=Path, required=True, metavar="DIR",
        help=f"output folder, created if missing; the files this command writes "
             f"({', '.join(REPORT_FILES)}) are removed from it first, and again if the "
             f"report fails; other files stay",
    )


def run(args: argparse.Namespace) -> int:
    def progress(read: int, total: int) -> None:
        print(f"paddy report: read {read}/{total} messages ({100 * read / total:.0f} %)",
              file=sys.stderr, flush=True)

    if args.max_time_s is not None and not args.max_time_s > 0.0:
        raise ConfigError(f"--max-time-s must be positive, got {args.max_time_s}")
    with OutputFolder(args.out, REPORT_FILES) as out:
        metrics = write_report(args.bag, out.path, machine_file=args.machine,
                               max_time_s=args.max_time_s, progress=progress)
    covered = "" if metrics["skipped_pct"] is None else f", skipped {metrics['skipped_pct']:.2f} %"
    print(
        f"reported {metrics['time_s']:.0f} s from {args.bag} ({metrics['trajectory_source']}, "
        f"{metrics['final_state']}: {metrics['reason']}): lateral RMSE "
        f"{100 * metrics['lateral_rmse_m']:.1f} cm, heading RMSE "
        f"{metrics['heading_rmse_deg']:.2f} deg{covered}, {metrics['stops']} stops, "
        f"{len(metrics['safety_events'])} safety events -> {args.out}"
    )
    return 0
