"""Rebuilding a bag whose recorder was cut off (SIGKILL, power loss): what `ros2 bag reindex`
does for a rosbag2 folder. Every MCAP file is read record by record up to where it breaks
off; a file without its summary is rewritten whole from the messages read (a chunk cut in
the middle is lost, as the writer's design allows), and metadata.yaml is written anew from
the files."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from paddy.bag.reader import METADATA_FILE, BagError
from paddy.bag.writer import BagTopic, bag_metadata, file_entry
from paddy.outputs import write_text_atomic


@dataclass(frozen=True)
class Recovery:
    """What `recover` found."""

    messages: int
    """Messages in the rebuilt bag."""
    files: int
    rewritten: tuple[str, ...]
    """The files that had been cut off, now rewritten whole."""
    topics: dict[str, int]
    """Messages per topic."""


@dataclass
class _Topic:
    topic: BagTopic
    type_hash: str
    count: int = 0


def recover(folder: str | Path) -> Recovery:
    """Rebuild the bag at `folder` in place; BagError when there is nothing to rebuild."""
    folder = Path(folder)
    if not folder.is_dir():
        raise BagError(f"no bag at {folder}")
    paths = sorted(folder.glob("*.mcap"), key=_file_index)
    if not paths:
        raise BagError(f"{folder} has no .mcap files to recover")
    topics: dict[str, _Topic] = {}
    entries, rewritten = [], []
    for path in paths:
        entry, complete = _rebuild(path, topics)
        entries.append(entry)
        if not complete:
            rewritten.append(path.name)
    listed = [(t.topic, t.type_hash, t.count) for t in topics.values()]
    write_text_atomic(folder / METADATA_FILE, yaml.safe_dump(
        {"rosbag2_bagfile_information": bag_metadata(files=entries, topics=listed,
                                                     compression="zstd")}, sort_keys=False))
    return Recovery(messages=sum(t.count for t in topics.values()), files=len(paths),
                    rewritten=tuple(rewritten),
                    topics={name: t.count for name, t in topics.items()})


def _file_index(path: Path) -> tuple[int, str]:
    """`name_<i>.mcap` files in the order of i."""
    match = re.search(r"_(\d+)$", path.stem)
    return (int(match.group(1)) if match else -1, path.name)


def _rebuild(path: Path, topics: dict[str, _Topic]) -> tuple[dict[str, Any], bool]:
    """Copy the readable records of `path` into a complete MCAP file that replaces it;
    the file's metadata.yaml entry, and whether it was complete already (then untouched)."""
    from mcap.records import Channel, DataEnd, Message, Schema
    from mcap.stream_reader import StreamReader
    from mcap.writer import Writer

    temp = path.with_name(path.name + ".recovering")
    schemas: dict[int, Schema] = {}
    channels: dict[int, tuple[int, str]] = {}
    start, end, count, complete = None, 0, 0, False
    with path.open("rb") as source, temp.open("wb") as target:
        writer = Writer(target)
        writer.start(profile="ros2", library="paddy recover")
        schema_ids: dict[int, int] = {}
        try:
            for record in StreamReader(source, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    schema = schemas[record.schema_id]
                    if record.schema_id not in schema_ids:
                        schema_ids[record.schema_id] = writer.register_schema(
                            schema.name, schema.encoding, schema.data)
                    channels[record.id] = (writer.register_channel(
                        record.topic, record.message_encoding, schema_ids[record.schema_id],
                        record.metadata), record.topic)
                    if record.topic not in topics:
                        topics[record.topic] = _Topic(*_described(record, schema))
                elif isinstance(record, Message) and record.channel_id in channels:
                    channel, topic = channels[record.channel_id]
                    writer.add_message(channel, log_time=record.log_time, data=record.data,
                                       publish_time=record.publish_time,
                                       sequence=record.sequence)
                    topics[topic].count += 1
                    count += 1
                    start = record.log_time if start is None else min(start, record.log_time)
                    end = max(end, record.log_time)
                elif isinstance(record, DataEnd):
                    complete = True
        except Exception:  # the file breaks off here (truncated record, bad CRC, cut chunk)
            complete = False
        writer.finish()
    if complete:
        temp.unlink()
    else:
        temp.replace(path)
    return file_entry(path.name, start, end, count), complete


def _described(channel: Any, schema: Any) -> tuple[BagTopic, str]:
    """The topic of an MCAP channel (ros2 profile) and its type hash: the one the channel
    names, else computed from the schema's definition."""
    qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles") or "[]")
    type_hash = channel.metadata.get("topic_type_hash") or _hash_of(schema)
    return BagTopic(channel.topic, schema.name, tuple(qos if isinstance(qos, list) else [])), \
        type_hash


def _hash_of(schema: Any) -> str:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    try:
        store.register(get_types_from_msg(schema.data.decode(), schema.name))
        return store.hash_rihs01(schema.name)
    except Exception:  # an IDL schema or one rosbags cannot parse: rosbag2 leaves it empty
        return ""
