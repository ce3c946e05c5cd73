"""The sbgECom output logs the driver reads (class LOG_ECOM_0, DEVICES.md secs. 2.3-2.4).

Each log is a frozen dataclass whose fields follow the payload in order (all little-endian,
starting with TIME_STAMP, microseconds since power-up); its `LAYOUT` is the struct format of
the *minimum* payload. A payload longer than that (a newer firmware's extra fields) is read
up to the minimum and the rest ignored; a shorter one is refused (`ShortPayloadError`), as is
an id without a dataclass here (`UnknownLogError`). Field units are the protocol's: SI and
radians for the EKF, degrees where the GNSS gives degrees; the NED frame and the body frame
X forward, Y right, Z down (FRD).
"""

from __future__ import annotations

import dataclasses
import datetime
import enum
import struct
from dataclasses import dataclass
from typing import ClassVar

from paddy.devices.sbgecom.frame import Frame
from paddy.errors import FrameError

LOG_ECOM_0 = 0x00
"""Class of the binary output logs."""


class LogId(enum.IntEnum):
    """Message ids of class LOG_ECOM_0 decoded here (sec. 2.3)."""

    STATUS = 1
    UTC_TIME = 2
    IMU_DATA = 3
    EKF_EULER = 6
    EKF_QUAT = 7
    EKF_NAV = 8
    GPS1_VEL = 13
    GPS1_POS = 14
    GPS1_HDT = 15
    IMU_SHORT = 44


class UnknownLogError(FrameError):
    """A valid frame of a class or log id this decoder does not read."""


class ShortPayloadError(FrameError):
    """A log's payload is shorter than its minimum size."""


class SolutionMode(enum.IntEnum):
    """EKF SOLUTION_STATUS bits 0-3 (sec. 2.4)."""

    UNINITIALIZED = 0
    VERTICAL_GYRO = 1
    AHRS = 2
    NAV_VELOCITY = 3
    NAV_POSITION = 4


ATTITUDE_VALID = 1 << 4
HEADING_VALID = 1 << 5
VELOCITY_VALID = 1 << 6
POSITION_VALID = 1 << 7


class GnssStatus(enum.IntEnum):
    """GPS1_POS / GPS1_VEL STATUS_TYPE bits 0-5."""

    SOL_COMPUTED = 0
    INSUFFICIENT_OBS = 1
    INTERNAL_ERROR = 2
    HEIGHT_LIMIT = 3


class GnssPosType(enum.IntEnum):
    """GPS1_POS STATUS_TYPE bits 6-11."""

    NO_SOLUTION = 0
    UNKNOWN = 1
    SINGLE = 2
    PSRDIFF = 3
    SBAS = 4
    OMNISTAR = 5
    RTK_FLOAT = 6
    RTK_INT = 7
    PPP_FLOAT = 8
    PPP_INT = 9
    FIXED = 10


IMU_GYROS_HIGH_SCALE = 1 << 10
"""IMU_SHORT status bit: rates in the high-scale LSB."""
IMU_SHORT_ACCEL_LSB = 1048576.0
"""IMU_SHORT accelerations: LSB per m/s^2."""
IMU_SHORT_GYRO_LSB = 67108864.0
"""IMU_SHORT rates: LSB per rad/s (standard scale)."""
IMU_SHORT_GYRO_HIGH_LSB = 12304174.0
"""IMU_SHORT rates: LSB per rad/s when `IMU_GYROS_HIGH_SCALE` is set."""
IMU_SHORT_TEMP_LSB = 256.0
"""IMU_SHORT temperature: LSB per deg C."""


@dataclass(frozen=True, slots=True)
class Log:
    """Base of the logs: the layout and id, and the TIME_STAMP every log starts with."""

    LOG_ID: ClassVar[LogId]
    LAYOUT: ClassVar[struct.Struct]

    time_us: int
    """Device time of the measurement, microseconds since power-up (wraps at 2^32)."""

    def encode_payload(self) -> bytes:
        """The minimum payload of this log."""
        return self.LAYOUT.pack(*dataclasses.astuple(self))

    def encode(self) -> bytes:
        """The log as a complete frame on the wire."""
        return Frame(int(self.LOG_ID), LOG_ECOM_0, self.encode_payload()).encode()


@dataclass(frozen=True, slots=True)
class Status(Log):
    """STATUS (22 bytes minimum): device health bit fields."""

    LOG_ID = LogId.STATUS
    LAYOUT = struct.Struct("<IHHIIIH")
    general_status: int
    com_status_2: int
    com_status: int
    aiding_status: int
    reserved_1: int
    reserved_2: int


