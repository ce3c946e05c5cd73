"""The player replays a bag onto the graph: every message of the selected topics, in order,
at the bag's timing scaled by the rate, with /clock following the bag's log times; it ends
by itself (exit 0) once the bag is played, skips a topic whose type this machine lacks, and
ends with a one-line error (exit 1) on a bag it cannot play."""

from __future__ import annotations

import pytest
from paddy_bridge.node import LATCHED
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Int32, String

from paddy.bag.reader import open_bag

from .bags import RecorderCounts, S, write_bag
from .graph import node_action, spin_until

pytestmark = pytest.mark.ros

BAG_START = 1_700_000_000 * S
STEP = S // 10
"""The test bag: /numbers at 10 Hz for 3 s, /words every 5th step, a latched /status."""
NUMBERS = 30
START_DELAY_S = 3.0
"""The player's wait before the first message, for this test's subscriptions to match its
publishers."""


@pytest.fixture
def bag(tmp_path):
    messages = [("/status", BAG_START, String(data="latched"))]
    for i in range(NUMBERS):
        messages.append(("/numbers", BAG_START + i * STEP, Int32(data=i)))
        if i % 5 == 0:
            messages.append(("/words", BAG_START + i * STEP + 1, String(data=f"word {i}")))
    return write_bag(tmp_path / "source", messages, qos={"/status": LATCHED})


def player(bag, **params):
    return node_action("paddy_bag", "player", params={
        "bag": str(bag), "start_delay_s": START_DELAY_S, **params})


def collect(client: Node, topic: str, cls, qos) -> list:
    received: list = []
    client.create_subscription(cls, topic, received.append, qos)
    return received


def ended(graph, name: str, timeout_s: float = 60.0) -> int:
    """The exit status of node `name`, which must end by itself."""
    return graph.processes[name].wait(timeout=timeout_s)


def test_the_player_replays_the_selected_topics_in_order_with_a_clock_at_the_rate(
        client, start_graph, bag):
    numbers = collect(client, "/numbers", Int32, QoSProfile(depth=100))
    words = collect(client, "/words", String, QoSProfile(depth=100))
    clock = collect(client, "/clock", Clock, qos_profile_sensor_data)
    graph = start_graph(player(bag, rate=10.0, clock="true", clock_hz=100.0,
                               topics="[/numbers, /status]"))
    assert spin_until(client, lambda: graph.failed(), 60.0)
    assert ended(graph, "player") == 0, graph.logs["player"].read_text()
    assert spin_until(client, lambda: len(numbers) == NUMBERS, 5.0)
    assert [m.data for m in numbers] == list(range(NUMBERS))
    assert words == []  # not selected
    times = [m.clock.sec * S + m.clock.nanosec for m in clock]
    assert times == sorted(times) and times[0] == BAG_START
    assert times[-1] == BAG_START + (NUMBERS - 1) * STEP  # the bag's end, last
    # 2.9 s of bag time at 10x: 0.29 s of wall time, ticked at 100 Hz, some 29 values
    assert len(set(times)) > 10
    text = graph.logs["player"].read_text()
    assert "played 31/31 messages (100 %)" in text and "bag played" in text


RATE, CLOCK_HZ = 5.0, 100.0
TICK_NS = round(RATE / CLOCK_HZ * S)
"""Bag time between two /clock messages of the replay recorded."""


def test_a_recorder_on_sim_time_recording_the_replay_gets_the_same_messages_at_their_times(
        client, start_graph, bag, tmp_path):
    counts = RecorderCounts(client)
    replayed = tmp_path / "replayed"
    recording = start_graph(node_action("paddy_bag", "recorder", params={
        "bag": str(replayed), "discovery_period_s": 0.2, "use_sim_time": "true",
        "topics": "[/numbers, /words, /status]"}))
    playing = start_graph(player(bag, rate=RATE, clock="true", clock_hz=CLOCK_HZ))
    assert ended(playing, "player") == 0, playing.logs["player"].read_text()
    with open_bag(bag) as source:
        expected = {t: [r.message.data for r in source.records([t])] for t in source.topics}
        times = [t for _, t, _ in source.raw(["/numbers"])]
    assert spin_until(client, lambda: counts.reached({t: len(m) for t, m in expected.items()}),
                      20.0), counts.values
    assert recording.stop() == {"recorder": 0}, recording.logs["recorder"].read_text()
    counts.close()
    with open_bag(replayed) as copy:  # the same contents (DDS pads the CDR to 4 bytes)
        assert {t: [r.message.data for r in copy.records([t])] for t in copy.topics} == expected
        assert copy.topics["/status"].offered_qos[0].durability.name == "TRANSIENT_LOCAL"
        # logged on the replay's /clock: at its bag time, to a tick (and the timer's jitter)
        copied = [t for _, t, _ in copy.raw(["/numbers"])]
    assert all(abs(a - b) <= 2 * TICK_NS for a, b in zip(copied, times, strict=True)), \
        [(a - b) / S for a, b in zip(copied, times, strict=True)]


def test_a_topic_of_a_type_this_machine_lacks_is_skipped_with_a_warning(
        client, start_graph, tmp_path):
    share = tmp_path / "share"
    (share / "tractor_msgs" / "msg").mkdir(parents=True)
    (share / "tractor_msgs" / "msg" / "Hitch.msg").write_text("float64 height\n")
    bag = write_bag(tmp_path / "foreign", [
        ("/hitch", BAG_START, bytes([0, 1, 0, 0]) + bytes(8)),  # CDR of height 0.0
        ("/numbers", BAG_START + STEP, Int32(data=7)),
    ], types={"/hitch": "tractor_msgs/msg/Hitch"}, share_dirs=[share])
    numbers = collect(client, "/numbers", Int32, QoSProfile(depth=10))
    graph = start_graph(player(bag))
    assert ended(graph, "player") == 0, graph.logs["player"].read_text()
    assert spin_until(client, lambda: len(numbers) == 1, 5.0)
    text = graph.logs["player"].read_text()
    assert "skipping /hitch: message type tractor_msgs/msg/Hitch is not installed here" in text


def cut_short(bag):
    [mcap] = bag.glob("*.mcap")
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    return bag


def never_closed(bag):
    (bag / "metadata.yaml").unlink()
    return bag


@pytest.mark.parametrize(("damage", "message"), [
    (lambda bag: bag.parent / "nothing", "no bag at"),
    (never_closed, "was not closed"),
    (cut_short, "cannot be read"),
], ids=["missing", "never-closed", "cut-short"])
def test_a_bag_it_cannot_play_is_a_one_line_error_and_exit_1(start_graph, bag, damage, message):
    graph = start_graph(player(damage(bag), start_delay_s=0.0))
    assert ended(graph, "player") == 1
    text = graph.logs["player"].read_text()
    assert "Traceback" not in text
    [fatal] = [line for line in text.splitlines() if "[FATAL]" in line]
    assert message in fatal
