"""QoS of recording and replay, adapted to the publishers as rosbag2 does.

- `offered_qos`: a publisher's offered profile as rosbag2 (metadata version 9) records it:
  enum names in lower case, durations as {sec, nsec} (infinite: 2^63 - 1 ns).
- `recording_qos`: what the recorder requests of a topic: reliable only if every publisher
  offers reliable, transient local only if every one offers it (a request stricter than an
  offer matches nothing), and a deep history so that a recorder falling behind drops nothing.
- `playback_qos`: what the player offers: the recorded publishers' reliability and
  durability where they all offered it, and the history they kept.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from paddy_bridge.node import RECORDED
from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

RECORDING_DEPTH = RECORDED.depth
"""Messages the recorder's subscriptions hold while it falls behind: as many as the lockstep
loop's publishers keep for it (at 1 kHz a second's worth)."""
PLAYBACK_DEPTH = 1000
"""Messages a player's volatile publisher holds for a subscriber that lags."""


def _time(duration: Duration) -> dict[str, int]:
    sec, nsec = divmod(duration.nanoseconds, 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def offered_qos(profile: QoSProfile) -> dict[str, Any]:
    """`profile` (as `get_publishers_info_by_topic` reports it) as a rosbag2 v9 QoS dict."""
    return {
        "history": HistoryPolicy(profile.history).name.lower(),
        "depth": profile.depth,
        "reliability": ReliabilityPolicy(profile.reliability).name.lower(),
        "durability": DurabilityPolicy(profile.durability).name.lower(),
        "deadline": _time(profile.deadline),
        "lifespan": _time(profile.lifespan),
        "liveliness": LivelinessPolicy(profile.liveliness).name.lower(),
        "liveliness_lease_duration": _time(profile.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": profile.avoid_ros_namespace_conventions,
    }


def recording_qos(offers: Sequence[QoSProfile]) -> QoSProfile:
    """The subscription that receives from every publisher offering `offers`."""
    reliable = bool(offers) and all(o.reliability == ReliabilityPolicy.RELIABLE for o in offers)
    latched = bool(offers) and all(o.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                   for o in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=RECORDING_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def playback_qos(recorded: Sequence[Any]) -> QoSProfile:
    """The publisher replaying a topic whose publishers offered `recorded`
    (`rosbags.rosbag2.metadata.Qos`, as `paddy.bag.reader.TopicInfo.offered_qos`): reliable
    unless one offered best effort, transient local (keeping as many messages as the deepest
    offer, at least one) where all offered it; a bag without offers: reliable, volatile."""
    best_effort = any(q.reliability.name == "BEST_EFFORT" for q in recorded)
    latched = bool(recorded) and all(q.durability.name == "TRANSIENT_LOCAL" for q in recorded)
    depth = max([q.depth for q in recorded] + [1]) if latched else PLAYBACK_DEPTH
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )
