"""cmd_watchdog: passes `cmd` on to `cmd_safe` while fresh, the safe state once stale.

Subscribes `cmd` (paddy_msgs/VehicleCommand); publishes each command on `cmd_safe` as it
comes, serialized as it came off the wire (passed on without a conversion), repeats it (or,
stale, the safe state) at `rate_hz` when none came within the last period (one that came a
whole period ago, as the tracker's answers do in lockstep with /clock, counts as within
it), and a `/diagnostics` status at 1 Hz and on every change (OK
fresh, ERROR stale, with the age), with the machine it was given (parameter machine_file,
`paddy_bridge.node.NodeMachine`).
The safe state is speed 0, NEUTRAL, steering held at the last commanded angle (NaN,
"hold", before any command), hitch and wings unchanged, `safe_stop` set.
"""

from __future__ import annotations

import math
import sys
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from paddy_bridge.node import ConfigParameters, NodeMachine, NodeMain
from paddy_msgs.msg import VehicleCommand
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from std_msgs.msg import Header

from paddy.devices.watchdog import CommandWatchdog, WatchdogConfig

PERIOD_TOLERANCE_S = 1e-6
"""A command this much older than one period still counts as passed on within it (the
clock's nanoseconds read as float seconds)."""


def safe_command(last: VehicleCommand | None) -> VehicleCommand:
    """The safe state derived from the last command (or from nothing)."""
    safe = VehicleCommand()
    safe.steering_angle = last.steering_angle if last is not None else math.nan
    safe.speed = 0.0
    safe.throttle = 0.0
    safe.direction = VehicleCommand.NEUTRAL
    safe.hitch_down = last.hitch_down if last is not None else False
    safe.wings_unfolded = last.wings_unfolded if last is not None else False
    safe.safe_stop = True
    return safe


class CommandWatchdogNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        """`kwargs`: rclpy `Node`'s (e.g. cli_args, use_global_arguments)."""
        super().__init__("cmd_watchdog", **kwargs)
        self._machine = NodeMachine(self)
        self._params = ConfigParameters(self, WatchdogConfig)
        self._watchdog: CommandWatchdog[bytes] = CommandWatchdog(self._params.config)
        """Fed the commands serialized, as they come."""
        self._params.on_change(self._reconfigure)
        self._out = self.create_publisher(VehicleCommand, "cmd_safe", 10)
        self._diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(VehicleCommand, "cmd", self._on_command, 10, raw=True)
        self._timer = self.create_timer(1.0 / self._params.config.rate_hz, self._tick)
        self.create_timer(1.0, self._publish_diagnostics)
        self._was_stale = True
        self.get_logger().info(
            f"watching 'cmd', timeout {self._params.config.timeout_s} s, "
            f"sending 'cmd_safe' at {self._params.config.rate_hz} Hz"
        )

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _reconfigure(self, config: WatchdogConfig) -> None:
        self._watchdog.config = config
        self._timer.timer_period_ns = int(1e9 / config.rate_hz)

    def _on_command(self, data: bytes) -> None:
        """Pass a new command (serialized) on at once, unconverted (no added latency); the
        timer repeats or replaces it."""
        self._watchdog.feed(data, self._now_s())
        self._out.publish(data)
        self._note(stale=False)

    def _tick(self) -> None:
        now = self._now_s()
        stale = self._watchdog.is_stale(now)
        last = self._watchdog.last
        if not stale and self._watchdog.fed_within_period(now):
            return  # passed on within this period already: the actuators are fed
        if stale or last is None:
            command = safe_command(
                None if last is None else deserialize_message(last, VehicleCommand))
            command.header.stamp = self.get_clock().now().to_msg()
        else:
            command = last
        self._out.publish(command)
        self._note(stale)

    def _note(self, stale: bool) -> None:
        """Log and publish diagnostics when the commands go stale or fresh again."""
        if stale != self._was_stale:
            # one call site per severity: rclpy refuses a call site whose severity changes
            if stale:
                self.get_logger().warning("commands stale: safe state")
            else:
                self.get_logger().info("commands fresh: passing through")
            self._was_stale = stale
            self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        now = self._now_s()
        stale, age_s = self._watchdog.is_stale(now), self._watchdog.age_s(now)
        status = DiagnosticStatus(
            name=f"{self.get_name()}: vehicle command",
            hardware_id="tractor",
            level=DiagnosticStatus.ERROR if stale else DiagnosticStatus.OK,
            message=f"stale ({age_s:.2f} s): safe state" if stale else "fresh",
            values=[KeyValue(key="age_s", value=f"{age_s:.3f}")],
        )
        header = Header(stamp=self.get_clock().now().to_msg())
        self._diagnostics.publish(DiagnosticArray(header=header, status=[status]))


main = NodeMain(CommandWatchdogNode)
"""The `cmd_watchdog` executable."""


if __name__ == "__main__":
    sys.exit(main())
