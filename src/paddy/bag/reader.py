"""Reading a rosbag2 bag (a folder with `metadata.yaml` and its `.mcap` or `.db3` files), one
recorded by `paddy_bag`'s recorder or by `ros2 bag record`, without ROS: the `rosbags`
library, with each message type taken from the definitions the bag carries (REP 2011 type
hashes checked), so a bag recorded with types this machine has never seen still reads.

Every failure is a `BagError` naming the bag and what is wrong with it: no such folder, a
folder that is no bag, a bag that was never closed (`paddy bag recover` rebuilds it), one cut
short, one without the topics a reader needs.
"""

from __future__ import annotations

import contextlib
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from paddy.errors import PaddyError

METADATA_FILE = "metadata.yaml"
"""The bag's description, written when the bag is closed (rosbag2 layout)."""
STORAGE_SUFFIXES = (".mcap", ".db3")
"""The storage files of a rosbag2 bag: MCAP (Jazzy's default) and sqlite3."""


class BagError(PaddyError):
    """A bag that cannot be read as asked: missing, not a bag, not closed, truncated, or
    without a topic the reader needs."""


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag."""

    name: str
    type: str
    """The message type, `pkg/msg/Type`."""
    count: int
    """Messages of this topic in the bag."""
    offered_qos: tuple[Any, ...]
    """The QoS profiles its publishers offered (`rosbags.rosbag2.metadata.Qos`)."""


@dataclass(frozen=True)
class Record:
    """One message of a bag, decoded: its topic, the time it was recorded (ns since the
    epoch, or since the simulation's start where the recorder ran on sim time) and the
    message (fields named as in its .msg definition)."""

    topic: str
    log_time_ns: int
    message: Any


class Bag:
    """An open bag (`open_bag`); a context manager that closes it."""

    def __init__(self, path: Path, reader: Any) -> None:
        self.path = path
        self._reader = reader
        self.topics: dict[str, TopicInfo] = {}
        for name, info in reader.topics.items():
            qos = tuple(q for c in info.connections for q in c.ext.offered_qos_profiles)
            self.topics[name] = TopicInfo(name, info.msgtype or "", info.msgcount, qos)

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self._reader.close()

    @property
    def start_ns(self) -> int:
        return self._reader.start_time

    @property
    def end_ns(self) -> int:
        return self._reader.end_time

    @property
    def message_count(self) -> int:
        return self._reader.message_count

    def require(self, *topics: str) -> None:
        """BagError naming those of `topics` the bag lacks (or has no message of)."""
        missing = [t for t in topics if t not in self.topics or not self.topics[t].count]
        if missing:
            have = ", ".join(sorted(self.topics)) or "none"
            raise BagError(f"bag {self.path} has no messages on {', '.join(missing)} "
                           f"(it has: {have})")

    def raw(self, topics: Collection[str] = ()) -> Iterator[tuple[str, int, bytes]]:
        """(topic, log time ns, serialized CDR) of every message on `topics` (all when
        empty), in log-time order."""
        unknown = sorted(set(topics) - set(self.topics))
        if unknown:
            raise BagError(f"bag {self.path} has no topic {', '.join(unknown)}")
        wanted = [c for c in self._reader.connections if not topics or c.topic in topics]
        try:
            for connection, timestamp, data in self._reader.messages(connections=wanted):
                yield connection.topic, timestamp, data
        except BagError:
            raise
        except Exception as exc:  # a chunk cut short or corrupt, whatever the library says
            raise BagError(f"bag {self.path} is damaged after {self._where(exc)}") from None

    def records(self, topics: Collection[str] = ()) -> Iterator[Record]:
        """Every message on `topics` (all when empty), decoded, in log-time order."""
        for topic, timestamp, data in self.raw(topics):
            yield self.decode(topic, timestamp, data)

    def decode(self, topic: str, timestamp: int, data: bytes) -> Record:
        """The message `data` of `raw(...)` on `topic`, logged at `timestamp` ns, decoded."""
        msgtype = self.topics[topic].type
        try:
            message = self._reader.deserialize(data, msgtype)
        except Exception as exc:
            raise BagError(f"bag {self.path}: a {msgtype} message on {topic} at "
                           f"{timestamp} ns does not decode ({exc})") from None
        return Record(topic, timestamp, message)

    def _where(self, exc: Exception) -> str:
        return f"some of its messages ({' '.join(str(exc).split()) or type(exc).__name__})"


def open_bag(path: str | Path) -> Bag:
    """The bag at `path` (its folder, or its metadata.yaml), open for reading."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    folder = Path(path)
    if folder.name == METADATA_FILE:
        folder = folder.parent
    if not folder.exists():
        raise BagError(f"no bag at {folder}")
    if not folder.is_dir():
        raise BagError(f"{folder} is not a bag: a rosbag2 bag is a folder with {METADATA_FILE}")
    storage = sorted(p.name for p in folder.iterdir() if p.suffix in STORAGE_SUFFIXES)
    if not (folder / METADATA_FILE).is_file():
        if storage:
            files = ", ".join(storage) if len(storage) <= 3 else f"{len(storage)} storage files"
            raise BagError(f"bag {folder} was not closed (no {METADATA_FILE} beside {files}): "
                           f"rebuild it with `paddy bag recover {folder}`")
        raise BagError(f"{folder} is not a bag: no {METADATA_FILE} and no .mcap or .db3 files")
    try:
        reader = AnyReader([folder], default_typestore=get_typestore(Stores.ROS2_JAZZY))
        reader.open()
    except Exception as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        raise BagError(f"bag {folder} cannot be read ({message}); if its recorder was cut off, "
                       f"rebuild it with `paddy bag recover {folder}`") from None
    return Bag(folder, reader)
