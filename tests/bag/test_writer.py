"""The bag writer makes the folder `ros2 bag record -s mcap` makes on Jazzy: metadata.yaml
version 9 and MCAP files with the ros2 profile, which rosbags and the mcap library both read
back message for message."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from paddy.bag.reader import BagError, open_bag
from paddy.bag.types import MessageTypes
from paddy.bag.writer import BagTopic, BagWriter

REPO = Path(__file__).resolve().parents[2]
TYPES = MessageTypes([REPO])  # the repository root holds paddy_msgs/msg/*.msg
STORE = get_typestore(Stores.ROS2_JAZZY)
FOREVER = {"sec": 9223372036, "nsec": 854775807}
LATCHED = {"history": "keep_last", "depth": 1, "reliability": "reliable",
           "durability": "transient_local", "deadline": FOREVER, "lifespan": FOREVER,
           "liveliness": "automatic", "liveliness_lease_duration": FOREVER,
           "avoid_ros_namespace_conventions": False}


def text(i: int) -> bytes:
    return bytes(STORE.serialize_cdr(STORE.types["std_msgs/msg/String"](data=f"message {i}"),
                                     "std_msgs/msg/String"))


def write_bag(folder: Path, n: int, **options) -> BagWriter:
    with BagWriter(folder, types=TYPES, **options) as writer:
        writer.add_topic(BagTopic("/chatter", "std_msgs/msg/String", (LATCHED,)))
        for i in range(n):
            writer.write("/chatter", 1_000_000_000 + i * 10_000_000, text(i))
    return writer


def mcap_messages(folder: Path) -> list[tuple[str, int, bytes]]:
    out = []
    for path in sorted(folder.glob("*.mcap")):
        with path.open("rb") as stream:
            reader = make_reader(stream)
            assert reader.get_header().profile == "ros2"
            for schema, channel, message in reader.iter_messages():
                assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
                assert yaml.safe_load(channel.metadata["offered_qos_profiles"]) == [LATCHED]
                out.append((channel.topic, message.log_time, message.data))
    return out


def test_every_message_reads_back_with_rosbags_and_with_the_mcap_library(tmp_path):
    write_bag(tmp_path / "bag", 500)
    with open_bag(tmp_path / "bag") as bag:
        assert bag.topics["/chatter"].count == 500 == bag.message_count
        read = [(r.topic, r.log_time_ns, r.message.data) for r in bag.records()]
    assert read == [("/chatter", 1_000_000_000 + i * 10_000_000, f"message {i}")
                    for i in range(500)]
    assert [(t, ns, data) for t, ns, data in mcap_messages(tmp_path / "bag")] == [
        ("/chatter", 1_000_000_000 + i * 10_000_000, text(i)) for i in range(500)]


def test_metadata_yaml_is_jazzys_version_9_with_types_qos_hashes_and_counts(tmp_path):
    write_bag(tmp_path / "bag", 20)
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["message_count"] == 20
    assert info["starting_time"]["nanoseconds_since_epoch"] == 1_000_000_000
    assert info["duration"]["nanoseconds"] == 19 * 10_000_000
    [topic] = info["topics_with_message_count"]
    assert topic["message_count"] == 20
    assert topic["topic_metadata"] == {
        "name": "/chatter", "type": "std_msgs/msg/String", "serialization_format": "cdr",
        "offered_qos_profiles": [LATCHED],
        "type_description_hash": STORE.hash_rihs01("std_msgs/msg/String"),
    }
    assert info["relative_file_paths"] == ["bag_0.mcap"]


def test_project_messages_carry_their_definitions_so_a_reader_without_ros_decodes_them(tmp_path):
    route_type = "paddy_msgs/msg/Route"
    store = get_typestore(Stores.ROS2_JAZZY)
    from rosbags.typesys import get_types_from_msg

    store.register(get_types_from_msg(TYPES.definition(route_type), route_type))
    msg = store.types
    stamp = msg["builtin_interfaces/msg/Time"](sec=3, nanosec=0)
    route = msg[route_type](
        header=msg["std_msgs/msg/Header"](stamp=stamp, frame_id="map"), operation="tillage",
        pattern="C", crs="EPSG:5186", origin_easting=1.0, origin_northing=2.0, waypoints=[],
        summary=msg["paddy_msgs/msg/RouteSummary"](*[0.0] * 10, 4, 7, *[0.0] * 5))
    with BagWriter(tmp_path / "bag", types=TYPES) as writer:
        writer.add_topic(BagTopic("/route", route_type, (LATCHED,)))
        writer.write("/route", 5, bytes(store.serialize_cdr(route, route_type)))
    with open_bag(tmp_path / "bag") as bag:
        [record] = bag.records()
    assert record.message.crs == "EPSG:5186" and record.message.summary.inner_tracks == 7
    assert TYPES.type_hash(route_type) == store.hash_rihs01(route_type)


@pytest.mark.parametrize("split", [{"split_bytes": 3_000}, {"split_s": 1.0}])
def test_a_split_bag_lists_its_files_and_reads_back_whole(tmp_path, split):
    write_bag(tmp_path / "bag", 1000, chunk_bytes=1_000, **split)
    files = sorted(p.name for p in (tmp_path / "bag").glob("*.mcap"))
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]
    assert len(files) > 2 and sorted(info["relative_file_paths"]) == files
    assert sum(f["message_count"] for f in info["files"]) == 1000
    if "split_s" in split:  # 10 ms apart: 100 messages per second of log time
        assert all(f["duration"]["nanoseconds"] < 1_000_000_000 for f in info["files"])
    with open_bag(tmp_path / "bag") as bag:
        assert [r.message.data for r in bag.records()] == [f"message {i}" for i in range(1000)]
    assert len(mcap_messages(tmp_path / "bag")) == 1000


def test_an_old_chunk_reaches_the_disk_on_the_next_look_even_when_no_message_comes(tmp_path):
    now = [0.0]
    writer = BagWriter(tmp_path / "bag", types=TYPES, chunk_s=1.0, clock=lambda: now[0])
    writer.add_topic(BagTopic("/chatter", "std_msgs/msg/String"))
    writer.write("/chatter", 1, text(1))
    on_disk = writer.bytes_written
    writer.flush_if_old()
    assert writer.bytes_written == on_disk  # young: still in memory
    now[0] = 1.0
    writer.flush_if_old()
    assert writer.bytes_written > on_disk
    writer.close()


def test_an_existing_bag_a_bad_compression_and_an_unknown_type_are_refused(tmp_path):
    write_bag(tmp_path / "bag", 1)
    with pytest.raises(BagError, match="exists already"):
        BagWriter(tmp_path / "bag", types=TYPES)
    with pytest.raises(BagError, match="compression 'gzip'"):
        BagWriter(tmp_path / "other", types=TYPES, compression="gzip")
    writer = BagWriter(tmp_path / "third", types=TYPES)
    with pytest.raises(BagError, match="no definition of acme_msgs/msg/Widget"):
        writer.add_topic(BagTopic("/widget", "acme_msgs/msg/Widget"))
    writer.close()
