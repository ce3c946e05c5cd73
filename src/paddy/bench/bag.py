"""`paddy bench bag --json`: the recorder's figures, in one JSON object.

Three runs, the recorder a process of its own in each (`paddy_bag.bench`):
- throughput: the demo's graph driving the field at real time (its sensors at 20 Hz) plus a
  synthetic topic at `--synthetic-hz` (default 1 kHz), for `--record-s`: `msgs_per_s` and
  `mb_per_s` (serialized messages taken), `recorder_cpu_pct` (percent of one core);
- field work: the graph driving `--field-s` of the field as fast as it goes, recorded on
  simulated time: `bag_mb_per_hour` (the bag's files per hour of field work);
- a kill: the recorder of the synthetic topic killed with SIGKILL `--kill-after-s` after it
  subscribed,
  its bag rebuilt (`paddy bag recover`): `recoverable_fraction`, the messages published
  before the kill that the rebuilt bag holds (the recorder's chunks are `--chunk-s` long
  at most, so the loss is about one chunk's worth).
`dropped` counts the messages missing from the first two bags (target 0): gaps in the
synthetic sequence and in the stamps of the periodic topics. Needs the colcon overlay
(`scripts/env.sh`).
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import tempfile
import time
from pathlib import Path

import numpy as np

from paddy.bag.recover import recover
from paddy.bench import require_positive
from paddy.errors import PaddyError
from paddy.field import FIELD_SPEC_HELP, load_field


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--field", default="default", help=FIELD_SPEC_HELP)
    parser.add_argument("--record-s", type=float, default=60.0, metavar="S",
                        help="seconds of the real-time recording (throughput, CPU)")
    parser.add_argument("--synthetic-hz", type=float, default=1000.0, metavar="HZ",
                        help="rate of the synthetic topic recorded beside the graph")
    parser.add_argument("--field-s", type=float, default=600.0, metavar="S",
                        help="simulated seconds of field work recorded for the bag's size")
    parser.add_argument("--kill-after-s", type=float, default=60.0, metavar="S",
                        help="seconds of recording before the recorder is killed")
    parser.add_argument("--chunk-s", type=float, default=0.5, metavar="S",
                        help="the recorder's chunk_s in the kill run")


def run(args: argparse.Namespace) -> dict:
    require_positive(args, "record_s", "synthetic_hz", "field_s", "kill_after_s", "chunk_s")
    try:
        from paddy_bringup.demo import Drive, graph_run
        from paddy_bringup.launcher import Graph, LaunchDescription, NodeAction

        from paddy_bag import bench
    except ImportError as exc:
        raise PaddyError(f"the bag bench needs ROS 2 and the colcon overlay (run it under "
                         f"scripts/env.sh): {exc}") from exc
    field = load_field(args.field)
    domain = int(os.environ.get("ROS_DOMAIN_ID") or random.randint(1, 49))
    env = {"ROS_DOMAIN_ID": str(domain)}
    os.environ.update(env)
    with tempfile.TemporaryDirectory(prefix="paddy-bench-bag-") as tmp:
        folder = Path(tmp)
        # throughput: real time, the synthetic topic beside the graph
        drive = Drive(field=field, logs=folder / "logs-a", bag=folder / "throughput",
                      rate_factor=1.0, max_time_s=args.record_s)
        meter = bench.CpuMeter(f"bag:={drive.bag}")
        with bench.synthetic(args.synthetic_hz, folder / "a.npy", env):
            graph_run(drive)
            cpu_pct = meter.stop()
        throughput = bench.bag_figures(drive.bag)
        # field work: as fast as the lockstep loop goes, logged on simulated time
        drive = Drive(field=field, logs=folder / "logs-b", bag=folder / "field",
                      max_time_s=args.field_s)
        graph_run(drive)
        field_work = bench.bag_figures(drive.bag)
        # the kill
        killed = folder / "killed"
        recorder = NodeAction("paddy_bag", "recorder", "recorder", (
            "-r", "__node:=recorder", "-p", f"bag:={killed}", "-p", "discovery_period_s:=0.1",
            "-p", f"topics:=[{bench.SYNTHETIC_TOPIC}]", "-p", f"chunk_s:={args.chunk_s}"))
        with bench.synthetic(args.synthetic_hz, folder / "c.npy", env):
            graph = Graph(LaunchDescription([recorder]), env=env, log_dir=folder)
            subscribed = f": recording {bench.SYNTHETIC_TOPIC} ("  # not "not recording"
            deadline = time.monotonic() + 60.0
            while subscribed not in graph.logs["recorder"].read_text():
                if time.monotonic() > deadline or graph.failed():
                    graph.stop()
                    raise PaddyError(f"the recorder never subscribed to {bench.SYNTHETIC_TOPIC}")
                time.sleep(0.1)
            time.sleep(args.kill_after_s)
            graph.processes["recorder"].send_signal(signal.SIGKILL)
            killed_ns = time.time_ns()
            graph.stop()
        recover(killed)
        rebuilt = bench.bag_figures(killed)
        # from the first message the recorder took (it subscribed after the publisher began)
        published = int(np.count_nonzero(np.load(folder / "c.npy") < killed_ns)) \
            - rebuilt.first_synthetic
    if not (throughput.synthetic and field_work.messages and rebuilt.synthetic):
        raise PaddyError(f"nothing recorded: {throughput.synthetic} synthetic messages, "
                         f"{field_work.messages} of field work, {rebuilt.synthetic} before the "
                         f"kill")
    mib = 1 << 20
    return {
        "msgs_per_s": throughput.messages / throughput.span_s,
        "mb_per_s": throughput.data_bytes / mib / throughput.span_s,
        "dropped": throughput.dropped + field_work.dropped,
        "recorder_cpu_pct": cpu_pct,
        "bag_mb_per_hour": field_work.file_bytes / mib / (field_work.span_s / 3600.0),
        "recoverable_fraction": rebuilt.synthetic / published,
        "record_s": throughput.span_s,
        "synthetic_hz": args.synthetic_hz,
        "synthetic_msgs": throughput.synthetic,
        "field_s": field_work.span_s,
        "field_bag_mb": field_work.file_bytes / mib,
        "kill_after_s": args.kill_after_s,
        "chunk_s": args.chunk_s,
        "published_before_kill": published,
        "recovered": rebuilt.synthetic,
    }
