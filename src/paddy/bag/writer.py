"""Writing a rosbag2 bag with MCAP storage without ROS: the folder `ros2 bag record -s mcap`
writes on Jazzy, so `ros2 bag`, Foxglove, `rosbags` and the `mcap` library all open it.

Layout (rosbag2 0.26, TRACKING_AND_ROS.md 5.8): `<folder>/<name>_<i>.mcap`, split by size or
duration, and `<folder>/metadata.yaml` (`rosbag2_bagfile_information` version 9) written when
the bag is closed. Each MCAP file has profile `ros2`; a schema per type (`ros2msg`, the
definition with its dependencies), a channel per topic (message encoding `cdr`, metadata
`offered_qos_profiles` as YAML and `topic_type_hash`), and at its end a `rosbag2` metadata
record holding the bag's metadata as it then stands.

What a crash may lose: messages go into a compressed chunk that is written, flushed and
fsync'ed when it holds `chunk_bytes` or is `chunk_s` old (wall clock), and a topic's schema
and channel are on disk before its first message; a recorder killed or a power cut loses at
most the open chunk, and `paddy.bag.recover` rebuilds the bag from what is on disk.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import yaml

from paddy.bag.reader import METADATA_FILE, BagError
from paddy.bag.types import MessageTypes
from paddy.outputs import write_text_atomic

METADATA_VERSION = 9
"""rosbag2_bagfile_information version of Jazzy (rosbag2 0.26)."""
COMPRESSIONS = ("zstd", "lz4", "none")
"""MCAP chunk compressions."""
LIBRARY = "paddy"
"""The MCAP header's library field."""


@dataclass(frozen=True)
class BagTopic:
    """A topic as a bag records it."""

    name: str
    """The fully qualified topic name, e.g. `/ins/odometry`."""
    type: str
    """The message type, `pkg/msg/Type`."""
    offered_qos: tuple[dict[str, Any], ...] = ()
    """Its publishers' QoS profiles as rosbag2 v9 writes them (`history`, `depth`,
    `reliability`, `durability`, `deadline`, `lifespan`, `liveliness`,
    `liveliness_lease_duration`, `avoid_ros_namespace_conventions`; enum names in lower
    case, durations as `{sec, nsec}`)."""


@dataclass
class _File:
    """One MCAP file of the bag and what went into it."""

    path: Path
    stream: IO[bytes]
    writer: Any
    channels: dict[str, int]
    start_ns: int | None = None
    end_ns: int = 0
    messages: int = 0

    def entry(self) -> dict[str, Any]:
        return file_entry(self.path.name, self.start_ns, self.end_ns, self.messages)


