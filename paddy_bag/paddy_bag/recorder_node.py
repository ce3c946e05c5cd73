"""recorder: records the graph's topics to a rosbag2 bag with MCAP storage.

Every `discovery_period_s` the graph is searched for topics to record
(`paddy.bag.recording.RecorderConfig.records`) that have a publisher, so a topic that appears
later is recorded from then on. Each is subscribed as serialized messages (no per-type code;
the type's class only makes the subscription) with a QoS that matches all its publishers
(`paddy_bag.qos.recording_qos`), and added to the bag with their offered QoS and the type's
definition (`paddy.bag.types.MessageTypes`, paddy_msgs' from its installed .msg files). Each
message is logged at its receive time on the node's clock (the system clock; the ROS clock
with use_sim_time, as rosbag2 does) and handed to `paddy.bag.recording.BackgroundWriter`,
whose thread writes it with `paddy.bag.writer.BagWriter`: the executor never waits for the
disk. A topic whose type this machine lacks is left out with a warning.

On SIGINT/SIGTERM the node is destroyed, which closes the bag (metadata.yaml written); a
recorder killed loses at most the open chunk (`chunk_kb`, `chunk_s`; `paddy bag recover`
rebuilds the rest). Reports on `/diagnostics` (topics, messages, MiB, current file, the
backlog not yet written, messages the disk refused, each topic's count) and logs a progress
line every `progress_period_s`.
"""

from __future__ import annotations

import sys
from datetime import datetime
from functools import partial
from pathlib import Path
from typing import Any, NoReturn

from ament_index_python import get_search_paths
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from paddy_bridge.node import ConfigParameters, NodeMain, StatusPublisher
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from paddy.bag.recording import MIB, BackgroundWriter, RecorderConfig, default_bag_name
from paddy.bag.types import MessageTypes
from paddy.bag.writer import BagTopic, BagWriter
from paddy.errors import PaddyError
from paddy_bag.interfaces import message_class, topic_list
from paddy_bag.qos import offered_qos, recording_qos

COUNT_KEY = "messages "
"""The key of a topic's message count in the recorder's status is this and the topic."""


def status_name(recorder: str) -> str:
    """The name of the `/diagnostics` status of the recorder node called `recorder`."""
    return f"{recorder}: bag"


def recorded_counts(status: DiagnosticStatus) -> dict[str, int]:
    """Topic -> messages written, as a recorder's status says."""
    return {kv.key.removeprefix(COUNT_KEY): int(kv.value) for kv in status.values
            if kv.key.startswith(COUNT_KEY)}


def share_dirs() -> list[Path]:
    """The `share` folders of the ROS install and overlays (AMENT_PREFIX_PATH), where each
    package's message definitions lie (`<share>/<package>/msg/*.msg`)."""
    return [Path(prefix) / "share" for prefix in get_search_paths()]


class RecorderNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        """`kwargs`: rclpy `Node`'s (e.g. cli_args, use_global_arguments)."""
        super().__init__("recorder", **kwargs)
        try:
            topics = topic_list(self, "topics to record; empty: all, also those that appear "
                                      "later")
            self._config = ConfigParameters(self, RecorderConfig,
                                            default=RecorderConfig(topics=topics)).config
        except (PaddyError, TypeError, ValueError) as exc:  # topics the config refuses
            self._fail(exc)
        folder = Path(self._config.bag or default_bag_name(datetime.now()))
        try:
            writer = BagWriter(folder, types=MessageTypes(share_dirs()),
                               **self._config.writer_options())
        except PaddyError as exc:
            self._fail(exc)
        self._bag = BackgroundWriter(writer)
        self._recorded: dict[str, Any] = {}
        """Topic -> its subscription."""
        self._left_out: set[str] = set()
        """Topics that cannot be recorded here (warned about once)."""
        self._reported_error = ""
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self._config.discovery_period_s, self._discover, clock=steady)
        self.create_timer(self._config.progress_period_s, self._progress, clock=steady)
        self._status_out = StatusPublisher(self, self._diagnostics)
        self.get_logger().info(
            f"recording to {folder}: "
            + (", ".join(self._config.topics) if self._config.topics else "all topics")
            + (f" except those matching {self._config.exclude!r}" if self._config.exclude else "")
        )
        self._discover()

    def _fail(self, exc: Exception) -> NoReturn:
        self.get_logger().fatal(str(exc))
        raise SystemExit(1) from None

    def _discover(self) -> None:
        """Subscribe to each topic to record that has publishers and is not recorded yet."""
        for name, types in self.get_topic_names_and_types():
            if name in self._recorded or name in self._left_out or not self._config.records(name):
                continue
            offers = [info.qos_profile for info in self.get_publishers_info_by_topic(name)]
            if not offers:
                continue  # subscribers only: no QoS to match yet
            try:
                cls = message_class(types[0])
                self._bag.add_topic(BagTopic(name, types[0],
                                             tuple(offered_qos(o) for o in offers)))
            except (ImportError, PaddyError) as exc:
                self.get_logger().warning(f"not recording {name}: {exc}")
                self._left_out.add(name)
                continue
            self._recorded[name] = self.create_subscription(
                cls, name, partial(self._on_message, name), recording_qos(offers), raw=True)
            self.get_logger().info(f"recording {name} ({types[0]})")
            self._status_out.publish()

    def _on_message(self, topic: str, data: bytes) -> None:
        self._bag.write(topic, self.get_clock().now().nanoseconds, data)

    def _summary(self) -> str:
        return (f"{self._bag.messages} messages on {len(self._recorded)} topics, "
                f"{self._bag.bytes_written / MIB:.1f} MiB")

    def _progress(self) -> None:
        self.get_logger().info(f"recorded {self._summary()}")

    def _diagnostics(self) -> DiagnosticStatus:
        """ERROR while the disk refuses messages (the reason logged once), else OK."""
        error = self._bag.error
        if error and error != self._reported_error:
            self.get_logger().error(f"cannot write the bag: {error}")
        self._reported_error = error
        writer = self._bag.writer
        values = {"topics": len(self._recorded), "messages": self._bag.messages,
                  "mib": f"{self._bag.bytes_written / MIB:.3f}",
                  "file": writer.current_file or "", "backlog": self._bag.backlog,
                  "dropped": self._bag.dropped,
                  **{COUNT_KEY + t: n for t, n in writer.message_counts.items()}}
        return DiagnosticStatus(
            name=status_name(self.get_name()), hardware_id=str(writer.folder),
            level=DiagnosticStatus.ERROR if error else DiagnosticStatus.OK,
            message=(f"cannot write: {error}" if error
                     else f"recording {len(self._recorded)} topics"),
            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
        )

    def destroy_node(self) -> None:
        """Write what is queued and close the bag (metadata.yaml), then the node."""
        folder = self._bag.writer.folder
        try:
            self._bag.close()
        except (OSError, PaddyError) as exc:
            self.get_logger().error(f"cannot close the bag {folder}: {exc}")
        else:
            self.get_logger().info(f"bag {folder} closed: {self._summary()}")
        super().destroy_node()


main = NodeMain(RecorderNode)
"""The `recorder` executable."""


if __name__ == "__main__":
    sys.exit(main())
