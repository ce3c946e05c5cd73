"""What the recorder records and how it lays the bag out (`paddy_bag.recorder_node`).

Topics: those listed (all the graph has when none are), less those the `exclude` regular
expression finds in their name; topics that appear later are recorded from then on. The
bag's folder, its split into files and its chunks are options of
`paddy.bag.writer.BagWriter`.
"""

from __future__ import annotations

import enum
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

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
    """A chunk is written to disk at the latest this long (log time) after its first
    message, however little it holds."""
    compression: Compression = field(default=Compression.ZSTD, metadata={"read_only": True})
    """Chunk compression: zstd, lz4 or none."""
    discovery_period_s: float = field(default=1.0,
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
