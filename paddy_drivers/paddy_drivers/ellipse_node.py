"""ellipse: the SBG Ellipse-D GNSS/INS on a serial port (sbgECom), published as the
simulator publishes it, so the tracker cannot tell them apart.

Subscribes
  route            paddy_msgs/Route (transient local): its georeference (origin_easting,
                   origin_northing, crs) is the `map` frame; the parameters `crs`,
                   `origin_easting`, `origin_northing` give it until a route does
Publishes
  ins/odometry     nav_msgs/Odometry     (sensor QoS) rear-axle centre in `map`, child
                   `base_link`, orientation of base_link in ENU, twist in base_link; only
                   while the map frame is known and the EKF solution valid
  ins/nav_sat_fix  sensor_msgs/NavSatFix (sensor QoS) the INS solution (ellipsoid height):
                   STATUS_GBAS_FIX while GPS1_POS says RTK fixed, STATUS_FIX for another
                   GNSS solution, STATUS_NO_FIX without one or with the EKF solution invalid
  ins/imu          sensor_msgs/Imu       (sensor QoS) base_link: orientation in ENU (REP 103/
                   145), angular velocity and specific force (+g on z at rest)
  ins/status       diagnostic_msgs/DiagnosticStatus (transient local, on change) the
                   solution: EKF mode, validity, RTK state, GNSS type
  /diagnostics     diagnostic_msgs/DiagnosticArray (1 Hz): connection, frames accepted and
                   rejected by reason, RTK state, map frame, data age
Parameters
  `EllipseNodeConfig`'s, and machine_file (read only; `machine.ins.lever_arm_m` places the
  rear axle)

A reader thread owns the port (`paddy.devices.link.DeviceLink`: reopened every `retry_s`
after it vanishes), decodes (`paddy.devices.sbgecom`) and publishes; the executor only
serves the route, parameters and diagnostics. Nothing is published from a rejected frame,
and a stamp is, with `time_reference` ros, the node's clock when the frame's last byte was
read, or, with ins_utc, the UTC of the measurement epoch (the device clock mapped through the
Ellipse's UTC_TIME: right when the ROS clock is UTC, chrony-synced to the GNSS, or is the
simulated clock the emulated Ellipse keeps); nothing goes out before the first valid UTC.
"""

from __future__ import annotations

import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import serial
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Quaternion, Vector3
from nav_msgs.msg import Odometry
from paddy_bridge.node import LATCHED, ConfigParameters, NodeMachine, NodeMain, StatusPublisher
from paddy_msgs.msg import Route as RouteMsg
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus
from std_msgs.msg import Header

from paddy.devices.link import DeviceLink
from paddy.devices.sbgecom.commands import Ack, OutputConf, OutputPort, OutputRate
from paddy.devices.sbgecom.logs import LOG_ECOM_0, LogId
from paddy.devices.sbgecom.navigation import (
    ImuSample,
    NavigationSolution,
    Navigator,
    RtkState,
)
from paddy.devices.sbgecom.stream import REJECTION_KEYS, SbgStream
from paddy.errors import ConfigError, FieldError, require_numbers
from paddy.geo import Georeference
from paddy_drivers.device import device_status

BAUD_RATES = (4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)
"""The Ellipse's serial rates (DEVICES.md sec. 2.1)."""
READ_WAIT_S = 0.02
"""Longest a read waits for the first byte (the reader's reaction time to a stop)."""
TIME_REFERENCES = ("ros", "ins_utc")
"""How the messages are stamped (`EllipseNodeConfig.time_reference`)."""
SILENT_FAULT_S = 1.0
"""Connected but no byte for this long: reported as a fault (a dropout)."""