@dataclass(frozen=True, slots=True)
class UtcTime(Log):
    """UTC_TIME (21 bytes minimum)."""

    LOG_ID = LogId.UTC_TIME
    LAYOUT = struct.Struct("<IHHBBBBBII")
    time_status: int
    year: int
    month: int
    day: int
    hour: int
    minute: int
    second: int
    nanosecond: int
    gps_tow_ms: int


CLOCK_STATE_VALID = 3
"""UTC_TIME TIME_STATUS bits 1-4: the device clock steered to the PPS, valid."""
UTC_SYNCHRONISED = 1 << 5
"""UTC_TIME TIME_STATUS bit 5: UTC accurate (synchronised with a PPS)."""


def utc_valid(time_status: int) -> bool:
    """Whether a UTC_TIME's TIME_STATUS gives a usable UTC (clock valid, UTC synchronised)."""
    return (time_status >> 1) & 0xF == CLOCK_STATE_VALID and bool(time_status & UTC_SYNCHRONISED)


def unix_time_of(log: UtcTime) -> float | None:
    """The UTC of a UTC_TIME log as Unix time, s (a leap second counted as the next); None
    when its fields are no date."""
    try:
        midnight = datetime.datetime(log.year, log.month, log.day, tzinfo=datetime.UTC)
    except ValueError:
        return None
    return (midnight.timestamp() + 3600 * log.hour + 60 * log.minute + log.second
            + 1e-9 * log.nanosecond)


@dataclass(frozen=True, slots=True)
class ImuData(Log):
    """IMU_DATA (58 bytes): calibrated accelerations (m/s^2) and rates (rad/s), body FRD."""

    LOG_ID = LogId.IMU_DATA
    LAYOUT = struct.Struct("<IH13f")
    imu_status: int
    accel_x: float
    accel_y: float
    accel_z: float
    gyro_x: float
    gyro_y: float
    gyro_z: float
    temperature_c: float
    delta_vel_x: float
    delta_vel_y: float
    delta_vel_z: float
    delta_angle_x: float
    delta_angle_y: float
    delta_angle_z: float

    @property
    def accel(self) -> tuple[float, float, float]:
        """Specific force, m/s^2, body FRD."""
        return self.accel_x, self.accel_y, self.accel_z

    @property
    def gyro(self) -> tuple[float, float, float]:
        """Angular rate, rad/s, body FRD."""
        return self.gyro_x, self.gyro_y, self.gyro_z


@dataclass(frozen=True, slots=True)
class ImuShort(Log):
    """IMU_SHORT (32 bytes): accelerations and rates as fixed-point integers, body FRD."""

    LOG_ID = LogId.IMU_SHORT
    LAYOUT = struct.Struct("<IH6ih")
    imu_status: int
    accel_x_lsb: int
    accel_y_lsb: int
    accel_z_lsb: int
    gyro_x_lsb: int
    gyro_y_lsb: int
    gyro_z_lsb: int
    temperature_lsb: int

    @classmethod
    def of(cls, time_us: int, imu_status: int, accel: tuple[float, float, float],
           gyro: tuple[float, float, float], temperature_c: float) -> ImuShort:
        """The log of physical values: specific force m/s^2, rates rad/s (FRD), deg C."""
        gyro_lsb = (IMU_SHORT_GYRO_HIGH_LSB if imu_status & IMU_GYROS_HIGH_SCALE
                    else IMU_SHORT_GYRO_LSB)
        return cls(time_us, imu_status, *(round(a * IMU_SHORT_ACCEL_LSB) for a in accel),
                   *(round(w * gyro_lsb) for w in gyro),
                   round(temperature_c * IMU_SHORT_TEMP_LSB))

    @property
    def accel(self) -> tuple[float, float, float]:
        """Specific force, m/s^2, body FRD."""
        return (self.accel_x_lsb / IMU_SHORT_ACCEL_LSB, self.accel_y_lsb / IMU_SHORT_ACCEL_LSB,
                self.accel_z_lsb / IMU_SHORT_ACCEL_LSB)

    @property
    def gyro(self) -> tuple[float, float, float]:
        """Angular rate, rad/s, body FRD."""
        lsb = (IMU_SHORT_GYRO_HIGH_LSB if self.imu_status & IMU_GYROS_HIGH_SCALE
               else IMU_SHORT_GYRO_LSB)
        return self.gyro_x_lsb / lsb, self.gyro_y_lsb / lsb, self.gyro_z_lsb / lsb

    @property
    def temperature_c(self) -> float:
        return self.temperature_lsb / IMU_SHORT_TEMP_LSB


