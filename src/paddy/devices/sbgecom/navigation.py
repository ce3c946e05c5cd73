"""The Ellipse's logs as one navigation solution in ROS conventions.

The Ellipse reports in NED with the body frame X forward, Y right, Z down (FRD; its own
alignment makes that the tractor's body, sbgECom IMU_ALIGNMENT_LEVER_ARM). ROS wants ENU
and base_link X forward, Y left, Z up (FLU; REP 103): the rotation of base_link in ENU is
`ENU_FROM_NED @ R_ned_frd @ FRD_FROM_FLU` (roll kept, pitch negated, yaw_enu = pi/2 -
yaw_ned, DEVICES.md sec. 2.8). The INS reports its position where the machine description
puts it (`machine.ins.lever_arm_m`, in base_link from the rear-axle centre), so the
rear-axle centre is that point minus the rotated lever arm. Latitude and longitude become
`map` coordinates through the field's `Georeference` (its projected CRS less the origin).

`Navigator` keeps the latest attitude, IMU sample and GNSS fix and turns each EKF_NAV into
a `NavigationSolution`, each IMU log into an `ImuSample`.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from paddy.devices.sbgecom.logs import (
    ATTITUDE_VALID,
    HEADING_VALID,
    POSITION_VALID,
    EkfEuler,
    EkfNav,
    EkfQuat,
    GnssPosType,
    GnssStatus,
    Gps1Pos,
    ImuData,
    ImuShort,
    Log,
    SolutionMode,
    UtcTime,
    unix_time_of,
    utc_valid,
)
from paddy.geo import Georeference

ENU_FROM_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FRD_FROM_FLU = np.diag([1.0, -1.0, -1.0])
"""Also FLU_FROM_FRD (its own inverse)."""
_Enum = TypeVar("_Enum", bound=enum.Enum)
_D = TypeVar("_D")
_Timed = TypeVar("_Timed", "ImuSample", Gps1Pos)
DEVICE_CLOCK_WRAP_US = 1 << 32
"""The Ellipse's TIME_STAMP is a u32 of microseconds."""


class RtkState(enum.Enum):
    """What the GNSS receiver's fix is good for (from GPS1_POS, sec. 2.4)."""

    FIXED = "fixed"
    """RTK with integer ambiguities: centimetres, good to work with."""
    FLOAT = "float"
    """RTK float: decimetres."""
    NONE = "none"
    """Any other solution, none, or no fresh GPS1_POS."""


def rtk_state(fix: Gps1Pos) -> RtkState:
    """RTK state of a GPS1_POS: its status must say computed, then its type decides."""
    if fix.status != GnssStatus.SOL_COMPUTED:
        return RtkState.NONE
    if fix.pos_type == GnssPosType.RTK_INT:
        return RtkState.FIXED
    if fix.pos_type == GnssPosType.RTK_FLOAT:
        return RtkState.FLOAT
    return RtkState.NONE


def device_dt_s(later_us: int, earlier_us: int) -> float:
    """Seconds from `earlier_us` to `later_us` on the device clock, across its wrap."""
    return ((later_us - earlier_us) % DEVICE_CLOCK_WRAP_US) * 1e-6


# --- rotations -----------------------------------------------------------------------------

