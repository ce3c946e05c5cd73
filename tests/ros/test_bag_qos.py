"""QoS of recording and replay: the recorder asks no more than every publisher offers, the
bag keeps each offer as rosbag2 v9 writes it, and the player offers what was recorded."""

from __future__ import annotations

import pytest
from paddy_bag.qos import (
    PLAYBACK_DEPTH,
    RECORDING_DEPTH,
    offered_qos,
    playback_qos,
    recording_qos,
)
from paddy_bridge.node import LATCHED
from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from rosbags.rosbag2.metadata import parse_qos

pytestmark = pytest.mark.ros

RELIABLE = QoSProfile(depth=10)
SENSOR = qos_profile_sensor_data
INFINITE = Duration(nanoseconds=2**63 - 1)
"""How the graph reports an unset deadline, lifespan or lease (RMW_DURATION_INFINITE)."""


@pytest.mark.parametrize(("offers", "reliability", "durability"), [
    ([RELIABLE], ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE),
    ([LATCHED], ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL),
    ([SENSOR], ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE),
    # mixed publishers: only what all of them offer
    ([RELIABLE, SENSOR], ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE),
    ([LATCHED, RELIABLE], ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE),
])
def test_the_recorder_requests_what_every_publisher_offers_with_a_deep_history(
        offers, reliability, durability):
    qos = recording_qos(offers)
    assert (qos.reliability, qos.durability) == (reliability, durability)
    assert (qos.history, qos.depth) == (HistoryPolicy.KEEP_LAST, RECORDING_DEPTH)


def test_an_offer_is_kept_as_rosbag2_v9_writes_it_and_rosbags_reads_it_back():
    offer = QoSProfile(depth=0, history=HistoryPolicy.UNKNOWN, durability=LATCHED.durability,
                       deadline=INFINITE, lifespan=INFINITE,
                       liveliness_lease_duration=Duration(seconds=2, nanoseconds=5))
    recorded = offered_qos(offer)
    assert recorded == {
        "history": "unknown", "depth": 0, "reliability": "reliable",
        "durability": "transient_local",
        "deadline": {"sec": 9223372036, "nsec": 854775807},
        "lifespan": {"sec": 9223372036, "nsec": 854775807},
        "liveliness": "system_default",
        "liveliness_lease_duration": {"sec": 2, "nsec": 5},
        "avoid_ros_namespace_conventions": False,
    }
    [read] = parse_qos([recorded])
    assert (read.reliability.name, read.durability.name) == ("RELIABLE", "TRANSIENT_LOCAL")


@pytest.mark.parametrize(("offers", "reliability", "durability", "depth"), [
    ([LATCHED], ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL, 1),
    ([SENSOR], ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE, PLAYBACK_DEPTH),
    ([RELIABLE, SENSOR], ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE, PLAYBACK_DEPTH),
    ([], ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE, PLAYBACK_DEPTH),  # no offers
])
def test_the_player_offers_what_the_recorded_publishers_offered(
        offers, reliability, durability, depth):
    recorded = parse_qos([offered_qos(o) for o in offers])
    qos = playback_qos(recorded)
    assert (qos.reliability, qos.durability, qos.depth) == (reliability, durability, depth)
