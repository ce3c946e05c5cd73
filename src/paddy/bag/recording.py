"""What the recorder records, how it lays the bag out, and how it writes without waiting
for the disk (`paddy_bag.recorder_node`).

Topics: those listed (all the graph has when none are), less those the `exclude` regular
expression finds in their name; topics that appear later are recorded from then on. The
bag's folder, its split into files and its chunks are options of
`paddy.bag.writer.BagWriter`, which `BackgroundWriter` drives from a thread of its own.
"""

from __future__ import annotations

import enum
import queue
import re
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from paddy.bag.writer import BagTopic, BagWriter
from paddy.errors import ConfigError

MIB = 1 << 20
KIB = 1 << 10


class Compression(enum.Enum):
    """Chunk compression of the MCAP files."""

    ZSTD = "zstd"
    LZ4 = "lz4"
    NONE = "none"


def default_bag_name(now: datetime) -> str:
    """rosbag2's name for a bag started at `now`: rosbag2_YYYY_MM_DD-HH_MM_SS."""
    return now.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")


@dataclass(frozen=True, kw_only=True)
class RecorderConfig:
    topics: tuple[str, ...] = ()
    """Topics to record (absolute names); empty: every topic of the graph."""
    exclude: str = field(default="", metadata={"read_only": True})
    """Regular expression: topics in whose name it is found are not recorded ("": none)."""
    bag: str = field(default="", metadata={"read_only": True})
    """The bag's folder, which must not exist yet; "": rosbag2_YYYY_MM_DD-HH_MM_SS (local
    time at start) in the working directory."""
    split_size_mb: float = field(default=0.0, metadata={"range": (0.0, 1e6), "read_only": True})
    """Start a new file once the current one holds this many MiB (0: never)."""
    split_duration_s: float = field(default=0.0, metadata={"range": (0.0, 1e6), "read_only": True})
    """Start a new file once the current one spans this long in log time (0: never)."""
    chunk_kb: int = field(default=1024, metadata={"range": (1, 1 << 20), "read_only": True})
    """Chunk size (KiB of messages): a chunk is compressed and written to disk, with an
    fsync, when it holds this much, so a crash loses at most one chunk."""
    chunk_s: float = field(default=1.0, metadata={"range": (0.01, 3600.0), "read_only": True})
    """A chunk is written to disk at the latest about this long (wall clock) after its first
    message, however little it holds."""
    compression: Compression = field(default=Compression.ZSTD, metadata={"read_only": True})
    """Chunk compression: zstd, lz4 or none."""
    discovery_period_s: float = field(default=0.1,
                                      metadata={"range": (0.05, 3600.0), "read_only": True})
    """How often (wall clock) the graph is searched for topics not recorded yet."""
    progress_period_s: float = field(default=5.0,
                                     metadata={"range": (0.1, 3600.0), "read_only": True})
    """How often (wall clock) the progress line is logged."""

    def __post_init__(self) -> None:
        try:
            re.compile(self.exclude)
        except re.error as exc:
            raise ConfigError(f"exclude {self.exclude!r} is no regular expression: {exc}") from None
        relative = [t for t in self.topics if not t.startswith("/")]
        if relative:
            raise ConfigError(f"topics {relative} must be absolute names (start with '/')")

    def records(self, topic: str) -> bool:
        """Whether `topic` is recorded."""
        listed = not self.topics or topic in self.topics
        return listed and not (self.exclude and re.search(self.exclude, topic))

    def writer_options(self) -> Mapping[str, Any]:
        """The `paddy.bag.writer.BagWriter` options of this configuration."""
        return {
            "split_bytes": round(self.split_size_mb * MIB), "split_s": self.split_duration_s,
            "chunk_bytes": self.chunk_kb * KIB, "chunk_s": self.chunk_s,
            "compression": self.compression.value,
        }


WRITE_PERIOD_S = 0.02
"""How often `BackgroundWriter`'s thread writes what has queued up: one wake-up per period
(not one per message), so a chunk reaches the disk at most this long after `chunk_s`."""


class BackgroundWriter:
    """A `BagWriter` fed through a queue and written from a thread of its own, so that what
    receives the messages never waits for the disk: closing a chunk (compressing it,
    writing and fsync'ing it) takes up to ~150 ms, in which a 1 kHz topic brings 150
    messages. Every `period_s` the thread writes what has queued up and closes the open
    chunk if it is `chunk_s` old (`BagWriter.flush_if_old`). A message the writer refuses
    (disk full) is dropped, counted, and the reason kept in `error`."""

    def __init__(self, writer: BagWriter, *, period_s: float = WRITE_PERIOD_S) -> None:
        self.writer = writer
        self.messages = 0
        """Messages written."""
        self.dropped = 0
        """Messages the writer refused."""
        self.bytes_written = 0
        """Bytes of the bag's files on disk (brought up to date every period)."""
        self.error = ""
        """Why the writer last refused a message ('' while it has not)."""
        self._queue: queue.SimpleQueue[tuple[str, int, bytes]] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._period_s = period_s
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._run, name="bag writer", daemon=True)
        self._thread.start()

    @property
    def backlog(self) -> int:
        """Messages received and not yet written."""
        return self._queue.qsize()

    def add_topic(self, topic: BagTopic) -> None:
        """`BagWriter.add_topic`, at once (BagError when the type is unknown)."""
        with self._lock:
            self.writer.add_topic(topic)

    def write(self, topic: str, log_time_ns: int, data: bytes) -> None:
        """Queue one message of a topic added before (never blocks)."""
        self._queue.put((topic, log_time_ns, data))

    def close(self) -> None:
        """Write what is queued (`write` no longer called), then close the bag
        (`BagWriter.close`)."""
        self._closing.set()
        self._thread.join()
        self.writer.close()
        self._take_bytes()

    def _run(self) -> None:
        while True:
            closing = self._closing.wait(self._period_s)
            while not self._queue.empty():
                if self._guarded(self.writer.write, *self._queue.get()):
                    self.messages += 1
                else:
                    self.dropped += 1
            self._guarded(self.writer.flush_if_old)
            self._guarded(self._take_bytes)
            if closing:
                return

    def _guarded(self, call: Any, *args: Any) -> bool:
        """`call(*args)`; False, with the reason in `error`, when it raises: whatever goes
        wrong, the thread goes on writing the messages that follow."""
        with self._lock:
            try:
                call(*args)
            except Exception as exc:  # the thread's boundary: reported, never its end
                self.error = str(exc) or type(exc).__name__
                return False
        return True

    def _take_bytes(self) -> None:
        self.bytes_written = self.writer.bytes_written
