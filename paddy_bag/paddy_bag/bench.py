"""The recorder measured as it runs on the tractor, a process of its own, for `paddy bench bag`.

- `throughput`: the demo's graph driving at real time (the simulator's sensors at 20 Hz)
  with a synthetic topic at `synthetic_hz` beside it, all recorded: messages and MB per
  second the recorder took, its CPU (percent of one core, from /proc), and the messages it
  lost (gaps in the synthetic sequence and in the stamps of the periodic topics);
- `field_work`: the graph driving the field as fast as it goes (lockstep), recorded on
  simulated time: the bag's size per hour of field work, and its gaps;
- `killed`: the recorder with the synthetic topic alone, killed with SIGKILL after
  `kill_after_s`, the bag rebuilt (`paddy.bag.recover`): the fraction of the messages
  published before the kill that the rebuilt bag holds.

`python -m paddy_bag.bench --rate-hz R --times FILE` is the synthetic publisher: std_msgs/UInt64
on `SYNTHETIC_TOPIC` (reliable, 1000 deep), its data the message's sequence number from 0;
on SIGINT or SIGTERM it writes each message's publish time (system clock, ns) to FILE (.npy).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

SYNTHETIC_TOPIC = "/bench/synthetic"
PERIODIC = ("/sim/ground_truth", "/sim/joint_states", "/ins/odometry")
"""The graph's topics stamped once per simulated period."""
PERIOD_NS = 50_000_000
"""The simulator's sensor period (20 Hz)."""
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


# --- what a bag holds ------------------------------------------------------------------------

def sequence_gaps(sequence: np.ndarray) -> int:
    """Numbers missing from `sequence` between its first and last (repeats not counted)."""
    values = np.unique(sequence)
    return int(values[-1] - values[0] + 1 - len(values)) if len(values) else 0


def stamp_gaps(stamps_ns: np.ndarray, period_ns: int) -> int:
    """Periods missing from a topic stamped once every `period_ns` (stamps in any order)."""
    steps = np.diff(np.unique(stamps_ns))
    return int(np.sum(np.maximum(np.round(steps / period_ns) - 1, 0)))


@dataclass(frozen=True)
class BagFigures:
    """What the bench reads from one bag."""

    messages: int
    data_bytes: int
    """Serialized message bytes (the payload the recorder took)."""
    span_s: float
    """From the first message's log time to the last's."""
    file_bytes: int
    """The bag's files on disk."""
    dropped: int
    """Messages missing: gaps in the synthetic sequence and in the periodic stamps."""
    synthetic: int
    """Messages of the synthetic topic."""
    first_synthetic: int
    """The sequence number of the first of them (those before went out before the recorder
    had subscribed)."""


def bag_figures(folder: Path) -> BagFigures:
    from paddy.bag.reader import open_bag
    from paddy.messages import stamp_ns

    stamps: dict[str, list[int]] = {topic: [] for topic in PERIODIC}
    sequence: list[int] = []
    messages = data_bytes = 0
    with open_bag(folder) as bag:
        for _, _, data in bag.raw():
            messages += 1
            data_bytes += len(data)
        for record in bag.records([t for t in (*PERIODIC, SYNTHETIC_TOPIC) if t in bag.topics]):
            if record.topic == SYNTHETIC_TOPIC:
                sequence.append(record.message.data)
            else:
                stamps[record.topic].append(stamp_ns(record.message.header.stamp))
        span_s = (bag.end_ns - bag.start_ns) * 1e-9
    dropped = sequence_gaps(np.array(sequence, dtype=np.int64)) + sum(
        stamp_gaps(np.array(s, dtype=np.int64), PERIOD_NS) for s in stamps.values())
    file_bytes = sum(p.stat().st_size for p in folder.iterdir())
    return BagFigures(messages, data_bytes, span_s, file_bytes, dropped, len(sequence),
                      min(sequence, default=0))


# --- processes ---------------------------------------------------------------------------------

def find_process(text: str) -> int | None:
    """The pid of a process whose command line contains `text` (not this one)."""
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if text in (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode():
                return int(entry.name)
        except OSError:
            continue
    return None


def cpu_seconds(pid: int) -> float:
    """User and system CPU time of process `pid`, s."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


class CpuMeter:
    """The CPU use (percent of one core) of the process whose command line contains `text`,
    sampled every `period_s` from when it is found until `stop()`."""

    def __init__(self, text: str, period_s: float = 0.5) -> None:
        self._text, self._period_s = text, period_s
        self._first: tuple[float, float] | None = None
        self._last: tuple[float, float] | None = None
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._run, name="cpu meter", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        pid = None
        while not self._stopping.wait(self._period_s):
            pid = pid or find_process(self._text)
            if pid is None:
                continue
            try:
                sample = (time.monotonic(), cpu_seconds(pid))
            except OSError:  # it has ended
                return
            self._first = self._first or sample
            self._last = sample

    def stop(self) -> float:
        """Percent of one core between the first and the last sample (NaN: too few)."""
        self._stopping.set()
        self._thread.join()
        if self._first is None or self._last is None or self._last[0] <= self._first[0]:
            return float("nan")
        return 100.0 * (self._last[1] - self._first[1]) / (self._last[0] - self._first[0])


@contextmanager
def synthetic(rate_hz: float, times: Path, env: dict[str, str]) -> Iterator[None]:
    """The synthetic publisher as a process of its own while the block runs."""
    process = subprocess.Popen([sys.executable, "-m", "paddy_bag.bench", "--rate-hz",
                                str(rate_hz), "--times", str(times)], env={**os.environ, **env})
    try:
        yield
    finally:
        process.send_signal(signal.SIGINT)
        process.wait(timeout=30.0)


# --- the synthetic publisher -------------------------------------------------------------------

def publish(rate_hz: float, times: Path) -> int:
    """Publish `SYNTHETIC_TOPIC` at `rate_hz` until SIGINT or SIGTERM, then write the publish
    times; exit status 0."""
    import rclpy
    from rclpy.qos import QoSProfile
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import UInt64

    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("bench_synthetic")
    publisher = node.create_publisher(UInt64, SYNTHETIC_TOPIC, QoSProfile(depth=1000))
    sent: list[int] = []
    message = UInt64()
    period, due = 1.0 / rate_hz, time.monotonic()
    while not stop.is_set():
        message.data = len(sent)
        publisher.publish(message)
        sent.append(time.time_ns())
        due += period
        delay = due - time.monotonic()
        if delay > 0.0:
            stop.wait(delay)
    np.save(times, np.array(sent, dtype=np.int64))
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def _main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="paddy_bag.bench", description="synthetic publisher")
    parser.add_argument("--rate-hz", type=float, required=True)
    parser.add_argument("--times", type=Path, required=True)
    args = parser.parse_args(argv)
    return publish(args.rate_hz, args.times)


if __name__ == "__main__":
    sys.exit(_main())
