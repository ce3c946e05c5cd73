"""The Ellipse driver as a process, reading the emulated Ellipse-D over a pseudo-terminal:
what it publishes lies on the emulated trajectory, it survives the terminal vanishing, and
corrupt frames are counted, never published."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from paddy_drivers.ellipse_node import EllipseNodeConfig
from paddy_msgs.msg import Route as RouteMsg
from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus

from paddy.devices.emulators.ellipse import Arc, EllipseConfig, EllipseEmulator, PtyEllipse
from paddy.devices.sbgecom.commands import OutputRate
from paddy.devices.sbgecom.logs import LogId
from paddy.devices.sbgecom.navigation import RtkState
from paddy.errors import ConfigError
from paddy.geo import Georeference
from paddy.machine import default_machine
from paddy.messages import quaternion_to_yaw

from .graph import node_action, spin_until

pytestmark = pytest.mark.ros

FIELD_FRAME = Georeference(200_000.0, 550_000.0, "EPSG:5186")
LEVER_ARM_M = default_machine().ins.lever_arm_m
ARC = Arc(x=20.0, y=10.0, yaw=0.5, speed=1.2, yaw_rate=0.1)
"""A left-hand circle of radius 12 m about CENTRE."""
CENTRE = np.array([ARC.x - 12.0 * math.sin(ARC.yaw), ARC.y + 12.0 * math.cos(ARC.yaw)])
MAP_PARAMS = {"crs": "EPSG:5186", "origin_easting": FIELD_FRAME.origin_e,
              "origin_northing": FIELD_FRAME.origin_n}
STATUS_NAME = "ellipse: Ellipse-D GNSS/INS"


class Topics:
    """What the client hears from the driver."""

    def __init__(self, client) -> None:
        self.odometry: list[Odometry] = []
        self.fixes: list[NavSatFix] = []
        self.imu: list[Imu] = []
        self.status: list[dict[str, str]] = []
        sensor = qos_profile_sensor_data
        client.create_subscription(Odometry, "ins/odometry", self.odometry.append, sensor)
        client.create_subscription(NavSatFix, "ins/nav_sat_fix", self.fixes.append, sensor)
        client.create_subscription(Imu, "ins/imu", self.imu.append, sensor)
        client.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == STATUS_NAME:
                values = {kv.key: kv.value for kv in status.values}
                self.status.append(values | {"level": str(int.from_bytes(status.level)),
                                             "message": status.message})


@pytest.fixture
def ellipse(tmp_path):
    """The emulated Ellipse at tmp_path/ellipse, streaming ARC in real time."""
    devices = []

    def start(config: EllipseConfig | None = None) -> PtyEllipse:
        device = PtyEllipse(EllipseEmulator(FIELD_FRAME, LEVER_ARM_M, config),
                            tmp_path / "ellipse")
        devices.append((device, device.stream(ARC)))
        return device

    yield start
    for device, streamer in devices:
        streamer.stop()
        device.unplug()


def assert_on_the_arc(msg: Odometry) -> None:
    """The rear-axle pose lies on ARC's circle (within 1 mm) heading along it (ENU yaw)."""
    p = msg.pose.pose.position
    offset = np.array([p.x, p.y]) - CENTRE
    assert np.hypot(*offset) == pytest.approx(12.0, abs=1e-3)
    tangent = math.atan2(offset[1], offset[0]) + math.pi / 2
    yaw = quaternion_to_yaw(msg.pose.pose.orientation)
    assert math.remainder(yaw - tangent, math.tau) == pytest.approx(0.0, abs=1e-4)
    assert msg.twist.twist.linear.x == pytest.approx(ARC.speed, abs=1e-3)
    assert msg.twist.twist.angular.z == pytest.approx(ARC.yaw_rate, abs=1e-5)


def test_the_driver_publishes_the_emulated_trajectory_in_ros_conventions(
    client, start_graph, ellipse
):
    device = ellipse()
    topics = Topics(client)
    graph = start_graph(node_action("paddy_drivers", "ellipse",
                                    params={"port": str(device.path)} | MAP_PARAMS))
    assert spin_until(client, lambda: len(topics.odometry) >= 20 and len(topics.imu) >= 20)
    for msg in topics.odometry:
        assert msg.header.frame_id == "map" and msg.child_frame_id == "base_link"
        assert_on_the_arc(msg)
        assert msg.pose.covariance[0] == pytest.approx(0.01**2, rel=1e-3)  # RTK fixed 1 cm
    # the fix and the odometry of one epoch carry the same stamp
    fixes = {(f.header.stamp.sec, f.header.stamp.nanosec): f for f in topics.fixes}
    odometry, fix = next((m, fixes[(m.header.stamp.sec, m.header.stamp.nanosec)])
                         for m in reversed(topics.odometry)
                         if (m.header.stamp.sec, m.header.stamp.nanosec) in fixes)
    assert fix.status.status == NavSatStatus.STATUS_GBAS_FIX
    assert fix.position_covariance_type == NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    # the fix is the INS point: its epoch's rear axle plus the lever arm turned by the yaw
    yaw = quaternion_to_yaw(odometry.pose.pose.orientation)
    rear = np.array([odometry.pose.pose.position.x, odometry.pose.pose.position.y])
    ins = FIELD_FRAME.from_lonlat(np.array([fix.longitude]), np.array([fix.latitude]))[0]
    lever = LEVER_ARM_M[0] * np.array([math.cos(yaw), math.sin(yaw)])
    assert ins == pytest.approx(rear + lever, abs=1e-3)
    assert fix.altitude == pytest.approx(10.0 + LEVER_ARM_M[2] + 25.0)  # MSL + undulation
    imu = topics.imu[-1]
    assert imu.header.frame_id == "base_link"
    assert imu.angular_velocity.z == pytest.approx(ARC.yaw_rate, abs=1e-5)
    assert imu.linear_acceleration.z == pytest.approx(9.80665, abs=1e-4)  # FLU: +g at rest
    assert imu.linear_acceleration.y == pytest.approx(ARC.speed * ARC.yaw_rate, abs=1e-4)
    assert imu.orientation_covariance[0] > 0.0
    asked = str(len(EllipseNodeConfig().outputs()))  # every OUTPUT_CONF acknowledged
    assert spin_until(client, lambda: any(s.get("acks_ok") == asked for s in topics.status))
    assert topics.status[-1]["rtk"] == "fixed" and topics.status[-1]["rejected"] == "0"
    assert not graph.failed()


