"""paddy.cdr: the numbers read straight from a serialized message are the message's.

The messages are serialized by rosbags (as a bag stores them; the graph tests drive the
tracker with rclpy's), with frame ids of every length, so that every alignment of
the fields behind them is met, in both byte orders.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from paddy.cdr import (
    CdrError,
    OdometryWriter,
    VehicleCommandWriter,
    covariance_bytes,
    nav_sat_fix_status,
    odometry_pose,
    vehicle_command,
)
from paddy.signals import VehicleCommand
from tests.bag.conftest import blank, set_stamp, typestore

FRAME_IDS = st.text(max_size=12)
FINITE = st.floats(-1e6, 1e6)
STAMPS_NS = st.integers(0, (2**31 - 1) * 1_000_000_000)
"""builtin_interfaces/Time: sec is an int32."""


def serialized(msg, msgtype: str, *, little_endian: bool = True) -> bytes:
    return bytes(typestore().serialize_cdr(msg, msgtype, little_endian=little_endian))


def odometry(frame_id: str, child_frame_id: str, stamp_ns: int, x: float, y: float,
             yaw: float, speed: float):
    msg = blank("nav_msgs/msg/Odometry")
    msg.header.frame_id, msg.child_frame_id = frame_id, child_frame_id
    set_stamp(msg, stamp_ns)
    msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = x, y, 7.0
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(
        yaw / 2)
    msg.pose.covariance[:] = 9.0  # between the pose and the twist: must be skipped
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = speed, 5.0
    return msg


@given(frame_id=FRAME_IDS, child_frame_id=FRAME_IDS, stamp_ns=STAMPS_NS,
       x=FINITE, y=FINITE, yaw=st.floats(-3.1, 3.1), speed=FINITE,
       little_endian=st.booleans())
def test_odometry_pose_is_the_messages_stamp_position_yaw_and_forward_speed(
        frame_id, child_frame_id, stamp_ns, x, y, yaw, speed, little_endian):
    msg = odometry(frame_id, child_frame_id, stamp_ns, x, y, yaw, speed)
    pose = odometry_pose(serialized(msg, "nav_msgs/msg/Odometry", little_endian=little_endian))
    assert (pose.sec, pose.nanosec) == (msg.header.stamp.sec, msg.header.stamp.nanosec)
    assert (pose.x, pose.y, pose.speed) == (x, y, speed)
    assert pose.yaw == pytest.approx(yaw, abs=1e-12)
    assert pose.stamp_s == msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


@given(frame_id=FRAME_IDS, status=st.integers(-2, 2), little_endian=st.booleans())
def test_nav_sat_fix_status_is_the_fix_status(frame_id, status, little_endian):
    msg = blank("sensor_msgs/msg/NavSatFix")
    msg.header.frame_id, msg.status.status, msg.status.service = frame_id, status, 15
    data = serialized(msg, "sensor_msgs/msg/NavSatFix", little_endian=little_endian)
    assert nav_sat_fix_status(data) == status


@given(frame_id=FRAME_IDS, child_frame_id=FRAME_IDS, sec=st.integers(0, 2**31 - 1),
       nanosec=st.integers(0, 999_999_999), x=FINITE, y=FINITE, yaw=st.floats(-3.1, 3.1),
       speed=FINITE, yaw_rate=FINITE, variance=st.floats(0.0, 10.0))
def test_the_odometry_writer_writes_what_a_serializer_writes_for_the_same_message(
        frame_id, child_frame_id, sec, nanosec, x, y, yaw, speed, yaw_rate, variance):
    covariance = [variance * k for k in range(36)]
    data = OdometryWriter(frame_id, child_frame_id).write(
        sec, nanosec, x, y, yaw, covariance_bytes(covariance), speed, yaw_rate,
        covariance_bytes([0.0] * 36))
    msg = odometry(frame_id, child_frame_id, sec * 1_000_000_000 + nanosec, x, y, yaw, speed)
    msg.pose.pose.position.z = 0.0
    msg.pose.covariance[:] = covariance
    msg.twist.twist.linear.y, msg.twist.twist.angular.z = 0.0, yaw_rate
    assert data == serialized(msg, "nav_msgs/msg/Odometry")


COMMANDS = st.builds(VehicleCommand, steering_rad=FINITE, speed_mps=FINITE, throttle=FINITE,
                     direction=st.sampled_from([-1, 0, 1]), hitch=st.booleans(),
                     wings=st.booleans(), safe_stop=st.booleans())


def command_message(frame_id: str, stamp_ns: int, command: VehicleCommand):
    msg = blank("paddy_msgs/msg/VehicleCommand")
    msg.header.frame_id = frame_id
    set_stamp(msg, stamp_ns)
    msg.steering_angle, msg.speed, msg.throttle = (
        command.steering_rad, command.speed_mps, command.throttle)
    msg.direction, msg.hitch_down, msg.wings_unfolded, msg.safe_stop = (
        command.direction, command.hitch, command.wings, command.safe_stop)
    return msg


@given(frame_id=FRAME_IDS, stamp_ns=STAMPS_NS, command=COMMANDS)
def test_the_command_writer_writes_what_a_serializer_writes_and_the_reader_reads_it_back(
        frame_id, stamp_ns, command):
    data = VehicleCommandWriter(frame_id).write(*divmod(stamp_ns, 1_000_000_000), command)
    msg = command_message(frame_id, stamp_ns, command)
    assert data == serialized(msg, "paddy_msgs/msg/VehicleCommand")
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    assert vehicle_command(data) == (sec + nanosec * 1e-9, command)


@given(frame_id=FRAME_IDS, stamp_ns=STAMPS_NS, command=COMMANDS)
def test_a_big_endian_command_reads_as_the_same_command(frame_id, stamp_ns, command):
    msg = command_message(frame_id, stamp_ns, command)
    data = serialized(msg, "paddy_msgs/msg/VehicleCommand", little_endian=False)
    assert vehicle_command(data)[1] == command


def test_a_covariance_has_36_values():
    with pytest.raises(CdrError, match="36 values, got 9"):
        covariance_bytes([0.0] * 9)


def test_a_message_cut_short_or_not_cdr_is_refused_in_one_line():
    data = serialized(odometry("map", "base_link", 0, 1.0, 2.0, 0.5, 1.0),
                      "nav_msgs/msg/Odometry")
    with pytest.raises(CdrError, match="cut short: 100 bytes"):
        odometry_pose(data[:100])
    with pytest.raises(CdrError, match="not a CDR message"):
        odometry_pose(b"\x00\x07" + data[2:])
    with pytest.raises(CdrError, match="not a CDR message"):
        nav_sat_fix_status(b"")
