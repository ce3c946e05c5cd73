"""What the recorder records: the listed topics (all when none are) less those the exclude
expression finds; its bag name and writer options."""

from __future__ import annotations

from datetime import datetime

import pytest

from paddy.bag.reader import open_bag
from paddy.bag.recording import BackgroundWriter, Compression, RecorderConfig, default_bag_name
from paddy.bag.types import MessageTypes
from paddy.bag.writer import BagTopic, BagWriter
from paddy.errors import ConfigError

from .test_writer import text


@pytest.mark.parametrize(("config", "topic", "recorded"), [
    # all topics
    (RecorderConfig(), "/ins/imu", True),
    (RecorderConfig(), "/rosout", True),
    # listed topics only
    (RecorderConfig(topics=("/route", "/cmd")), "/route", True),
    (RecorderConfig(topics=("/route", "/cmd")), "/cmd_safe", False),
    # exclude: found anywhere in the name
    (RecorderConfig(exclude="^/ins/"), "/ins/imu", False),
    (RecorderConfig(exclude="^/ins/"), "/sim/ins/imu", True),
    (RecorderConfig(exclude="rosout|parameter_events"), "/parameter_events", False),
    (RecorderConfig(topics=("/cmd",), exclude="cmd"), "/cmd", False),
])
def test_the_recorder_takes_the_listed_topics_less_the_excluded(config, topic, recorded):
    assert config.records(topic) is recorded


def test_a_bag_is_named_as_rosbag2_names_it():
    assert default_bag_name(datetime(2026, 3, 4, 5, 6, 7)) == "rosbag2_2026_03_04-05_06_07"


def test_the_writer_options_are_in_bytes_and_seconds():
    config = RecorderConfig(split_size_mb=1.5, split_duration_s=60.0, chunk_kb=64, chunk_s=0.5,
                            compression=Compression.LZ4)
    assert config.writer_options() == {
        "split_bytes": 1_572_864,  # 1.5 x 2^20
        "split_s": 60.0, "chunk_bytes": 65_536,  # 64 x 2^10
        "chunk_s": 0.5, "compression": "lz4",
    }


@pytest.mark.parametrize(("options", "message"), [
    ({"exclude": "(unclosed"}, "exclude '\\(unclosed' is no regular expression"),
    ({"topics": ("/cmd", "ins/imu")}, "must be absolute names"),
])
def test_an_impossible_recorder_config_is_refused_with_the_value(options, message):
    with pytest.raises(ConfigError, match=message):
        RecorderConfig(**options)


def background_writer(folder, **options) -> BackgroundWriter:
    writer = BagWriter(folder, types=MessageTypes(), **options)
    writer.add_topic(BagTopic("/chatter", "std_msgs/msg/String"))
    return BackgroundWriter(writer)


def test_the_background_writer_writes_every_message_in_order_across_its_files(tmp_path):
    bag = background_writer(tmp_path / "bag", split_bytes=2_000, chunk_bytes=500)
    for i in range(300):
        bag.write("/chatter", i, text(i))
    bag.close()
    files = sorted((tmp_path / "bag").glob("*.mcap"))
    assert len(files) > 1 and bag.messages == 300 and bag.dropped == 0 and not bag.error
    assert bag.bytes_written == sum(f.stat().st_size for f in files)
    with open_bag(tmp_path / "bag") as recorded:
        assert [r.message.data for r in recorded.records()] == [f"message {i}"
                                                                for i in range(300)]


def test_a_message_the_writer_refuses_is_counted_and_those_after_it_are_written(tmp_path):
    bag = background_writer(tmp_path / "bag")
    bag.write("/chatter", 0, text(0))
    bag.write("/never_added", 1, text(1))
    bag.write("/chatter", 2, text(2))
    bag.close()
    assert (bag.messages, bag.dropped) == (2, 1) and "/never_added" in bag.error
    with open_bag(tmp_path / "bag") as recorded:
        assert recorded.topics["/chatter"].count == 2