def test_without_a_map_frame_nothing_goes_out_in_map_until_the_route_gives_it(
    client, start_graph, ellipse
):
    device = ellipse()
    device.emulator.rtk = RtkState.FLOAT
    topics = Topics(client)
    start_graph(node_action("paddy_drivers", "ellipse", params={"port": str(device.path)}))
    assert spin_until(client, lambda: len(topics.fixes) >= 20)
    assert topics.odometry == []
    assert topics.fixes[-1].status.status == NavSatStatus.STATUS_FIX  # RTK float: no GBAS
    assert spin_until(client, lambda: any("map frame unknown" in s["message"]
                                          for s in topics.status))
    route = client.create_publisher(
        RouteMsg, "route", QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    route.publish(RouteMsg(crs=FIELD_FRAME.crs, origin_easting=FIELD_FRAME.origin_e,
                           origin_northing=FIELD_FRAME.origin_n))
    assert spin_until(client, lambda: len(topics.odometry) >= 5)
    for msg in topics.odometry:
        assert_on_the_arc(msg)
    assert spin_until(client, lambda: topics.status[-1]["map_frame"] == "known")


def test_the_driver_reconnects_after_the_terminal_vanishes_and_returns(
    client, start_graph, ellipse
):
    device = ellipse()
    topics = Topics(client)
    graph = start_graph(node_action("paddy_drivers", "ellipse",
                                    params={"port": str(device.path), "retry_s": 0.2}
                                    | MAP_PARAMS))
    assert spin_until(client, lambda: len(topics.odometry) >= 5)
    device.unplug()
    assert spin_until(client, lambda: bool(topics.status)
                      and topics.status[-1]["connected"] == "false")
    assert topics.status[-1]["level"] == "2"  # ERROR: device down
    topics.odometry.clear()
    device.plug()
    assert spin_until(client, lambda: len(topics.odometry) >= 5)
    for msg in topics.odometry:
        assert_on_the_arc(msg)
    assert spin_until(client, lambda: topics.status[-1]["connected"] == "true")
    assert topics.status[-1]["losses"] == "1" and topics.status[-1]["connects"] == "2"
    assert not graph.failed()


def test_corrupt_frames_are_counted_and_nothing_from_them_is_published(
    client, start_graph, ellipse
):
    device = ellipse(EllipseConfig(corrupt_probability=0.3, garbage_probability=0.2, seed=7))
    topics = Topics(client)
    graph = start_graph(node_action("paddy_drivers", "ellipse",
                                    params={"port": str(device.path)} | MAP_PARAMS))
    assert spin_until(client, lambda: len(topics.odometry) >= 20)
    for msg in topics.odometry:
        assert_on_the_arc(msg)
    assert spin_until(client, lambda: bool(topics.status)
                      and int(topics.status[-1]["rejected_bad_crc"]) > 10)
    assert device.emulator.corrupted > 10
    assert not graph.failed()


# --- the node's config (no graph) --------------------------------------------------------

@pytest.mark.parametrize(("changes", "message"), [
    ({"baud": 100_000}, "baud 100000 is not one of the Ellipse's"),
    ({"nav_rate_hz": 30.0}, "nav_rate_hz 30 Hz is not an Ellipse output rate"),
    ({"output_port": "F"}, "output_port 'F' is not one of A-E"),
    ({"crs": "EPSG:4326"}, "crs: CRS 'EPSG:4326'"),
])
def test_the_config_refuses_what_the_ellipse_cannot_do(changes, message):
    with pytest.raises(ConfigError, match=message):
        EllipseNodeConfig(**changes)


@pytest.mark.parametrize("f", [f for f in dataclasses.fields(EllipseNodeConfig)
                               if "range" in f.metadata], ids=lambda f: f.name)
def test_both_ends_of_each_parameter_range_build(f):
    for end in f.metadata["range"]:
        EllipseNodeConfig(**{f.name: type(getattr(EllipseNodeConfig(), f.name))(end)})


def test_the_driver_asks_for_its_logs_at_the_configured_rates():
    outputs = {conf.msg_id: conf.rate for conf in
               EllipseNodeConfig(nav_rate_hz=50.0, imu_rate_hz=200.0).outputs()}
    assert outputs == {LogId.EKF_NAV: OutputRate.HZ_50, LogId.EKF_QUAT: OutputRate.HZ_50,
                       LogId.EKF_EULER: OutputRate.HZ_50, LogId.IMU_SHORT: OutputRate.HZ_200,
                       LogId.GPS1_POS: OutputRate.NEW_DATA, LogId.STATUS: OutputRate.HZ_1,
                       LogId.UTC_TIME: OutputRate.HZ_1}
