"""What every actuator driver node shares: its own command watchdog and its diagnostics.

`DriverSafety` puts a driver between `cmd_safe` and its device (DEVICES.md sec. 5.2): the
commands it is fed are acted on while fresh; none within `watchdog.timeout_s` (or a device
fault the driver reports) latches the safe state until `~/enable` (std_srvs/Trigger) is
called with commands fresh again. The driver's `act` is called with the command to carry
out, or None for the safe state: at once for each command fed, and from a timer whenever a
whole period of `watchdog.rate_hz` went by without, so the device is written at least at
that rate either way (commands arriving at the rate, as the tracker's do in lockstep with
/clock, are not written twice). Times are on the node's clock (ROS time; sim time under
use_sim_time). `device_status` builds the one `/diagnostics` status a driver publishes with
`paddy_bridge.node.StatusPublisher`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Generic, TypeVar

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from paddy_bridge.node import ConfigParameters
from rclpy.node import Node
from std_srvs.srv import Trigger

from paddy.devices.link import DeviceLink
from paddy.devices.watchdog import CommandLatch, WatchdogConfig

Command = TypeVar("Command")


class DriverSafety(Generic[Command]):
    """The latched command watchdog of one driver node (`paddy.devices.watchdog.CommandLatch`)
    with parameters `watchdog.*`, the `~/enable` service and the `act` timer."""

    def __init__(self, node: Node, act: Callable[[Command | None], None]) -> None:
        self._node, self._act = node, act
        self._params = ConfigParameters(node, WatchdogConfig, prefix="watchdog.")
        self.latch: CommandLatch[Command] = CommandLatch(self._params.config)
        self._params.on_change(self._reconfigure)
        self._timer = node.create_timer(1.0 / self._params.config.rate_hz, self._on_timer)
        node.create_service(Trigger, "~/enable", self._on_enable)
        self._was_safe = True
        self.on_change: Callable[[], None] = lambda: None
        """Called when the safe state begins or ends (e.g. to publish diagnostics)."""

    def _now_s(self) -> float:
        return self._node.get_clock().now().nanoseconds * 1e-9

    def feed(self, command: Command) -> Command | None:
        """A command arrived: note it, and act on it at once (no added latency); returns
        what was acted on (None: the safe state holds)."""
        self.latch.feed(command, self._now_s())
        return self._tick()

    def fault(self, reason: str) -> None:
        """The device reported a fault: latch the safe state for `reason`."""
        if not self.latch.latched:
            self.latch.latch(reason)
            self._tick()

    def _on_timer(self) -> None:
        if not self.latch.fed_within_period(self._now_s()):
            self._tick()

    def _tick(self) -> Command | None:
        command = self.latch.active(self._now_s())
        self._act(command)
        safe = command is None
        if safe != self._was_safe:
            self._was_safe = safe
            if safe:
                self._node.get_logger().warning(f"safe state: {self.latch.reason}")
            else:
                self._node.get_logger().info("acting on commands")
            self.on_change()
        return command

    def _on_enable(self, request: Trigger.Request, response: Trigger.Response):
        response.success, response.message = self.latch.enable(self._now_s())
        self._node.get_logger().info(f"enable: {response.message}")
        if response.success:
            self._tick()
        return response

    def _reconfigure(self, config: WatchdogConfig) -> None:
        self.latch.config = config
        self._timer.timer_period_ns = int(1e9 / config.rate_hz)

    def values(self) -> dict[str, str]:
        """The watchdog's part of the driver's diagnostics."""
        now = self._now_s()
        return {
            "safe_state": str(self._was_safe).lower(),
            "latched": str(self.latch.latched).lower(),
            "safe_reason": self.latch.reason,
            "command_age_s": f"{self.latch.age_s(now):.3f}",
        }


def device_status(
    node: Node, device: str, hardware_id: str, link: DeviceLink, *,
    safety: DriverSafety | None = None, faults: list[str] | None = None,
    values: Mapping[str, object] | None = None,
) -> DiagnosticStatus:
    """The driver's `/diagnostics` status: ERROR while the device is down or reports
    `faults`, WARN while the safe state holds, OK otherwise; with the connection's counters,
    the watchdog's state and the driver's own `values`."""
    faults = faults or []
    items: dict[str, object] = {
        "connected": str(link.connected).lower(), "connects": link.connects,
        "losses": link.losses, "down_s": f"{link.down_s():.1f}",
    }
    if safety is not None:
        items.update(safety.values())
    items.update(values or {})
    if not link.connected:
        level, message = DiagnosticStatus.ERROR, f"device down: {link.reason}"
    elif faults:
        level, message = DiagnosticStatus.ERROR, "; ".join(faults)
    elif safety is not None and safety.latch.reason:
        level, message = DiagnosticStatus.WARN, f"safe state: {safety.latch.reason}"
    else:
        level, message = DiagnosticStatus.OK, "ok"
    return DiagnosticStatus(
        name=f"{node.get_name()}: {device}", hardware_id=hardware_id, level=level,
        message=message, values=[KeyValue(key=k, value=str(v)) for k, v in items.items()],
    )