class BagWriter:
    """A new bag at `folder` (refused when the folder exists and is not empty).

    `split_bytes` / `split_s`: start the next MCAP file once the current one has this many
    bytes or spans this much log time (0: never). `chunk_bytes` / `chunk_s`: close the open
    chunk at this size (uncompressed) or wall-clock age. `compression`: one of
    `COMPRESSIONS`. `clock`: the wall clock of `chunk_s` (seconds, monotonic)."""

    def __init__(
        self, folder: str | Path, *, types: MessageTypes, split_bytes: int = 0,
        split_s: float = 0.0, chunk_bytes: int = 1 << 20, chunk_s: float = 1.0,
        compression: str = "zstd", clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise BagError(f"compression {compression!r} is not one of {', '.join(COMPRESSIONS)}")
        if split_bytes < 0 or split_s < 0 or chunk_bytes <= 0 or chunk_s <= 0:
            raise BagError(f"split ({split_bytes} B, {split_s} s) must be >= 0 and chunks "
                           f"({chunk_bytes} B, {chunk_s} s) > 0")
        self.folder = Path(folder)
        if self.folder.exists() and (not self.folder.is_dir() or any(self.folder.iterdir())):
            raise BagError(f"bag {self.folder} exists already; give a new folder")
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise BagError(f"cannot create the bag {self.folder} ({exc.strerror})") from None
        self._types, self._clock = types, clock
        self._split_bytes, self._split_s = split_bytes, split_s
        self._chunk_bytes, self._chunk_s = chunk_bytes, chunk_s
        self._compression = compression
        self.topics: dict[str, BagTopic] = {}
        self.message_counts: dict[str, int] = {}
        self._files: list[_File] = []
        self._file: _File | None = None
        self._open_chunk_bytes = 0
        self._chunk_opened_s = 0.0
        self._closed = False

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    @property
    def bytes_written(self) -> int:
        """Bytes of the bag's files on disk so far (the open chunk not counted)."""
        return sum(f.path.stat().st_size if f.stream.closed else f.stream.tell()
                   for f in self._files)

    @property
    def current_file(self) -> Path | None:
        return None if self._file is None else self._file.path

    def add_topic(self, topic: BagTopic) -> None:
        """Record `topic` from now on (its definition looked up now: BagError when unknown)."""
        if topic.name in self.topics:
            if self.topics[topic.name].type != topic.type:
                raise BagError(f"topic {topic.name} is recorded as {self.topics[topic.name].type},"
                               f" not {topic.type}")
            return
        self._types.definition(topic.type)
        self.topics[topic.name] = topic
        self.message_counts[topic.name] = 0
        if self._file is not None:
            self._register(self._file, topic)

    def write(self, topic: str, log_time_ns: int, data: bytes) -> None:
        """Add one serialized (CDR) message of `topic`, recorded at `log_time_ns`."""
        if self._closed:
            raise BagError(f"bag {self.folder} is closed")
        file = self._file_for(log_time_ns)
        file.writer.add_message(file.channels[topic], log_time=log_time_ns, data=data,
                                publish_time=log_time_ns, sequence=self.message_counts[topic])
        self.message_counts[topic] += 1
        file.messages += 1
        file.start_ns = log_time_ns if file.start_ns is None else min(file.start_ns, log_time_ns)
        file.end_ns = max(file.end_ns, log_time_ns)
        if self._open_chunk_bytes == 0:
            self._chunk_opened_s = self._clock()
        self._open_chunk_bytes += len(data)
        if self._open_chunk_bytes >= self._chunk_bytes:
            self.flush()
        else:
            self.flush_if_old()

    def flush_if_old(self) -> None:
        """Close the open chunk if it is `chunk_s` old (a recorder calls this on a timer, so
        that a quiet topic's last messages reach the disk too)."""
        if self._open_chunk_bytes and self._clock() - self._chunk_opened_s >= self._chunk_s:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and put it on disk (flush and fsync)."""
        if self._file is None:
            return
        self._file.writer.flush()
        os.fsync(self._file.stream.fileno())
        self._open_chunk_bytes = 0

    def close(self) -> None:
        """Finish the last file and write metadata.yaml (whole or not at all)."""
        if self._closed:
            return
        self._closed = True
        if self._file is None:  # nothing recorded: an empty file, as rosbag2 leaves one
            self._file = self._open_file()
        self._finish(self._file)
        write_text_atomic(self.folder / METADATA_FILE,
                          yaml.safe_dump({"rosbag2_bagfile_information": self.metadata()},
                                         sort_keys=False))

    def metadata(self) -> dict[str, Any]:
        """The bag's `rosbag2_bagfile_information` as it stands."""
        return bag_metadata(
            files=[f.entry() for f in self._files],
            topics=[(t, self._types.type_hash(t.type), self.message_counts[t.name])
                    for t in self.topics.values()],
            compression="" if self._compression == "none" else self._compression,
        )

    # -- files -------------------------------------------------------------------------------

    def _file_for(self, log_time_ns: int) -> _File:
        file = self._file
        if file is not None and (
            (self._split_bytes and file.stream.tell() >= self._split_bytes)
            or (self._split_s and file.start_ns is not None
                and (log_time_ns - file.start_ns) * 1e-9 >= self._split_s)
        ):
            self._finish(file)
            file = None
        if file is None:
            file = self._file = self._open_file()
        return file

    def _open_file(self) -> _File:
        from mcap.writer import CompressionType, Writer

        path = self.folder / f"{self.folder.name}_{len(self._files)}.mcap"
        stream = path.open("wb")
        writer = Writer(stream, chunk_size=1 << 62, compression=CompressionType[
            self._compression.upper()], enable_crcs=True)
        writer.start(profile="ros2", library=LIBRARY)
        file = _File(path, stream, writer, {})
        self._files.append(file)
        for topic in self.topics.values():
            self._register(file, topic)
        return file

    def _register(self, file: _File, topic: BagTopic) -> None:
        """The topic's schema and channel, put on disk before its first message."""
        schema = file.writer.register_schema(
            name=topic.type, encoding="ros2msg",
            data=self._types.definition(topic.type).encode())
        file.channels[topic.name] = file.writer.register_channel(
            topic=topic.name, message_encoding="cdr", schema_id=schema, metadata={
                "offered_qos_profiles": yaml.safe_dump(list(topic.offered_qos), sort_keys=False),
                "topic_type_hash": self._types.type_hash(topic.type),
            })
        if file is self._file:
            self.flush()

    def _finish(self, file: _File) -> None:
        file.writer.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(
            self.metadata(), sort_keys=False)})
        file.writer.finish()
        file.stream.flush()
        os.fsync(file.stream.fileno())
        file.stream.close()
        self._open_chunk_bytes = 0
        if file is self._file:
            self._file = None


def file_entry(name: str, start_ns: int | None, end_ns: int, messages: int) -> dict[str, Any]:
    """metadata.yaml's entry of one MCAP file: its name, the log times of its first
    (None: it has no message) and last message, and how many it holds."""
    start = start_ns or 0
    return {"path": name, "starting_time": {"nanoseconds_since_epoch": start},
            "duration": {"nanoseconds": max(0, end_ns - start)}, "message_count": messages}


def bag_metadata(
    *, files: list[dict[str, Any]], topics: list[tuple[BagTopic, str, int]], compression: str,
) -> dict[str, Any]:
    """`rosbag2_bagfile_information` (version 9) of a bag with MCAP `files` (their
    metadata.yaml entries) and `topics` (each with its type hash and message count)."""
    starts = [f["starting_time"]["nanoseconds_since_epoch"] for f in files if f["message_count"]]
    ends = [f["starting_time"]["nanoseconds_since_epoch"] + f["duration"]["nanoseconds"]
            for f in files if f["message_count"]]
    start = min(starts, default=0)
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": max(ends, default=0) - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(count for _, _, count in topics),
        "topics_with_message_count": [
            {"topic_metadata": {"name": topic.name, "type": topic.type,
                                "serialization_format": "cdr",
                                "offered_qos_profiles": list(topic.offered_qos),
                                "type_description_hash": type_hash},
             "message_count": count}
            for topic, type_hash, count in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f["path"] for f in files],
        "files": files,
        "custom_data": {"chunk_compression": compression} if compression else {},
        "ros_distro": "jazzy",
    }