def rotation_of_quaternion(w: float, x: float, y: float, z: float) -> np.ndarray:
    """The 3x3 rotation of a unit quaternion (normalised first)."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def rotation_of_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), rad (the aerospace Z-Y-X sequence)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def euler_of_rotation(r: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw), rad, of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = math.asin(max(-1.0, min(1.0, -float(r[2, 0]))))
    return (math.atan2(float(r[2, 1]), float(r[2, 2])), pitch,
            math.atan2(float(r[1, 0]), float(r[0, 0])))


def quaternion_of_rotation(r: np.ndarray) -> tuple[float, float, float, float]:
    """(w, x, y, z), w >= 0, of a 3x3 rotation."""
    trace = float(r[0, 0] + r[1, 1] + r[2, 2])
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = (0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s)
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = ((r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s)
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = ((r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = ((r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s)
    sign = -1.0 if q[0] < 0.0 else 1.0
    w, x, y, z = (sign * float(v) for v in q)
    return w, x, y, z


def reframe_attitude(r: np.ndarray) -> np.ndarray:
    """Rotation of base_link (FLU) in ENU from the Ellipse's body (FRD) in NED, and back:
    both axis swaps are their own inverses, so one map serves both ways."""
    return ENU_FROM_NED @ r @ FRD_FROM_FLU


def flu_from_frd(v: tuple[float, float, float]) -> tuple[float, float, float]:
    """A body vector (rate, specific force) from FRD to FLU axes."""
    return float(v[0]), -float(v[1]), -float(v[2])


def wrap_angle(a: float) -> float:
    """`a` in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# --- the solution --------------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class Attitude:
    """Orientation of base_link in ENU and its 1-sigma (roll, pitch, yaw), rad."""

    time_us: int
    rotation: np.ndarray
    """3x3, base_link (FLU) axes in ENU."""
    std_rad: tuple[float, float, float]
    solution_status: int

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        """(w, x, y, z)."""
        return quaternion_of_rotation(self.rotation)

    @property
    def euler(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw), rad, ENU (REP 103: yaw 0 = east, CCW positive)."""
        return euler_of_rotation(self.rotation)


@dataclass(frozen=True, slots=True)
class ImuSample:
    """One IMU measurement in base_link, with the attitude of its epoch (None: unknown)."""

    time_us: int
    angular_velocity: tuple[float, float, float]
    """rad/s, base_link (FLU)."""
    linear_acceleration: tuple[float, float, float]
    """Specific force, m/s^2, base_link (FLU): +9.81 on z at rest."""
    attitude: Attitude | None


@dataclass(frozen=True, slots=True)
class MapPose:
    """The rear-axle centre (base_link origin) in `map`."""

    x: float
    """m east of the map origin."""
    y: float
    """m north of the map origin."""
    z: float
    """m above mean sea level."""


@dataclass(frozen=True, slots=True)
class NavigationSolution:
    """One EKF_NAV epoch with the attitude, rates and GNSS state around it."""

    time_us: int
    latitude_deg: float
    """Of the INS's reporting point (the lever arm), WGS84."""
    longitude_deg: float
    altitude_m: float
    """Ellipsoid height of the INS's reporting point, m (NavSatFix's altitude)."""
    position_std_enu_m: tuple[float, float, float]
    mode: SolutionMode
    valid: bool
    """EKF in NAV_POSITION with attitude, heading and position all valid."""
    rtk: RtkState
    gnss_type: GnssPosType | None
    """Type of the last fresh GPS1_POS; None without one."""
    attitude: Attitude
    velocity_body_mps: tuple[float, float, float]
    """Velocity of the rear-axle centre in base_link (x = signed forward speed), m/s."""
    velocity_std_enu_mps: tuple[float, float, float]
    angular_velocity: tuple[float, float, float]
    """rad/s, base_link, of the latest IMU sample."""
    pose: MapPose | None
    """The rear-axle centre in `map`; None while the map frame is unknown."""

    @property
    def yaw(self) -> float:
        """Heading of base_link, rad, ENU."""
        return self.attitude.euler[2]


def _member(cls: type[_Enum], value: int, default: _D) -> _Enum | _D:
    """`cls(value)`, or `default` for a value the enum does not name (a newer firmware's)."""
    try:
        return cls(value)
    except ValueError:
        return default


def solution_valid(status: int) -> bool:
    """SOLUTION_STATUS says NAV_POSITION with attitude, heading and position valid."""
    need = ATTITUDE_VALID | HEADING_VALID | POSITION_VALID
    return status & 0x0F == SolutionMode.NAV_POSITION and status & need == need


