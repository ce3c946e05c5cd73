"""The recorder records every message of the graph's topics (those that appear after it
started too) into a rosbag2 bag with MCAP storage that `rosbags` and the `mcap` library
open, with each topic's type, definition and offered QoS; it closes the bag on SIGINT and
SIGTERM, loses at most the open chunk when killed, and splits the bag by size or duration."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator

import pytest
import yaml
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from mcap.reader import make_reader
from paddy_bridge.node import LATCHED
from paddy_msgs.msg import Route, RouteWaypoint
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu
from std_msgs.msg import Header, String

from paddy.bag.reader import BagError, open_bag
from paddy.bag.recording import KIB, MIB
from paddy.bag.recover import recover

from .bags import RecorderCounts, S, kept
from .graph import node_action, spin_until

pytestmark = pytest.mark.ros


@pytest.fixture
def counts(client: Node) -> Iterator[RecorderCounts]:
    watch = RecorderCounts(client)
    yield watch
    watch.close()


def start_recorder(start_graph, bag, **params):
    graph = start_graph(node_action("paddy_bag", "recorder", params={
        "bag": str(bag), "discovery_period_s": 0.2, **params}))
    return graph


def publish_when_recorded(client: Node, publisher, messages, *, period_s: float = 0.0) -> None:
    """Publish `messages` once the recorder subscribes to `publisher`'s topic (every
    `period_s`)."""
    assert spin_until(client, lambda: publisher.get_subscription_count() > 0, 20.0), \
        f"the recorder never subscribed to {publisher.topic_name}"
    for message in messages:
        publisher.publish(message)
        if period_s:
            time.sleep(period_s)


def route(n: int) -> Route:
    return Route(operation="tillage", pattern="X",
                 waypoints=[RouteWaypoint(position=Point(x=float(i), y=2.0 * i))
                            for i in range(n)])


def test_the_recorder_records_every_message_with_its_type_definition_and_offered_qos(
        client, start_graph, counts, tmp_path):
    bag = tmp_path / "bag"
    latched = client.create_publisher(Route, "/route", LATCHED)
    latched.publish(route(3))  # before the recorder starts: it gets it as a late joiner
    graph = start_recorder(start_graph, bag)
    chatter = client.create_publisher(String, "/chatter", kept(50))
    publish_when_recorded(client, chatter, [String(data=f"hello {i}") for i in range(50)])
    points = client.create_publisher(Point, "/late", kept(5))  # a topic appearing later
    publish_when_recorded(client, points, [Point(x=float(i)) for i in range(5)])
    published = {"/route": 1, "/chatter": 50, "/late": 5}
    assert spin_until(client, lambda: counts.reached(published), 20.0), counts.values
    # best effort: what went out before the recorder's side matched is lost, what came after
    # is recorded (a status sent 0.5 s after the last one has them all)
    imu = client.create_publisher(Imu, "/ins/imu", qos_profile_sensor_data)
    publish_when_recorded(client, imu, [Imu(header=Header(stamp=Time(sec=i)))
                                        for i in range(40)], period_s=0.01)
    last_ns = time.time_ns()
    assert spin_until(client, lambda: counts.reported_after(last_ns + S // 2), 20.0)
    published["/ins/imu"] = counts.count("/ins/imu")
    assert published["/ins/imu"] > 0
    assert graph.stop() == {"recorder": 0}, graph.logs["recorder"].read_text()
    for publisher in (latched, chatter, imu, points):
        client.destroy_publisher(publisher)

    with open_bag(bag) as recorded:
        assert {t: recorded.topics[t].count for t in published} == published
        assert recorded.topics["/route"].type == "paddy_msgs/msg/Route"
        [record] = recorded.records(["/route"])
        assert [w.position.y for w in record.message.waypoints] == [0.0, 2.0, 4.0]
        assert [r.message.data for r in recorded.records(["/chatter"])] == [
            f"hello {i}" for i in range(50)]
        [route_qos] = recorded.topics["/route"].offered_qos
        assert (route_qos.reliability.name, route_qos.durability.name) == (
            "RELIABLE", "TRANSIENT_LOCAL")
        stamps = [r.message.header.stamp.sec for r in recorded.records(["/ins/imu"])]
        assert stamps == list(range(40 - len(stamps), 40))  # the last ones, none skipped
        [imu_qos] = recorded.topics["/ins/imu"].offered_qos
        assert (imu_qos.reliability.name, imu_qos.durability.name) == ("BEST_EFFORT", "VOLATILE")

    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert (info["version"], info["storage_identifier"]) == (9, "mcap")
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    for name, count in published.items():
        assert topics[name]["message_count"] == count
        metadata = topics[name]["topic_metadata"]
        assert metadata["type_description_hash"].startswith("RIHS01_")
        assert metadata["offered_qos_profiles"][0]["reliability"] in ("reliable", "best_effort")
    assert topics["/route"]["topic_metadata"]["offered_qos_profiles"][0]["durability"] == \
        "transient_local"

    seen: dict[str, int] = dict.fromkeys(published, 0)
    for path in info["relative_file_paths"]:
        with (bag / path).open("rb") as stream:
            reader = make_reader(stream)
            assert reader.get_header().profile == "ros2"
            for schema, channel, _message in reader.iter_messages(topics=list(published)):
                assert yaml.safe_load(channel.metadata["offered_qos_profiles"])
                assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
                seen[channel.topic] += 1
    assert seen == published


@pytest.mark.parametrize(("sig", "compression"), [
    (signal.SIGINT, "zstd"), (signal.SIGTERM, "lz4"), (signal.SIGINT, "none"),
], ids=["sigint-zstd", "sigterm-lz4", "sigint-none"])
def test_a_signal_closes_the_bag_with_every_message(client, start_graph, counts, tmp_path, sig,
                                                    compression):
    bag = tmp_path / "bag"
    graph = start_recorder(start_graph, bag, topics="[/chatter]", compression=compression)
    chatter = client.create_publisher(String, "/chatter", kept(30))
    publish_when_recorded(client, chatter, [String(data=str(i)) for i in range(30)])
    assert spin_until(client, lambda: counts.reached({"/chatter": 30}), 20.0), counts.values
    recorder = graph.processes["recorder"]
    recorder.send_signal(sig)
    assert recorder.wait(timeout=10.0) == 0, graph.logs["recorder"].read_text()
    client.destroy_publisher(chatter)
    assert (bag / "metadata.yaml").is_file()
    with open_bag(bag) as recorded:
        assert {t: i.count for t, i in recorded.topics.items()} == {"/chatter": 30}
    [mcap] = bag.glob("*.mcap")
    with mcap.open("rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    assert chunks and {c.compression for c in chunks} == {"" if compression == "none"
                                                          else compression}
    assert "Traceback" not in graph.logs["recorder"].read_text()


CHUNK_KB = 4
"""The SIGKILL test's chunks: closed by size only (`chunk_s` an hour)."""