@dataclass(frozen=True, kw_only=True)
class EllipseNodeConfig:
    """The Ellipse's port and what the driver asks of it."""

    port: str = "/dev/ttyUSB0"
    """Serial device (a pseudo-terminal or symlink in tests)."""
    baud: int = field(default=115200, metadata={"range": (4800, 921600)})
    """Bit rate, 8N1 (the Ellipse's PORT A default 115200)."""
    retry_s: float = field(default=1.0, metadata={"range": (0.05, 30.0)})
    """Seconds between two attempts to reopen a vanished port."""
    frame_timeout_s: float = field(default=0.45, metadata={"range": (0.01, 5.0)})
    """No byte for this long inside a frame: it is dropped as truncated (the sbgECom
    library's 450 ms)."""
    stale_s: float = field(default=0.5, metadata={"range": (0.05, 5.0)})
    """An attitude, IMU sample or GNSS fix older than this (device clock) is not used."""
    configure_outputs: bool = True
    """On each connect, send OUTPUT_CONF for the logs this driver reads (volatile: not
    saved on the device)."""
    output_port: str = "A"
    """The Ellipse port this serial line is wired to (A-E)."""
    nav_rate_hz: float = field(default=20.0, metadata={"range": (1.0, 200.0)})
    """EKF_NAV, EKF_QUAT, EKF_EULER rate asked for; 200 Hz divided by a whole number."""
    imu_rate_hz: float = field(default=20.0, metadata={"range": (1.0, 200.0)})
    """IMU_SHORT rate asked for; 200 Hz divided by a whole number."""
    crs: str = ""
    """Projected CRS of the map frame until a route gives one ('' = unknown: no odometry)."""
    origin_easting: float = field(default=0.0, metadata={"range": (-1e8, 1e8)})
    """Map origin in `crs`, m (with `crs`)."""
    origin_northing: float = field(default=0.0, metadata={"range": (-1e8, 1e8)})
    """Map origin in `crs`, m (with `crs`)."""
    time_reference: str = "ros"
    """Stamps: 'ros' (the node's clock at reception) or 'ins_utc' (the epoch's UTC from
    the Ellipse's UTC_TIME)."""
    map_frame: str = "map"
    """Frame of ins/odometry."""
    fix_frame: str = "gnss"
    """Frame of ins/nav_sat_fix."""

    def __post_init__(self) -> None:
        require_numbers(self, "", positive=("retry_s", "frame_timeout_s", "stale_s"))
        if self.baud not in BAUD_RATES:
            raise ConfigError(f"baud {self.baud} is not one of the Ellipse's {BAUD_RATES}")
        if self.time_reference not in TIME_REFERENCES:
            raise ConfigError(f"time_reference {self.time_reference!r} is not one of "
                              f"{', '.join(TIME_REFERENCES)}")
        if self.output_port not in OutputPort.__members__:
            raise ConfigError(f"output_port {self.output_port!r} is not one of A-E")
        for name in ("nav_rate_hz", "imu_rate_hz"):
            output_rate(getattr(self, name), name)
        if self.crs:
            try:
                Georeference(self.origin_easting, self.origin_northing, self.crs)
            except FieldError as exc:
                raise ConfigError(f"crs: {exc}") from None

    def outputs(self) -> list[OutputConf]:
        """The OUTPUT_CONF commands asking for the logs this driver reads."""
        port = OutputPort[self.output_port]
        nav, imu = output_rate(self.nav_rate_hz), output_rate(self.imu_rate_hz)
        rates = {LogId.EKF_NAV: nav, LogId.EKF_QUAT: nav, LogId.EKF_EULER: nav,
                 LogId.IMU_SHORT: imu, LogId.GPS1_POS: OutputRate.NEW_DATA,
                 LogId.STATUS: OutputRate.HZ_1, LogId.UTC_TIME: OutputRate.HZ_1}
        return [OutputConf(port, LOG_ECOM_0, log, rate) for log, rate in rates.items()]


def output_rate(hz: float, name: str = "rate") -> OutputRate:
    """The OUTPUT_MODE code of `hz` (200 Hz divided by a code, sec. 2.5)."""
    divider = 200.0 / hz
    for rate in OutputRate:
        if rate.period_s is not None and abs(rate.value - divider) < 1e-9:
            return rate
    raise ConfigError(f"{name} {hz:g} Hz is not an Ellipse output rate (200 Hz / "
                      f"{', '.join(str(r.value) for r in OutputRate if r.period_s)})")