class Navigator:
    """Latest attitude, IMU sample and GNSS fix; one `NavigationSolution` per EKF_NAV.

    `lever_arm_m`: the INS's reporting point in base_link (x, y, z from the rear-axle
    centre), m. An EKF_NAV is placed with the attitude (EKF_QUAT, or EKF_EULER) of its own
    epoch (the same TIME_STAMP; the EKF outputs them together) or not at all: an attitude
    50 ms old would turn the lever arm by the yaw rate times 50 ms. A GNSS fix or IMU
    sample older than `timeout_s` (device clock) is not used: no RTK without a fresh fix,
    no solution without a fresh IMU sample.
    """

    def __init__(self, lever_arm_m: tuple[float, float, float], *,
                 georef: Georeference | None = None, timeout_s: float = 0.5) -> None:
        self.lever_arm_m = np.asarray(lever_arm_m, dtype=float)
        self.timeout_s = timeout_s
        self.georef: Georeference | None = None
        self.set_georeference(georef)
        self._attitude: Attitude | None = None
        self._imu: ImuSample | None = None
        self._imu_pending: ImuSample | None = None
        """The last IMU sample, until the attitude of its epoch comes or the next sample."""
        self._fix: Gps1Pos | None = None
        self.without_attitude = 0
        """EKF_NAV epochs dropped for want of their attitude (rejected, or not output)."""
        self.without_imu = 0
        """EKF_NAV epochs dropped for want of a fresh IMU sample (the rear axle's velocity
        needs the rate)."""
        self._utc: tuple[int, float] | None = None
        """(device TIME_STAMP, its Unix time) of the last valid UTC_TIME."""

    def unix_time_s(self, time_us: int) -> float | None:
        """Unix time (UTC, s) of the device TIME_STAMP `time_us`, from the last valid
        UTC_TIME (clock valid, UTC synchronised; sec. 2.4); None before one."""
        if self._utc is None:
            return None
        reference_us, reference_s = self._utc
        ahead_s = device_dt_s(time_us, reference_us)
        behind_s = device_dt_s(reference_us, time_us)
        return reference_s + (ahead_s if ahead_s <= behind_s else -behind_s)

    def set_georeference(self, georef: Georeference | None) -> None:
        """The field's frame (`map`); one without a CRS cannot place lat/lon and is ignored."""
        self.georef = georef if georef is not None and georef.has_crs else None

    def update(self, log: Log) -> NavigationSolution | ImuSample | None:
        """Take one log: a solution for an EKF_NAV; an IMU sample once it has the attitude
        of its own epoch (whichever of the two came second), or, when the next IMU log
        comes first, without an orientation (`ImuSample.attitude` None)."""
        if isinstance(log, EkfQuat | EkfEuler):
            if isinstance(log, EkfQuat):
                r = rotation_of_quaternion(log.q0, log.q1, log.q2, log.q3)
            elif self._attitude is None or self._attitude.time_us != log.time_us:
                r = rotation_of_euler(log.roll, log.pitch, log.yaw)
            else:
                return None  # this epoch's EKF_QUAT gave it already
            self._attitude = Attitude(log.time_us, reframe_attitude(r),
                                      (log.roll_std, log.pitch_std, log.yaw_std),
                                      log.solution_status)
            return self._paired_imu()
        if isinstance(log, ImuShort | ImuData):
            self._imu = ImuSample(log.time_us, flu_from_frd(log.gyro), flu_from_frd(log.accel),
                                  None)
            unpaired, self._imu_pending = self._imu_pending, self._imu
            return self._paired_imu() or unpaired
        if isinstance(log, Gps1Pos):
            self._fix = log
        elif isinstance(log, UtcTime):
            unix_s = unix_time_of(log) if utc_valid(log.time_status) else None
            if unix_s is not None:
                self._utc = (log.time_us, unix_s)
        elif isinstance(log, EkfNav):
            return self._solution(log)
        return None

    def _paired_imu(self) -> ImuSample | None:
        """The pending IMU sample with the attitude of its epoch, once that is here."""
        imu, attitude = self._imu_pending, self._attitude
        if imu is None or attitude is None or attitude.time_us != imu.time_us:
            return None
        self._imu_pending = None
        return dataclasses.replace(imu, attitude=attitude)

    def _fresh(self, item: _Timed | None, time_us: int) -> _Timed | None:
        if item is None or device_dt_s(time_us, item.time_us) > self.timeout_s:
            return None
        return item

    def _solution(self, nav: EkfNav) -> NavigationSolution | None:
        attitude = self._attitude
        if attitude is None or attitude.time_us != nav.time_us:
            self.without_attitude += 1
            return None
        imu = self._fresh(self._imu, nav.time_us)
        if imu is None:
            self.without_imu += 1
            return None
        fix = self._fresh(self._fix, nav.time_us)
        rotation = attitude.rotation
        lever_enu = rotation @ self.lever_arm_m
        velocity_enu = np.array([nav.velocity_e, nav.velocity_n, -nav.velocity_d])
        # the rear axle moves as the INS point less omega x lever
        velocity_body = rotation.T @ velocity_enu - np.cross(imu.angular_velocity,
                                                             self.lever_arm_m)
        pose = None
        if self.georef is not None:
            xy = self.georef.from_lonlat(np.array([nav.longitude_deg]),
                                         np.array([nav.latitude_deg]))[0]
            pose = MapPose(float(xy[0] - lever_enu[0]), float(xy[1] - lever_enu[1]),
                           float(nav.altitude_m - lever_enu[2]))
        mode = nav.solution_status & 0x0F
        return NavigationSolution(
            time_us=nav.time_us, latitude_deg=nav.latitude_deg,
            longitude_deg=nav.longitude_deg, altitude_m=nav.altitude_m + nav.undulation_m,
            position_std_enu_m=(nav.longitude_std_m, nav.latitude_std_m, nav.altitude_std_m),
            mode=_member(SolutionMode, mode, SolutionMode.UNINITIALIZED),
            valid=solution_valid(nav.solution_status),
            rtk=rtk_state(fix) if fix is not None else RtkState.NONE,
            gnss_type=None if fix is None else _member(GnssPosType, fix.pos_type, None),
            attitude=attitude,
            velocity_body_mps=(float(velocity_body[0]), float(velocity_body[1]),
                               float(velocity_body[2])),
            velocity_std_enu_mps=(nav.velocity_e_std, nav.velocity_n_std, nav.velocity_d_std),
            angular_velocity=imu.angular_velocity,
            pose=pose,
        )
