"""`paddy bench NAME --json`: benchmarks that check results, then print measured figures.

Each benchmark module under `paddy.bench` defines `add_arguments(parser)` and
`run(args) -> list[dict]`; it raises `PaddyError` (exit 2) when a result is wrong, before
any figure is printed. One whose rows carry wrong results among expected ones (`fields`:
a corpus where refusals are findings) defines `exit_status(rows)` instead, after printing.
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import sys

BENCHMARKS: dict[str, tuple[str, str]] = {
    "planner": ("paddy.bench.planner", "tillage planner on the reference fields"),
    "entry-exit": ("paddy.bench.entry_exit", "entry-exit A* planner, chapter 5 pentagon case"),
    "sequence": ("paddy.bench.sequence", "puddling track order (GA, gathering, exact) and traffic"),
    "tracking": ("paddy.bench.tracking", "tracker vs simulator on the reference fields"),
    "coverage": ("paddy.bench.coverage", "traffic-intensity raster against exact swept areas"),
    "fields": ("paddy.bench.fields", "tillage X and C on a seeded corpus of realistic outlines"),
    "graph": ("paddy.bench.graph", "the lockstep node graph against the in-process loop"),
    "drivers": ("paddy.bench.drivers", "the hardware drivers: decoding, fuzzing, latency, "
                "watchdog, reconnection, hardware in the loop"),
    "bag": ("paddy.bench.bag", "the recorder: throughput, CPU, bag size, a SIGKILL's loss"),
}
"""Benchmark name -> (module, one-line help)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="benchmark", required=True, metavar="BENCHMARK")
    for name, (module, help_text) in BENCHMARKS.items():
        bench = sub.add_parser(name, help=help_text, description=help_text)
        bench.add_argument("--json", action="store_true", help="print the figures as JSON")
        bench.set_defaults(_bench_module=module)
        importlib.import_module(module).add_arguments(bench)


def run(args: argparse.Namespace) -> int:
    module = importlib.import_module(args._bench_module)
    rows = module.run(args)  # rows, or one object of figures
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        machine = platform.processor() or platform.machine()
        print(f"# {args.benchmark} on {platform.node()} ({machine})")
        for row in [rows] if isinstance(rows, dict) else rows:
            print("  ".join(f"{k}={v}" for k, v in row.items()))
    # a benchmark that reports wrong results among its rows names its exit status
    return module.exit_status(rows) if hasattr(module, "exit_status") else 0
