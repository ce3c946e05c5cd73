"""throttle: the hand-throttle servo (Dynamixel MX-106R on RS-485) as a ROS node.

Subscribes `cmd_safe` (paddy_msgs/VehicleCommand: `throttle` 0..1; `safe_stop` -> idle) and
writes the servo's goal on each command and at least at `watchdog.rate_hz`
(`paddy_drivers.device.DriverSafety`): the command's throttle while fresh, idle (the
safe state) before the first, once one is older than `watchdog.timeout_s` (latched until
`~/enable`, std_srvs/Trigger) and after a servo fault. Publishes the servo on `joint_states`
(sensor_msgs/JointState, joint `throttle_servo`: position rad on the servo's 0..2 pi scale,
velocity rad/s, effort N m estimated from the load) and a `/diagnostics` status at 1 Hz
and on each change (throttle, position, load, temperature, voltage, faults, exchange
counters, connection). Parameters: `bus.port`, `bus.baud_bps`, `bus.servo_id`,
`bus.protocol` (1 or 2), `bus.reply_timeout_ms`, `retry_s`, `lost_after`, `bus_watchdog_ms`
(`paddy.devices.throttle.ThrottleConfig`), `watchdog.*`, `machine_file` (the throttle travel).
The servo is reopened by itself after the adapter vanishes; each exchange waits at most
`bus.reply_timeout_ms`, so a missing servo never holds the executor long.
"""

from __future__ import annotations

import math
import sys
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from paddy_bridge.node import ConfigParameters, NodeMachine, NodeMain, StatusPublisher
from paddy_msgs.msg import VehicleCommand
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from paddy.devices.throttle import ThrottleConfig, ThrottleDriver, ThrottleReading
from paddy_drivers.device import DriverSafety, device_status

JOINT = "throttle_servo"


class ThrottleNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        """`kwargs`: rclpy `Node`'s (e.g. cli_args, use_global_arguments)."""
        super().__init__("throttle", **kwargs)
        self._throttle = NodeMachine(self).machine.throttle
        self._params = ConfigParameters(self, ThrottleConfig)
        self._driver = ThrottleDriver(self._params.config, self._throttle)
        self._params.on_change(self._reconfigure)
        self._bad_commands = 0
        self._faults: list[str] = []
        self._was_connected = False
        self._down_reason = ""
        self._joint = self.create_publisher(JointState, "joint_states", qos_profile_sensor_data)
        self._safety: DriverSafety[VehicleCommand] = DriverSafety(self, self._act)
        self._status = StatusPublisher(self, self._diagnostics)
        self._safety.on_change = self._status.publish
        self.create_subscription(VehicleCommand, "cmd_safe", self._on_command, 10)
        bus = self._params.config.bus
        self.get_logger().info(
            f"throttle servo {bus.servo_id} on {bus.port} at {bus.baud_bps} bps, Protocol "
            f"{bus.protocol}; idle {math.degrees(self._throttle.idle_rad):g} deg, full "
            f"{math.degrees(self._throttle.full_rad):g} deg")

    def _reconfigure(self, config: ThrottleConfig) -> None:
        """New bus settings: close the servo and open it again with them."""
        self._driver.close()
        self._driver = ThrottleDriver(config, self._throttle)

    def _on_command(self, msg: VehicleCommand) -> None:
        if not math.isfinite(msg.throttle):
            self._bad_commands += 1  # not fed: the watchdog sees no fresh command
            return
        self._safety.feed(msg)

    def _act(self, command: VehicleCommand | None) -> None:
        """One cycle, for each command or at the watchdog's rate without one: the goal (None
        or safe_stop: idle) written, the servo read back."""
        throttle = None if command is None or command.safe_stop else command.throttle
        reading = self._driver.step(throttle)
        faults = self._faults_of(self._driver.reading)  # the last good one: no flapping
        connected = self._driver.link.connected
        if faults:
            self._safety.fault("; ".join(faults))  # latches; kept latched while they last
        if not connected and self._driver.link.reason != self._down_reason:
            self._down_reason = self._driver.link.reason
            self.get_logger().warning(f"servo down: {self._down_reason}")
        if connected and not self._was_connected:
            self._down_reason = ""
            self.get_logger().info(f"servo connected (connection {self._driver.link.connects})")
        if faults != self._faults or connected != self._was_connected:
            self._faults, self._was_connected = faults, connected
            self._status.publish()
        if reading is not None:
            self._publish_joint(reading)

    @staticmethod
    def _faults_of(reading: ThrottleReading | None) -> list[str]:
        if reading is None:
            return []
        faults = []
        if reading.servo.hardware_errors:
            faults.append(f"servo fault: {reading.servo.errors}")
        if reading.servo.watchdog_fired:
            faults.append("servo bus watchdog fired")
        if not reading.servo.torque_on:
            faults.append("servo torque off")
        return faults

    def _publish_joint(self, reading: ThrottleReading) -> None:
        msg = JointState(name=[JOINT], position=[reading.servo.position_rad],
                         velocity=[reading.servo.velocity_rad_s], effort=[reading.effort_nm])
        msg.header.stamp = self.get_clock().now().to_msg()
        self._joint.publish(msg)

    def _diagnostics(self) -> DiagnosticStatus:
        driver, bus = self._driver, self._driver.config.bus
        values: dict[str, object] = {
            "port": bus.port, "servo_id": bus.servo_id, "protocol": bus.protocol,
            **vars(driver.counts), "failed_cycles": driver.failed_cycles,
            "bad_commands": self._bad_commands, "last_error": driver.error,
        }
        reading = driver.reading
        if reading is not None:
            servo = reading.servo
            values.update({
                "throttle": f"{reading.throttle:.3f}",
                "position_deg": f"{math.degrees(servo.position_rad):.1f}",
                "goal_deg": f"{math.degrees(servo.goal_rad):.1f}",
                "load_pct": f"{servo.load * 100.0:.1f}",
                "temperature_c": f"{servo.temperature_c:.0f}",
                "voltage_v": f"{servo.voltage_v:.1f}",
                "moving": str(servo.moving).lower(), "torque_on": str(servo.torque_on).lower(),
                "errors": servo.errors,
            })
        return device_status(self, "throttle servo", f"mx106-id{bus.servo_id}", driver.link,
                             safety=self._safety, faults=self._faults,
                             values=values)

    def destroy_node(self) -> None:
        """Leave the throttle at idle, then let the port go."""
        self._driver.step(None)
        self._driver.close()
        super().destroy_node()


main = NodeMain(ThrottleNode)
"""The `throttle` executable."""


if __name__ == "__main__":
    sys.exit(main())
