"""Helpers of the recorder and player tests: a bag written from messages, and what a
running recorder says it has written (its /diagnostics status)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from paddy_bag.qos import offered_qos
from paddy_bag.recorder_node import recorded_counts, status_name
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import serialize_message

from paddy.bag.types import MessageTypes
from paddy.bag.writer import BagTopic, BagWriter

VOLATILE = QoSProfile(depth=10)


def kept(depth: int) -> QoSProfile:
    """Reliable, transient local, keeping `depth` messages: a recorder whose subscription
    matches the publisher only after the first messages went out still gets them all (a
    volatile publisher's first messages race the recorder's discovery of it)."""
    return QoSProfile(depth=depth, durability=DurabilityPolicy.TRANSIENT_LOCAL)
S = 1_000_000_000


def type_name(message: Any) -> str:
    """`pkg/msg/Type` of an rclpy message."""
    return f"{type(message).__module__.split('.')[0]}/msg/{type(message).__name__}"


def write_bag(
    folder: Path, messages: Iterable[tuple[str, int, Any]], *,
    qos: Mapping[str, QoSProfile] | None = None, types: Mapping[str, str] | None = None,
    share_dirs: Sequence[Path] = (),
) -> Path:
    """A bag at `folder` of `messages` (topic, log time ns, rclpy message or serialized
    bytes), each topic offered `qos[topic]` (default `VOLATILE`) by one publisher, its type
    `types[topic]` or the type of its first message."""
    writer = BagWriter(folder, types=MessageTypes(share_dirs))
    with writer:
        for topic, log_time_ns, message in messages:
            if topic not in writer.topics:
                profile = (qos or {}).get(topic, VOLATILE)
                name = (types or {}).get(topic) or type_name(message)
                writer.add_topic(BagTopic(topic, name, (offered_qos(profile),)))
            data = message if isinstance(message, bytes) else serialize_message(message)
            writer.write(topic, log_time_ns, data)
    return folder


class RecorderCounts:
    """The message counts a recorder reports on /diagnostics, as `client` hears them (spin
    it, e.g. with `graph.spin_until`)."""

    def __init__(self, client: Node, recorder: str = "recorder") -> None:
        self._client, self._name = client, status_name(recorder)
        self.values: dict[str, str] = {}
        self.counts: dict[str, int] = {}
        self.stamp_ns = 0
        """When the recorder published the last status (system clock)."""
        self._subscription = client.create_subscription(DiagnosticArray, "/diagnostics",
                                                        self._on_diagnostics, 100)

    def _on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            if status.name == self._name:
                self.values = {kv.key: kv.value for kv in status.values}
                self.counts = recorded_counts(status)
                self.stamp_ns = message.header.stamp.sec * S + message.header.stamp.nanosec

    def count(self, topic: str) -> int:
        return self.counts.get(topic, 0)

    def reached(self, counts: Mapping[str, int]) -> bool:
        """Whether the recorder has written `counts[topic]` messages of each topic."""
        return all(self.count(topic) >= n for topic, n in counts.items())

    def reported_after(self, time_ns: int) -> bool:
        """Whether a status published after `time_ns` (system clock) has come."""
        return self.stamp_ns > time_ns

    def close(self) -> None:
        self._client.destroy_subscription(self._subscription)