@dataclass(frozen=True, slots=True)
class EkfEuler(Log):
    """EKF_EULER (40 bytes): attitude of the body FRD in NED, rad; yaw = geographic heading."""

    LOG_ID = LogId.EKF_EULER
    LAYOUT = struct.Struct("<I6fI2f")
    roll: float
    pitch: float
    yaw: float
    roll_std: float
    pitch_std: float
    yaw_std: float
    solution_status: int
    mag_declination: float
    mag_inclination: float


@dataclass(frozen=True, slots=True)
class EkfQuat(Log):
    """EKF_QUAT (44 bytes): attitude quaternion (body FRD to NED) and its 1-sigma, rad."""

    LOG_ID = LogId.EKF_QUAT
    LAYOUT = struct.Struct("<I7fI2f")
    q0: float
    """W."""
    q1: float
    q2: float
    q3: float
    roll_std: float
    pitch_std: float
    yaw_std: float
    solution_status: int
    mag_declination: float
    mag_inclination: float


@dataclass(frozen=True, slots=True)
class EkfNav(Log):
    """EKF_NAV (72 bytes): velocity NED (m/s), position (deg, m MSL) and their 1-sigma."""

    LOG_ID = LogId.EKF_NAV
    LAYOUT = struct.Struct("<I6f3d4fI")
    velocity_n: float
    velocity_e: float
    velocity_d: float
    velocity_n_std: float
    velocity_e_std: float
    velocity_d_std: float
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    """Above mean sea level."""
    undulation_m: float
    """Ellipsoid height = altitude + undulation."""
    latitude_std_m: float
    longitude_std_m: float
    altitude_std_m: float
    solution_status: int


@dataclass(frozen=True, slots=True)
class Gps1Vel(Log):
    """GPS1_VEL (44 bytes): GNSS velocity NED (m/s) and course (deg)."""

    LOG_ID = LogId.GPS1_VEL
    LAYOUT = struct.Struct("<III8f")
    status_type: int
    tow_ms: int
    velocity_n: float
    velocity_e: float
    velocity_d: float
    velocity_n_std: float
    velocity_e_std: float
    velocity_d_std: float
    course_deg: float
    course_std_deg: float


@dataclass(frozen=True, slots=True)
class Gps1Pos(Log):
    """GPS1_POS (52 bytes minimum): the receiver's position fix and its solution type."""

    LOG_ID = LogId.GPS1_POS
    LAYOUT = struct.Struct("<III3d4f")
    status_type: int
    tow_ms: int
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    undulation_m: float
    latitude_std_m: float
    longitude_std_m: float
    altitude_std_m: float

    @property
    def status(self) -> int:
        """STATUS_TYPE bits 0-5 (`GnssStatus` values)."""
        return self.status_type & 0x3F

    @property
    def pos_type(self) -> int:
        """STATUS_TYPE bits 6-11 (`GnssPosType` values)."""
        return (self.status_type >> 6) & 0x3F


@dataclass(frozen=True, slots=True)
class Gps1Hdt(Log):
    """GPS1_HDT (26 bytes minimum): dual-antenna true heading and pitch, deg."""

    LOG_ID = LogId.GPS1_HDT
    LAYOUT = struct.Struct("<IHI4f")
    status: int
    tow_ms: int
    heading_deg: float
    heading_std_deg: float
    pitch_deg: float
    pitch_std_deg: float


LOG_TYPES: dict[int, type[Log]] = {
    int(cls.LOG_ID): cls
    for cls in (Status, UtcTime, ImuData, ImuShort, EkfEuler, EkfQuat, EkfNav, Gps1Vel,
                Gps1Pos, Gps1Hdt)
}
"""Log id -> its dataclass."""


def decode_log(frame: Frame) -> Log:
    """The log a class LOG_ECOM_0 frame carries, read by its minimum length."""
    if frame.msg_class != LOG_ECOM_0:
        raise UnknownLogError(f"frame class 0x{frame.msg_class:02x} is not LOG_ECOM_0")
    cls = LOG_TYPES.get(frame.msg_id)
    if cls is None:
        raise UnknownLogError(f"log id {frame.msg_id} is not decoded")
    layout = cls.LAYOUT
    if len(frame.payload) < layout.size:
        raise ShortPayloadError(f"{cls.LOG_ID.name} payload of {len(frame.payload)} bytes is "
                                f"shorter than its minimum {layout.size}")
    return cls(*layout.unpack_from(frame.payload))
