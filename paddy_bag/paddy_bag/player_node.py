"""player: replays a bag onto the graph with its original timing, scaled by `rate`.

Reads the bag with `paddy.bag.reader.open_bag` and publishes each message of the selected
`topics` (all when empty) as it was recorded (serialized CDR, unconverted) when
`paddy.bag.playback.Playback` says it is due, on a publisher of the topic's type with the
QoS its recorded publishers offered (`paddy_bag.qos.playback_qos`), from a thread of its
own, so the executor stays free for /clock. With `clock`, publishes /clock
(rosgraph_msgs/Clock) at `clock_hz` from the bag's log times (`PlaybackTiming.bag_ns`), so a
graph on sim time runs on the replay. Logs a progress line every `progress_period_s` and
ends (exit 0) once the bag is played. A topic whose type this machine lacks is skipped with
a warning; no bag, one that cannot be read, or one damaged part-way is a one-line fatal
error (exit 1).
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from typing import Any, NoReturn

from builtin_interfaces.msg import Time
from paddy_bridge.node import ConfigParameters, run
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMessage

from paddy.bag.playback import Playback, PlaybackTiming, PlayerConfig
from paddy.bag.reader import BagError, open_bag
from paddy.errors import ConfigError, PaddyError
from paddy_bag.interfaces import message_class, topic_list
from paddy_bag.qos import playback_qos

FINISH_CHECK_S = 0.1
"""How often (wall clock) the node checks whether the replay has ended."""
IDLE_WAIT_S = 0.1
"""Longest wait of the replay thread between two checks of a stop request."""


def _time_msg(ns: int) -> Time:
    sec, nanosec = divmod(ns, 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


class PlayerNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        """`kwargs`: rclpy `Node`'s (e.g. cli_args, use_global_arguments)."""
        super().__init__("player", **kwargs)
        self.exit_code = 0
        """1 once the bag turned out damaged part-way."""
        try:
            topics = topic_list(self, "topics to replay; empty: all of the bag's")
            config = ConfigParameters(self, PlayerConfig,
                                      default=PlayerConfig(topics=topics)).config
        except (PaddyError, TypeError, ValueError) as exc:  # topics the config refuses
            self._fail(exc)
        if not config.bag:
            self._fail(ConfigError("no bag to play: set the parameter bag (a rosbag2 folder)"))
        try:
            self._bag = open_bag(config.bag)
            self._bag.require(*config.topics)
        except BagError as exc:
            self._fail(exc)
        self._outputs = {}
        for name in config.topics or sorted(self._bag.topics):
            info = self._bag.topics[name]
            try:
                cls = message_class(info.type)
            except ImportError as exc:
                self.get_logger().warning(f"skipping {name}: {exc}")
                continue
            self._outputs[name] = self.create_publisher(cls, name, playback_qos(info.offered_qos))
        if not self._outputs:
            self._fail(BagError(f"bag {self._bag.path}: no topic to play here"))
        self._total = sum(self._bag.topics[t].count for t in self._outputs)
        last_ns = self._bag.end_ns - 1  # the bag's end_ns is the ns after its last message
        timing = PlaybackTiming(self._bag.start_ns, last_ns,
                                time.monotonic_ns() + round(config.start_delay_s * 1e9),
                                config.rate)
        try:
            self._playback = Playback(self._bag.raw(tuple(self._outputs)), timing)
        except BagError as exc:
            self._fail(exc)
        self._stop = threading.Event()
        self._played = threading.Event()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._clock_out = None
        if config.clock:
            self._clock_out = self.create_publisher(ClockMessage, "/clock", 10)
            self.create_timer(1.0 / config.clock_hz, self._publish_clock, clock=steady)
        self.create_timer(config.progress_period_s, self._progress, clock=steady)
        self.create_timer(FINISH_CHECK_S, self._end_when_played, clock=steady)
        self._thread = threading.Thread(target=self._play, name="player", daemon=True)
        self._thread.start()
        duration_s = (timing.bag_end_ns - timing.bag_start_ns) * 1e-9
        self.get_logger().info(
            f"playing {self._bag.path}: {self._total} messages on {len(self._outputs)} "
            f"topics, {duration_s:.1f} s of bag time at rate {config.rate:g}"
            + (f", /clock at {config.clock_hz:g} Hz" if config.clock else "")
        )

    def _fail(self, exc: Exception) -> NoReturn:
        self.get_logger().fatal(str(exc))
        raise SystemExit(1) from None

    def _play(self) -> None:
        """The replay thread: publish each message when it falls due, until all are played
        or a stop is requested."""
        try:
            while not self._stop.is_set() and not self._playback.finished:
                wait_ns = self._playback.next_due_ns - time.monotonic_ns()
                if wait_ns > 0:
                    self._stop.wait(min(wait_ns * 1e-9, IDLE_WAIT_S))
                    continue
                for topic, _, data in self._playback.due(time.monotonic_ns()):
                    self._outputs[topic].publish(data)
        except BagError as exc:
            self.get_logger().fatal(str(exc))
            self.exit_code = 1
        self._played.set()

    def _publish_clock(self) -> None:
        now = self._playback.timing.bag_ns(time.monotonic_ns())
        self._clock_out.publish(ClockMessage(clock=_time_msg(now)))

    def _progress(self) -> None:
        timing = self._playback.timing
        done = self._playback.played
        self.get_logger().info(
            f"played {done}/{self._total} messages ({100.0 * done / max(self._total, 1):.0f} %), "
            f"bag time {(timing.bag_ns(time.monotonic_ns()) - timing.bag_start_ns) * 1e-9:.1f}/"
            f"{(timing.bag_end_ns - timing.bag_start_ns) * 1e-9:.1f} s"
        )

    def _end_when_played(self) -> None:
        """Once the thread has played everything: the last /clock (the bag's end), the last
        progress line, and the end of the process: a SIGINT to itself, the stop request of
        `paddy_bridge.node.run_nodes`, which then destroys the node and exits."""
        if not self._played.is_set():
            return
        if self._clock_out is not None and self.exit_code == 0:
            self._clock_out.publish(ClockMessage(clock=_time_msg(self._playback.timing.bag_end_ns)))
        self._progress()
        if self.exit_code == 0:
            self.get_logger().info("bag played")
        self._played.clear()
        signal.raise_signal(signal.SIGINT)

    def destroy_node(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        self._bag.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """The `player` executable: exit 0 once the bag is played, 1 when it cannot be."""
    players: list[PlayerNode] = []

    def player() -> PlayerNode:
        players.append(PlayerNode())
        return players[-1]

    return run(player, args) or max((p.exit_code for p in players), default=0)


if __name__ == "__main__":
    sys.exit(main())