class EllipseNode(Node):
    """Reads the Ellipse on `port` from a thread and publishes what it decodes."""

    def __init__(self, **kwargs: Any) -> None:
        """`kwargs`: rclpy `Node`'s (e.g. cli_args, use_global_arguments)."""
        super().__init__("ellipse", **kwargs)
        self._machine = NodeMachine(self)
        self._config: EllipseNodeConfig = ConfigParameters(self, EllipseNodeConfig).config
        config = self._config
        georef = (Georeference(config.origin_easting, config.origin_northing, config.crs)
                  if config.crs else None)
        self._navigator = Navigator(self._machine.machine.ins.lever_arm_m, georef=georef,
                                    timeout_s=config.stale_s)
        self._stream = SbgStream()
        self._link: DeviceLink[serial.Serial] = DeviceLink(
            self._open, serial.Serial.close, retry_s=config.retry_s)
        self._acks = {"ok": 0, "refused": 0}
        self._last: NavigationSolution | None = None
        self._last_byte_s = time.monotonic()
        self._published = {"odometry": 0, "nav_sat_fix": 0, "imu": 0, "without_utc": 0}
        self._status_key: tuple | None = None

        self._odometry = self.create_publisher(Odometry, "ins/odometry", qos_profile_sensor_data)
        self._fix = self.create_publisher(NavSatFix, "ins/nav_sat_fix", qos_profile_sensor_data)
        self._imu = self.create_publisher(Imu, "ins/imu", qos_profile_sensor_data)
        self._solution_status = self.create_publisher(DiagnosticStatus, "ins/status", LATCHED)
        self.create_subscription(RouteMsg, "route", self._on_route, LATCHED)
        self._diagnostics = StatusPublisher(self, self._status)
        self._stop = threading.Event()
        self._reader = threading.Thread(target=self._read_loop, name="ellipse-reader",
                                        daemon=True)
        self._reader.start()
        self.get_logger().info(
            f"Ellipse-D on {config.port} at {config.baud} bit/s; map frame "
            f"{'from parameters' if georef else 'awaited from the route'}"
        )

    # --- the port --------------------------------------------------------------------------

    def _open(self) -> serial.Serial:
        port = serial.Serial(self._config.port, self._config.baud, timeout=READ_WAIT_S)
        if self._config.configure_outputs:
            port.write(b"".join(conf.frame().encode() for conf in self._config.outputs()))
        self.get_logger().info(f"connected to {self._config.port}")
        self._last_byte_s = time.monotonic()
        return port

    def _read_loop(self) -> None:
        link = self._link
        was_connected = False
        while not self._stop.is_set():
            port = link.port()
            if port is None:
                self._stop.wait(min(self._config.retry_s, 0.1))
                continue
            if not was_connected:
                was_connected = True
                self._diagnostics.publish()
            try:
                data = port.read(max(1, port.in_waiting))
            except (serial.SerialException, OSError) as exc:
                self._handle(self._stream.flush())
                reason = " ".join(str(exc).split()) or type(exc).__name__
                link.lost(reason)
                was_connected = False
                self.get_logger().warning(f"{self._config.port} lost: {reason}")
                self._diagnostics.publish()
                continue
            now = time.monotonic()
            if data:
                self._last_byte_s = now
                self._handle(self._stream.feed(data))
            elif (self._stream.frames.pending
                  and now - self._last_byte_s > self._config.frame_timeout_s):
                self._handle(self._stream.flush())
        self._link.close()

    def _handle(self, items: list) -> None:
        for item in items:
            if isinstance(item, Ack):
                self._acks["ok" if item.ok else "refused"] += 1
                continue
            out = self._navigator.update(item)
            if isinstance(out, NavigationSolution):
                self._publish_solution(out)
            elif isinstance(out, ImuSample):
                self._publish_imu(out)

    # --- inputs ----------------------------------------------------------------------------

    def _on_route(self, msg: RouteMsg) -> None:
        if not msg.crs:
            self.get_logger().warning("route without a CRS: the map frame stays as it was")
            return
        try:
            georef = Georeference(msg.origin_easting, msg.origin_northing, msg.crs)
        except FieldError as exc:
            self.get_logger().error(f"route georeference refused: {exc}")
            return
        self._navigator.set_georeference(georef)
        self.get_logger().info(f"map frame: {msg.crs} origin ({msg.origin_easting:.2f}, "
                               f"{msg.origin_northing:.2f})")
        self._diagnostics.publish()

    # --- outputs ---------------------------------------------------------------------------

    def _stamped(self, frame_id: str, time_us: int) -> Header | None:
        """The header of the epoch `time_us` (device clock); None while the INS's UTC is
        not known yet (time_reference ins_utc)."""
        if self._config.time_reference == "ros":
            return Header(stamp=self.get_clock().now().to_msg(), frame_id=frame_id)
        unix_s = self._navigator.unix_time_s(time_us)
        if unix_s is None:
            self._published["without_utc"] += 1
            return None
        sec, nanosec = divmod(round(unix_s * 1e9), 1_000_000_000)
        return Header(stamp=TimeMsg(sec=sec, nanosec=nanosec), frame_id=frame_id)

    def _publish_solution(self, solution: NavigationSolution) -> None:
        # the fix first: the tracker takes the RTK state of its pose from the latest fix
        self._last = solution
        header = self._stamped(self._config.fix_frame, solution.time_us)
        if header is None:
            return
        fix = NavSatFix(header=header, latitude=solution.latitude_deg,
                        longitude=solution.longitude_deg, altitude=solution.altitude_m,
                        position_covariance_type=NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN)
        fix.status.service = NavSatStatus.SERVICE_GPS
        fix.status.status = fix_status(solution)
        e, n, u = solution.position_std_enu_m
        fix.position_covariance = [e * e, 0.0, 0.0, 0.0, n * n, 0.0, 0.0, 0.0, u * u]
        self._fix.publish(fix)
        self._published["nav_sat_fix"] += 1
        if solution.valid and solution.pose is not None:
            self._odometry.publish(self._odometry_of(solution, header))
            self._published["odometry"] += 1
        self._publish_solution_status(solution)

    def _odometry_of(self, solution: NavigationSolution, header: Header) -> Odometry:
        msg = Odometry(header=Header(stamp=header.stamp, frame_id=self._config.map_frame),
                       child_frame_id="base_link")
        pose = msg.pose.pose
        pose.position.x, pose.position.y, pose.position.z = (
            solution.pose.x, solution.pose.y, solution.pose.z)
        pose.orientation = _quaternion(solution.attitude.quaternion)
        e, n, u = solution.position_std_enu_m
        roll, pitch, yaw = solution.attitude.std_rad
        msg.pose.covariance = _diagonal6(e, n, u, roll, pitch, yaw)
        msg.twist.twist.linear = Vector3(x=solution.velocity_body_mps[0],
                                         y=solution.velocity_body_mps[1],
                                         z=solution.velocity_body_mps[2])
        wx, wy, wz = solution.angular_velocity
        msg.twist.twist.angular = Vector3(x=wx, y=wy, z=wz)
        ve, vn, vu = solution.velocity_std_enu_mps
        horizontal = max(ve, vn)
        msg.twist.covariance = _diagonal6(horizontal, horizontal, vu, 0.0, 0.0, 0.0)
        return msg

    def _publish_imu(self, sample: ImuSample) -> None:
        header = self._stamped("base_link", sample.time_us)
        if header is None:
            return
        msg = Imu(header=header)
        wx, wy, wz = sample.angular_velocity
        ax, ay, az = sample.linear_acceleration
        msg.angular_velocity = Vector3(x=wx, y=wy, z=wz)
        msg.linear_acceleration = Vector3(x=ax, y=ay, z=az)
        if sample.attitude is None:
            msg.orientation_covariance[0] = -1.0  # REP 145: no orientation
        else:
            msg.orientation = _quaternion(sample.attitude.quaternion)
            r, p, y = sample.attitude.std_rad
            msg.orientation_covariance = [r * r, 0.0, 0.0, 0.0, p * p, 0.0, 0.0, 0.0, y * y]
        self._imu.publish(msg)
        self._published["imu"] += 1

    def _publish_solution_status(self, solution: NavigationSolution) -> None:
        key = (solution.mode, solution.valid, solution.rtk, solution.gnss_type,
               solution.pose is None)
        if key == self._status_key:
            return
        changed_rtk = self._status_key is not None and self._status_key[2] != solution.rtk
        self._status_key = key
        level = (DiagnosticStatus.OK if solution.valid and solution.rtk is RtkState.FIXED
                 else DiagnosticStatus.WARN if solution.valid else DiagnosticStatus.ERROR)
        message = (f"{solution.mode.name}{'' if solution.valid else ' (invalid)'}, RTK "
                   f"{solution.rtk.value}")
        gnss = solution.gnss_type.name if solution.gnss_type is not None else "none"
        self._solution_status.publish(DiagnosticStatus(
            name=f"{self.get_name()}: solution", hardware_id=self._config.port, level=level,
            message=message, values=[
                KeyValue(key="mode", value=solution.mode.name),
                KeyValue(key="valid", value=str(solution.valid).lower()),
                KeyValue(key="rtk", value=solution.rtk.value),
                KeyValue(key="gnss_type", value=gnss),
                KeyValue(key="map_frame", value="unknown" if solution.pose is None else "known"),
            ]))
        if changed_rtk:
            self.get_logger().warning(f"RTK {solution.rtk.value}")
        self._diagnostics.publish()

    def _status(self) -> DiagnosticStatus:
        counts = self._stream.counts()
        silent_s = time.monotonic() - self._last_byte_s
        faults = []
        if self._link.connected and silent_s > SILENT_FAULT_S:
            faults.append(f"no data for {silent_s:.1f} s")
        solution = self._last
        values: dict[str, object] = {k: counts[k] for k in
                                     ("bytes_in", "skipped_bytes", "frames_ok", "logs_ok")}
        values.update({f"rejected_{k}": counts[k] for k in REJECTION_KEYS})
        values.update(rejected=self._stream.rejected, acks_ok=self._acks["ok"],
                      acks_refused=self._acks["refused"],
                      without_attitude=self._navigator.without_attitude,
                      without_imu=self._navigator.without_imu,
                      rtk=solution.rtk.value if solution else "none",
                      solution_mode=solution.mode.name if solution else "none",
                      solution_valid=str(bool(solution and solution.valid)).lower(),
                      map_frame="known" if self._navigator.georef else "unknown",
                      data_age_s=f"{silent_s:.2f}",
                      **{f"published_{k}": v for k, v in self._published.items()})
        status = device_status(self, "Ellipse-D GNSS/INS", self._config.port, self._link,
                               faults=faults, values=values)
        if status.level == DiagnosticStatus.OK:
            warnings = []
            if self._navigator.georef is None:
                warnings.append("map frame unknown: no odometry until a route gives it")
            if solution is None:
                warnings.append("no navigation solution yet")
            elif not solution.valid:
                warnings.append(f"solution invalid ({solution.mode.name})")
            elif solution.rtk is not RtkState.FIXED:
                warnings.append(f"RTK {solution.rtk.value}")
            if warnings:
                status.level, status.message = DiagnosticStatus.WARN, "; ".join(warnings)
        return status

    def destroy_node(self) -> None:
        self._stop.set()
        self._reader.join(timeout=1.0)
        super().destroy_node()


def fix_status(solution: NavigationSolution) -> int:
    """NavSatStatus of a solution: GBAS_FIX for RTK fixed (as the simulator), FIX for
    another GNSS solution, NO_FIX without one or with the EKF solution invalid."""
    if not solution.valid or solution.gnss_type is None:
        return NavSatStatus.STATUS_NO_FIX
    if solution.rtk is RtkState.FIXED:
        return NavSatStatus.STATUS_GBAS_FIX
    return NavSatStatus.STATUS_FIX


def _quaternion(wxyz: tuple[float, float, float, float]) -> Quaternion:
    w, x, y, z = wxyz
    return Quaternion(x=x, y=y, z=z, w=w)


def _diagonal6(*sigmas: float) -> list[float]:
    out = [0.0] * 36
    for i, sigma in enumerate(sigmas):
        out[7 * i] = sigma * sigma
    return out


main = NodeMain(EllipseNode)
"""The `ellipse` executable."""


if __name__ == "__main__":
    sys.exit(main())