def test_a_recorder_killed_loses_at_most_the_chunk_it_had_open(
        client, start_graph, counts, tmp_path):
    bag = tmp_path / "bag"
    graph = start_recorder(start_graph, bag, topics="[/load]", chunk_kb=CHUNK_KB,
                           chunk_s=3600.0)
    load = client.create_publisher(String, "/load", kept(3000))
    messages = [String(data=f"{i:06d}" + "x" * 200) for i in range(3000)]
    publish_when_recorded(client, load, messages, period_s=0.001)  # 1 kHz, about 3 s
    assert spin_until(client, lambda: counts.reached({"/load": len(messages)}), 30.0), \
        counts.values
    graph.processes["recorder"].kill()
    graph.processes["recorder"].wait()
    client.destroy_publisher(load)
    with pytest.raises(BagError, match="was not closed"):
        open_bag(bag)

    found = recover(bag)
    per_chunk = CHUNK_KB * KIB // len(serialize_message(messages[0])) + 1
    """The most messages the open chunk holds (it closes once it reaches chunk_kb)."""
    assert len(messages) - per_chunk <= found.topics["/load"] <= len(messages)
    with open_bag(bag) as recovered:
        recorded = [r.message.data for r in recovered.records(["/load"])]
    assert recorded == [m.data for m in messages[:len(recorded)]]  # the first ones, in order


@pytest.mark.parametrize(("params", "check"), [
    ({"split_size_mb": 0.01, "chunk_kb": 2}, "size"),
    ({"split_duration_s": 0.3}, "duration"),
], ids=["by-size", "by-duration"])
def test_the_bag_is_split_into_files_by_size_or_duration(
        client, start_graph, counts, tmp_path, params, check):
    bag = tmp_path / "bag"
    graph = start_recorder(start_graph, bag, topics="[/chatter]", **params)
    n = 150
    chatter = client.create_publisher(String, "/chatter", kept(n))
    noise = [String(data=os.urandom(150).hex()) for _ in range(n)]  # zstd cannot shrink it
    publish_when_recorded(client, chatter, noise,
                          period_s=0.01)  # 1.5 s: 5 spans of 0.3 s; 45 kB: 4 files of 10 kB
    assert spin_until(client, lambda: counts.reached({"/chatter": n}), 20.0), counts.values
    assert graph.stop() == {"recorder": 0}, graph.logs["recorder"].read_text()
    client.destroy_publisher(chatter)

    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = info["files"]
    assert len(files) >= 3
    assert info["relative_file_paths"] == [f["path"] for f in files]
    assert sorted(p.name for p in bag.glob("*.mcap")) == sorted(info["relative_file_paths"])
    assert sum(f["message_count"] for f in files) == n
    if check == "duration":
        assert all(f["duration"]["nanoseconds"] < params["split_duration_s"] * S for f in files)
    else:
        sizes = [(bag / f["path"]).stat().st_size for f in files]
        assert all(size >= params["split_size_mb"] * MIB for size in sizes[:-1])
    with open_bag(bag) as recorded:
        assert recorded.topics["/chatter"].count == n
