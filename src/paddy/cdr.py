"""The few numbers the loop needs, read straight from CDR-serialized ROS 2 messages.

A serialized message, as a raw subscription receives it and a bag stores it, is a 4-byte
encapsulation header (its second byte 1 for little-endian, 0 for big-endian) and the payload
in XCDR1: each primitive aligned to its size from the payload's start, a string as a uint32
length (counting its NUL) and its bytes. rclpy turns a received `nav_msgs/Odometry` into 13
Python objects and two 36-element arrays (some 80 µs); the tracker needs five of its numbers,
which `odometry_pose` takes in a few µs; `OdometryWriter` serializes one for a publisher of
bytes, without rclpy's conversion of the message object; `vehicle_command` and
`VehicleCommandWriter` do the same for the loop's commands. Nothing here imports ROS.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass

from paddy.errors import PaddyError
from paddy.geometry.frames import quaternion_yaw
from paddy.signals import VehicleCommand

ENCAPSULATION_BYTES = 4
"""The encapsulation header before the payload (representation id, options)."""
CDR_LE = b"\x00\x01\x00\x00"
"""The encapsulation header of a little-endian message, as rclpy writes it."""
_LITTLE, _BIG = 1, 0
"""The representation id's second byte: CDR_LE, CDR_BE."""


class CdrError(PaddyError):
    """A serialized message that is not what its reader expects (cut short, not CDR)."""


@dataclass(frozen=True, slots=True)
class OdometryPose:
    """What a `nav_msgs/Odometry` says of the body's planar motion."""

    sec: int
    """header.stamp.sec."""
    nanosec: int
    """header.stamp.nanosec."""
    x: float
    """pose.pose.position.x, m (header.frame_id)."""
    y: float
    """pose.pose.position.y, m."""
    yaw: float
    """Yaw of pose.pose.orientation, rad (roll and pitch ignored)."""
    speed: float
    """twist.twist.linear.x, m/s along the body axis (child_frame_id)."""

    @property
    def stamp_s(self) -> float:
        """header.stamp, s."""
        return self.sec + self.nanosec * 1e-9


class _Reader:
    """Offsets into one message's payload, in its byte order."""

    def __init__(self, data: bytes) -> None:
        if len(data) < ENCAPSULATION_BYTES or data[1] not in (_LITTLE, _BIG):
            raise CdrError(f"not a CDR message ({bytes(data[:ENCAPSULATION_BYTES]).hex()})")
        self.data, self.order = data, "<" if data[1] == _LITTLE else ">"

    def unpack(self, fmt: str, offset: int) -> tuple:
        """`fmt` (struct codes, no byte order) at payload `offset`."""
        try:
            return struct.unpack_from(self.order + fmt, self.data, ENCAPSULATION_BYTES + offset)
        except struct.error as exc:
            raise CdrError(f"message cut short: {len(self.data)} bytes") from exc

    def after_string(self, offset: int) -> int:
        """The payload offset after the string at `offset` (aligned to 4)."""
        offset = _aligned(offset, 4)
        (length,) = self.unpack("I", offset)
        return offset + 4 + length

    def after_header(self) -> int:
        """The payload offset after a leading `std_msgs/Header` (stamp, frame_id)."""
        return self.after_string(8)


def _aligned(offset: int, size: int) -> int:
    return offset + (-offset % size)


def odometry_pose(data: bytes) -> OdometryPose:
    """The stamp, planar pose and forward speed of a serialized `nav_msgs/Odometry`."""
    reader = _Reader(data)
    sec, nanosec = reader.unpack("iI", 0)
    pose = _aligned(reader.after_string(reader.after_header()), 8)  # past child_frame_id
    x, y, _z, qx, qy, qz, qw = reader.unpack("7d", pose)
    (speed,) = reader.unpack("d", pose + (7 + 36) * 8)  # past the pose's covariance
    return OdometryPose(sec, nanosec, x, y, quaternion_yaw(qx, qy, qz, qw), speed)


def nav_sat_fix_status(data: bytes) -> int:
    """status.status of a serialized `sensor_msgs/NavSatFix` (NavSatStatus.STATUS_*)."""
    reader = _Reader(data)
    (status,) = reader.unpack("b", reader.after_header())
    return status


class OdometryWriter:
    """Serializes planar `nav_msgs/Odometry` with fixed frame ids, little-endian: the bytes
    rclpy's `serialize_message` gives for the same message (its padding zeroed)."""

    def __init__(self, frame_id: str, child_frame_id: str) -> None:
        self._head, self._strings = _head(frame_id, child_frame_id)
        self._pose = struct.Struct("<7d")
        self._twist = struct.Struct("<6d")

    def write(self, sec: int, nanosec: int, x: float, y: float, yaw: float,
              pose_covariance: bytes, speed: float, yaw_rate: float,
              twist_covariance: bytes) -> bytes:
        """The message at (x, y) m with `yaw` rad, moving at `speed` m/s along the body axis
        and turning at `yaw_rate` rad/s; each covariance is 36 float64 as `covariance_bytes`
        gives them."""
        return b"".join((
            CDR_LE, self._head.pack(sec, nanosec, *self._strings),
            self._pose.pack(x, y, 0.0, 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)),
            pose_covariance,
            self._twist.pack(speed, 0.0, 0.0, 0.0, 0.0, yaw_rate),
            twist_covariance,
        ))


class VehicleCommandWriter:
    """Serializes `paddy_msgs/VehicleCommand` with a fixed frame id, little-endian."""

    def __init__(self, frame_id: str) -> None:
        self._head, self._strings = _head(frame_id)
        self._body = struct.Struct("<3db3?")

    def write(self, sec: int, nanosec: int, command: VehicleCommand) -> bytes:
        """`command`, stamped (sec, nanosec)."""
        c = command
        return b"".join((
            CDR_LE, self._head.pack(sec, nanosec, *self._strings),
            self._body.pack(c.steering_rad, c.speed_mps, c.throttle, c.direction, c.hitch,
                            c.wings, c.safe_stop),
        ))


def vehicle_command(data: bytes) -> tuple[float, VehicleCommand]:
    """(header.stamp in s, the command) of a serialized `paddy_msgs/VehicleCommand`."""
    reader = _Reader(data)
    sec, nanosec = reader.unpack("iI", 0)
    steer, speed, throttle, direction, hitch, wings, safe_stop = reader.unpack(
        "3db3?", _aligned(reader.after_header(), 8))
    return sec + nanosec * 1e-9, VehicleCommand(
        steering_rad=steer, speed_mps=speed, throttle=throttle, direction=direction,
        hitch=hitch, wings=wings, safe_stop=safe_stop)


def _head(*strings: str) -> tuple[struct.Struct, list[bytes | int]]:
    """A message's leading header stamp (sec, nanosec) and `strings` (the frame ids, each
    4-aligned), padded for the float64 after them; with the strings' packed values."""
    head, offset, values = "<iI", 8, []
    for text in strings:
        data = text.encode()
        pad, size = -offset % 4, len(data) + 1
        head += f"{pad}xI{size}s"
        offset += pad + 4 + size
        values += [size, data]
    return struct.Struct(head + f"{-offset % 8}x"), values


def covariance_bytes(covariance: Sequence[float]) -> bytes:
    """A row-major 6x6 covariance (36 values) as an `OdometryWriter` takes it."""
    if len(covariance) != 36:
        raise CdrError(f"a covariance has 36 values, got {len(covariance)}")
    return struct.pack("<36d", *covariance)

