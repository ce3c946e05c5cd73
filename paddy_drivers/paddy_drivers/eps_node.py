"""eps: the electric power steering on CAN (`paddy.devices.eps`), commanded angle in, measured
angle and faults out.

Subscribes `cmd_safe` (paddy_msgs/VehicleCommand: `steering_angle` rad, positive left per REP
103, NaN holds; `safe_stop`) and sends EPS_CMD at `watchdog.rate_hz` and on each command
(`paddy_drivers.device.DriverSafety`: no fresh command within `watchdog.timeout_s` latches the
safe state, `eps.safe_state` hold or release, until `~/enable`). A board that goes silent
(status older than `eps.status_timeout_periods` periods), reports a fault, or whose sensor
reads out of range latches the safe state too.
Publishes `joint_states` (sensor_msgs/JointState, joint `front_wheel_steer`, position rad,
positive left, read from the wheel-angle sensor voltage with the machine's calibration) for
each good EPS_STATUS, nothing while it cannot be trusted; `~/faults`
(diagnostic_msgs/DiagnosticStatus, transient local) on each change of the faults; and its
`/diagnostics` status at 1 Hz and on change. The bus (`can.*`) reopens by itself after it
fails (bus-off, interface gone: `paddy.devices.link.DeviceLink`), every `can.retry_s`.
"""

from __future__ import annotations

import sys
import threading
from typing import Any

import can
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from paddy_bridge.node import LATCHED, ConfigParameters, NodeMachine, NodeMain, StatusPublisher
from paddy_msgs.msg import VehicleCommand
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from paddy.devices.can_bus import CanBusConfig, is_bus_off, open_bus
from paddy.devices.eps.protocol import fault_names
from paddy.devices.eps.steering import EpsConfig, EpsSteering, SteeringRequest
from paddy.devices.link import DeviceLink
from paddy.errors import ConfigError
from paddy_drivers.device import DriverSafety, device_status

JOINT = "front_wheel_steer"
RECEIVE_TIMEOUT_S = 0.05
"""The reader thread's longest wait for a frame (and for its stop)."""
SEND_TIMEOUT_S = 0.01


class EpsNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        """`kwargs`: rclpy `Node`'s (e.g. cli_args, use_global_arguments)."""
        super().__init__("eps", **kwargs)
        self._machine = NodeMachine(self).machine
        self._bus_config: CanBusConfig = ConfigParameters(self, CanBusConfig, prefix="can.").config
        self._eps_params = ConfigParameters(self, EpsConfig, prefix="eps.")
        try:
            self._steering = EpsSteering(self._eps_params.config, self._machine)
        except ConfigError as exc:
            self.get_logger().fatal(str(exc))
            raise SystemExit(1) from None
        self._eps_params.on_change(self._reconfigure)
        self._lock = threading.Lock()
        """Guards the steering, the link and the counters below (reader thread, callbacks)."""
        self._link: DeviceLink[can.BusABC] = DeviceLink(
            self._open, lambda bus: bus.shutdown(), retry_s=self._bus_config.retry_s,
            errors=(can.CanError, OSError, ValueError),
        )
        self._error_frames = 0
        self._down_reason = ""
        """The reason last logged for the bus being down."""
        self._faults: list[str] = []
        self._angles = self.create_publisher(JointState, "joint_states", qos_profile_sensor_data)
        self._fault_topic = self.create_publisher(DiagnosticStatus, "~/faults", LATCHED)
        self._safety: DriverSafety[SteeringRequest] = DriverSafety(self, self._act)
        self._diagnostics = StatusPublisher(self, self._status)
        self._safety.on_change = self._diagnostics.publish
        self.create_subscription(VehicleCommand, "cmd_safe", self._on_command, 10)
        self._stop = threading.Event()
        self._reader = threading.Thread(target=self._read, name="eps-can", daemon=True)
        self._reader.start()
        self.get_logger().info(
            f"EPS on {self._bus_config.interface}:{self._bus_config.channel}, EPS_CMD "
            f"{self._steering.protocol.command.frame_id:#x}, EPS_STATUS "
            f"{self._steering.protocol.status.frame_id:#x} ({self._steering.protocol.dbc_file}), "
            f"safe state {self._steering.config.safe_state.value}"
        )

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _reconfigure(self, config: EpsConfig) -> None:
        with self._lock:
            self._steering.config = config

    def _open(self) -> can.BusABC:
        bus = open_bus(self._bus_config, bitrate_bps=self._machine.eps.can_bitrate_bps,
                       can_filters=self._steering.protocol.status.can_filters)
        self._steering.resync()
        self._down_reason = ""
        self.get_logger().info(f"CAN {self._bus_config.channel} open")
        return bus

    def _current(self, bus: can.BusABC) -> bool:
        """Whether `bus` is the link's open bus (called with the lock held)."""
        return self._link.connected and self._link.port() is bus

    def _lost(self, exc: BaseException | str) -> None:
        """The bus failed (called with the lock held)."""
        reason = exc if isinstance(exc, str) else " ".join(f"{type(exc).__name__}: {exc}".split())
        self.get_logger().error(f"CAN {self._bus_config.channel} lost: {reason}")
        self._link.lost(reason)
        self._down_reason = reason

    # -- commands in, EPS_CMD out --------------------------------------------------------------

    def _on_command(self, msg: VehicleCommand) -> None:
        self._safety.feed(SteeringRequest(angle_rad=msg.steering_angle, safe_stop=msg.safe_stop))

    def _act(self, request: SteeringRequest | None) -> None:
        """Send this period's EPS_CMD; a fault of a board that has reported latches the safe
        state first (before its first status the safe state holds unlatched)."""
        now = self._now_s()
        with self._lock:
            faults = self._steering.device_faults(now)
            reported = self._steering.status is not None
        if faults and reported and request is not None:
            self._safety.fault("; ".join(faults))  # acts again, with the safe state
            return
        with self._lock:
            frame = self._steering.command_frame(request, now)
            bus = self._link.port()
            if bus is not None:
                try:
                    bus.send(frame, timeout=SEND_TIMEOUT_S)
                except (can.CanError, OSError) as exc:
                    self._lost(exc)
        self._note_faults(faults)

    def _note_faults(self, faults: list[str]) -> None:
        if faults == self._faults:
            return
        self._faults = faults
        if faults:
            self.get_logger().error(f"EPS fault: {'; '.join(faults)}")
        else:
            self.get_logger().info("EPS faults cleared")
        self._fault_topic.publish(DiagnosticStatus(
            name=f"{self.get_name()}: EPS faults", hardware_id=self._hardware_id,
            level=DiagnosticStatus.ERROR if faults else DiagnosticStatus.OK,
            message="; ".join(faults) or "none",
            values=[KeyValue(key=f"fault_{i}", value=f) for i, f in enumerate(faults)],
        ))
        self._diagnostics.publish()

    # -- EPS_STATUS in, wheel angle out ----------------------------------------------------------

    def _read(self) -> None:
        """The reader thread: take the board's frames as they come, reopen a failed bus."""
        while not self._stop.is_set():
            with self._lock:
                bus = self._link.port()
                reason = self._link.reason
            if bus is None:
                if reason != self._down_reason:
                    self._down_reason = reason
                    self.get_logger().error(f"CAN {self._bus_config.channel} down: {reason}")
                self._stop.wait(RECEIVE_TIMEOUT_S)
                continue
            try:
                frame = bus.recv(RECEIVE_TIMEOUT_S)
            except (can.CanError, OSError, ValueError) as exc:
                with self._lock:
                    if self._current(bus):
                        self._lost(exc)
                continue
            if frame is not None:
                self._take(frame, bus)

    def _take(self, frame: can.Message, bus: can.BusABC) -> None:
        now = self._now_s()
        with self._lock:
            if frame.is_error_frame:
                self._error_frames += 1
                if is_bus_off(frame) and self._current(bus):
                    self._lost("bus-off")
                return
            status = self._steering.receive(frame, now)
            angle = self._steering.wheel_angle_rad(now) if status is not None else None
        if angle is not None:
            msg = JointState(name=[JOINT], position=[angle])
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = "base_link"
            self._angles.publish(msg)

    # -- diagnostics ------------------------------------------------------------------------

    @property
    def _hardware_id(self) -> str:
        return f"EPS on {self._bus_config.interface}:{self._bus_config.channel}"

    def _status(self) -> DiagnosticStatus:
        now = self._now_s()
        with self._lock:
            steering = self._steering
            status = steering.status
            angle = steering.wheel_angle_rad(now)
            values: dict[str, object] = {
                "safe_state_mode": steering.config.safe_state.value,
                "board_state": status.state.name.lower() if status else "unknown",
                "board_faults": ", ".join(fault_names(status.faults)) if status else "",
                "wheel_angle_rad": f"{angle:.4f}" if angle is not None else "unknown",
                "target_angle_rad": (f"{steering.target_rad:.4f}"
                                     if steering.target_rad is not None else "none"),
                "sensor_volts": f"{status.sensor_volts:.3f}" if status else "unknown",
                "motor_current_a": f"{status.motor_current_a:.2f}" if status else "unknown",
                "status_age_s": f"{min(steering.status_age_s(now), 1e6):.3f}",
                "ignored_frames": steering.ignored, "error_frames": self._error_frames,
            }
            values.update({f"rejected_{reason}": n for reason, n in steering.rejected.items()})
            faults = steering.device_faults(now)
        return device_status(self, "EPS steering", self._hardware_id, self._link,
                             safety=self._safety, faults=faults, values=values)

    def destroy_node(self) -> None:
        self._stop.set()
        if self._reader.is_alive():
            self._reader.join(timeout=1.0)
        with self._lock:
            self._link.close()
        super().destroy_node()


main = NodeMain(EpsNode)
"""The `eps` executable."""


if __name__ == "__main__":
    sys.exit(main())
