"""An SBG Ellipse-D in software: sbgECom frames from a trajectory of poses.

`EllipseEmulator` turns one pose of the rear-axle centre in a field's `map` frame (a
`paddy.signals.PoseSample`, as the simulator's sensor model gives it, plus the yaw rate)
into the bytes the Ellipse would send at that instant: the logs due at their output rates
(20 Hz navigation by default, SPEC "GNSS/INS"), at the INS's reporting point (the lever arm),
in NED and the FRD body frame, lat/lon through the field's `Georeference`. It answers
OUTPUT_CONF with an ACK and changes its rates accordingly. Faults to test against: an RTK
state (`rtk`), a dropout (`dropout`: nothing written) and corruption (bit flips in a frame's
DATA, garbage bytes between frames), drawn from a seeded generator and counted.

`PtyEllipse` puts it behind a pseudo-terminal the driver opens by path (a symlink it owns,
so that `unplug()` and `plug()` replace the terminal under the same name, as an
unplugged USB adapter does). A simulator drives it one pose at a time with `step`;
`stream` runs a trajectory from a thread in real time.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import math
import os
import pty
import termios
import threading
import time
import tty
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from paddy.devices.sbgecom.commands import CMD_0, Ack, CommandId, OutputConf, OutputPort, OutputRate
from paddy.devices.sbgecom.frame import HEADER_SIZE, FrameDecoder
from paddy.devices.sbgecom.logs import (
    ATTITUDE_VALID,
    HEADING_VALID,
    LOG_ECOM_0,
    POSITION_VALID,
    VELOCITY_VALID,
    EkfEuler,
    EkfNav,
    EkfQuat,
    GnssPosType,
    GnssStatus,
    Gps1Hdt,
    Gps1Pos,
    Gps1Vel,
    ImuShort,
    Log,
    LogId,
    SolutionMode,
    Status,
    UtcTime,
)
from paddy.devices.sbgecom.navigation import (
    DEVICE_CLOCK_WRAP_US,
    FRD_FROM_FLU,
    RtkState,
    euler_of_rotation,
    quaternion_of_rotation,
    reframe_attitude,
    rotation_of_euler,
)
from paddy.errors import FrameError
from paddy.geo import Georeference
from paddy.signals import PoseSample

GRAVITY_MPS2 = 9.80665
DEFAULT_RATES: dict[LogId, OutputRate] = {
    LogId.STATUS: OutputRate.HZ_1,
    LogId.UTC_TIME: OutputRate.HZ_1,
    LogId.IMU_SHORT: OutputRate.HZ_20,
    LogId.EKF_EULER: OutputRate.HZ_20,
    LogId.EKF_QUAT: OutputRate.HZ_20,
    LogId.EKF_NAV: OutputRate.HZ_20,
    LogId.GPS1_VEL: OutputRate.NEW_DATA,
    LogId.GPS1_POS: OutputRate.NEW_DATA,
    LogId.GPS1_HDT: OutputRate.NEW_DATA,
}
"""Logs the emulated Ellipse outputs and how often (SPEC: navigation at 20 Hz)."""
OUTPUT_ORDER = (LogId.STATUS, LogId.UTC_TIME, LogId.IMU_SHORT, LogId.GPS1_POS, LogId.GPS1_VEL,
                LogId.GPS1_HDT, LogId.EKF_EULER, LogId.EKF_QUAT, LogId.EKF_NAV)
"""Order of the logs of one instant: the sensors first, the EKF solution last."""
UTC_STATUS_VALID = 1 | 3 << 1 | 1 << 5 | 2 << 6
"""UTC_TIME TIME_STATUS: PPS present, clock valid, UTC synchronised, leap seconds known."""
SBG_INVALID_PARAMETER = 9
"""sbgECom error code the emulator answers a command it cannot carry out with."""
SOLUTION_NOMINAL = (SolutionMode.NAV_POSITION | ATTITUDE_VALID | HEADING_VALID | VELOCITY_VALID
                    | POSITION_VALID | 1 << 10 | 1 << 11 | 1 << 13)
"""EKF SOLUTION_STATUS of a nominal navigation solution (GNSS velocity, position and true
heading used)."""


@dataclass(frozen=True, kw_only=True)
class EllipseConfig:
    """What the emulated Ellipse outputs and how it misbehaves."""

    port: OutputPort = OutputPort.A
    """The port the driver listens on (OUTPUT_CONF for other ports is acknowledged, not
    applied)."""
    gnss_rate_hz: float = 5.0
    """Rate of the GNSS logs output on new data."""
    altitude_m: float = 10.0
    """Height of the rear-axle centre above mean sea level, m."""
    undulation_m: float = 25.0
    """Geoid undulation reported with the positions, m."""
    position_std_m: dict[RtkState, float] = field(default_factory=lambda: {
        RtkState.FIXED: 0.01, RtkState.FLOAT: 0.2, RtkState.NONE: 1.5})
    """1-sigma horizontal position reported in each RTK state, m."""
    corrupt_probability: float = 0.0
    """Chance that a frame has one bit of its DATA flipped."""
    garbage_probability: float = 0.0
    """Chance that 1-31 random bytes go out before a frame."""
    utc_zero_s: float = 0.0
    """Unix time (UTC) at the pose stamps' zero: 0 puts the emulated UTC on the
    simulator's clock (ROS time under use_sim_time), so that a driver stamping with the
    INS's UTC stamps in simulated time."""
    seed: int = 0


def utc_time(time_us: int, unix_s: float, tow_ms: int) -> UtcTime:
    """The UTC_TIME log of device time `time_us` at Unix time `unix_s` (valid, synced)."""
    whole = math.floor(unix_s)
    utc = datetime.datetime.fromtimestamp(whole, tz=datetime.UTC)
    nanosecond = min(round((unix_s - whole) * 1e9), 999_999_999)
    return UtcTime(time_us, UTC_STATUS_VALID, utc.year, utc.month, utc.day, utc.hour,
                   utc.minute, utc.second, nanosecond, tow_ms)


class EllipseEmulator:
    """The bytes an Ellipse-D sends for each pose; answers to the commands it receives."""

    def __init__(self, georef: Georeference, lever_arm_m: tuple[float, float, float],
                 config: EllipseConfig | None = None) -> None:
        if not georef.has_crs:
            raise FrameError("the emulated Ellipse needs a georeference with a CRS")
        self.georef = georef
        self.lever_arm_m = np.asarray(lever_arm_m, dtype=float)
        self.config = config or EllipseConfig()
        self.rates: dict[LogId, OutputRate] = dict(DEFAULT_RATES)
        self.rtk = RtkState.FIXED
        """RTK state of the emulated receiver (a pose with `rtk_fixed` False makes it at
        best FLOAT)."""
        self.dropout = False
        """True: the device sends nothing."""
        self.solution_status = SOLUTION_NOMINAL
        self._rng = np.random.default_rng(self.config.seed)
        self._due_s: dict[LogId, float] = {}
        self._commands = FrameDecoder()
        self.frames_out = 0
        self.corrupted = 0
        """Frames sent with a flipped bit."""
        self.garbage_bytes = 0
        self.acks = 0

    # --- commands --------------------------------------------------------------------------

    def receive(self, data: bytes) -> bytes:
        """Commands from the driver; the ACK frames to send back."""
        out = b""
        for frame in self._commands.feed(data):
            if frame.msg_class != CMD_0:
                continue
            error = SBG_INVALID_PARAMETER
            if frame.msg_id == CommandId.OUTPUT_CONF:
                try:
                    conf = OutputConf.decode(frame)
                except FrameError:
                    pass
                else:
                    error = self._configure(conf)
            out += Ack(frame.msg_id, frame.msg_class, error).frame().encode()
            self.acks += 1
        return out

    def _configure(self, conf: OutputConf) -> int:
        try:
            log = LogId(conf.msg_id)
        except ValueError:
            return SBG_INVALID_PARAMETER
        if conf.msg_class != LOG_ECOM_0:
            return SBG_INVALID_PARAMETER
        if conf.port == self.config.port:
            if conf.rate is OutputRate.DISABLED:
                self.rates.pop(log, None)
            else:
                self.rates[log] = conf.rate
            self._due_s.pop(log, None)
        return 0

    # --- output ----------------------------------------------------------------------------

    def _period_s(self, rate: OutputRate) -> float:
        period = rate.period_s
        return period if period is not None else 1.0 / self.config.gnss_rate_hz

    def due(self, stamp_s: float) -> list[LogId]:
        """The logs due at `stamp_s` (each at most once per its period), in output order."""
        logs = []
        for log in OUTPUT_ORDER:
            rate = self.rates.get(log)
            if rate is None:
                continue
            next_s = self._due_s.get(log, -math.inf)
            if stamp_s + 1e-9 < next_s:
                continue
            period = self._period_s(rate)
            self._due_s[log] = max(next_s + period, stamp_s + period - 1e-6) \
                if math.isfinite(next_s) else stamp_s + period
            logs.append(log)
        return logs

    def output(self, pose: PoseSample, *, yaw_rate: float = 0.0, roll: float = 0.0,
               pitch: float = 0.0) -> bytes:
        """The bytes sent at `pose.stamp_s`: the logs due then, of the rear-axle pose
        `pose` (map frame, yaw ENU), turning at `yaw_rate` (rad/s, ENU) with `roll` and
        `pitch` (rad, base_link in ENU). Nothing during a dropout."""
        logs = self.due(pose.stamp_s)
        if self.dropout or not logs:
            return b""
        rtk = self.rtk if pose.rtk_fixed or self.rtk is RtkState.NONE else RtkState.FLOAT
        out = bytearray()
        for log in self.logs(pose, logs, yaw_rate=yaw_rate, roll=roll, pitch=pitch, rtk=rtk):
            out += self._garbled(log.encode())
        return bytes(out)

    def logs(self, pose: PoseSample, ids: list[LogId], *, yaw_rate: float, roll: float,
             pitch: float, rtk: RtkState) -> list[Log]:
        """The logs `ids` of one pose (see `output`)."""
        t_us = round(pose.stamp_s * 1e6) % DEVICE_CLOCK_WRAP_US
        r_enu = rotation_of_euler(roll, pitch, pose.yaw)
        r_ned = reframe_attitude(r_enu)
        omega = np.array([0.0, 0.0, yaw_rate])  # base_link, level turning
        lever_enu = r_enu @ self.lever_arm_m
        xy = np.array([[pose.x + lever_enu[0], pose.y + lever_enu[1]]])
        lon, lat = self.georef.to_lonlat(xy)
        altitude = self.config.altitude_m + lever_enu[2]
        v_enu = r_enu @ (np.array([pose.speed, 0.0, 0.0]) + np.cross(omega, self.lever_arm_m))
        v_ned = (float(v_enu[1]), float(v_enu[0]), float(-v_enu[2]))
        accel_flu = np.array([0.0, pose.speed * yaw_rate, 0.0]) + r_enu.T @ [0, 0, GRAVITY_MPS2]
        std = self.config.position_std_m[rtk]
        pos_type = {RtkState.FIXED: GnssPosType.RTK_INT, RtkState.FLOAT: GnssPosType.RTK_FLOAT,
                    RtkState.NONE: GnssPosType.SINGLE}[rtk]
        tow_ms = round(pose.stamp_s * 1000.0) % (7 * 86400 * 1000)
        yaw_ned_deg = math.degrees(euler_of_rotation(r_ned)[2]) % 360.0
        roll_ned, pitch_ned, yaw_ned = euler_of_rotation(r_ned)
        builders: dict[LogId, Callable[[], Log]] = {
            LogId.STATUS: lambda: Status(t_us, 0x7F, 0, 0x1F, 0x0F, 0, 0),
            LogId.UTC_TIME: lambda: utc_time(t_us, self.config.utc_zero_s + pose.stamp_s, tow_ms),
            LogId.IMU_SHORT: lambda: ImuShort.of(
                t_us, 0x3FF, tuple(FRD_FROM_FLU @ accel_flu), tuple(FRD_FROM_FLU @ omega), 35.0),
            LogId.GPS1_POS: lambda: Gps1Pos(
                t_us, GnssStatus.SOL_COMPUTED | pos_type << 6, tow_ms, float(lat[0]),
                float(lon[0]), altitude, self.config.undulation_m, std, std, 2.0 * std),
            LogId.GPS1_VEL: lambda: Gps1Vel(
                t_us, GnssStatus.SOL_COMPUTED | 2 << 6, tow_ms, *v_ned, 0.02, 0.02, 0.04,
                math.degrees(math.atan2(v_ned[1], v_ned[0])) % 360.0, 1.0),
            LogId.GPS1_HDT: lambda: Gps1Hdt(t_us, GnssStatus.SOL_COMPUTED | 1 << 6, tow_ms,
                                            yaw_ned_deg, 0.1, math.degrees(pitch_ned), 0.2),
            LogId.EKF_EULER: lambda: EkfEuler(t_us, roll_ned, pitch_ned, yaw_ned, 0.002, 0.002,
                                              0.004, self.solution_status, 0.0, 0.0),
            LogId.EKF_QUAT: lambda: EkfQuat(t_us, *quaternion_of_rotation(r_ned), 0.002, 0.002,
                                            0.004, self.solution_status, 0.0, 0.0),
            LogId.EKF_NAV: lambda: EkfNav(
                t_us, *v_ned, 0.02, 0.02, 0.04, float(lat[0]), float(lon[0]), altitude,
                self.config.undulation_m, std, std, 2.0 * std, self.solution_status),
        }
        return [builders[log]() for log in ids]

    def _garbled(self, frame: bytes) -> bytes:
        """`frame` as the line delivers it: maybe garbage before it, maybe a bit flipped."""
        self.frames_out += 1
        config, rng = self.config, self._rng
        prefix = b""
        if config.garbage_probability and rng.random() < config.garbage_probability:
            prefix = rng.integers(0, 256, int(rng.integers(1, 32)), dtype=np.uint8).tobytes()
            self.garbage_bytes += len(prefix)
        data_size = len(frame) - HEADER_SIZE - 3
        if data_size and config.corrupt_probability and rng.random() < config.corrupt_probability:
            flipped = bytearray(frame)
            flipped[HEADER_SIZE + int(rng.integers(data_size))] ^= 1 << int(rng.integers(8))
            frame = bytes(flipped)
            self.corrupted += 1
        return prefix + frame


class PtyEllipse:
    """An `EllipseEmulator` behind a pseudo-terminal reached at `path` (a symlink)."""

    def __init__(self, emulator: EllipseEmulator, path: Path) -> None:
        self.emulator = emulator
        self.path = Path(path)
        self._master: int | None = None
        self._slave: int | None = None
        self._lock = threading.Lock()
        self.dropped_bytes = 0
        """Bytes not written because nobody read them (the terminal's buffer was full)."""
        self.plug()

    @property
    def present(self) -> bool:
        return self._master is not None

    def plug(self) -> None:
        """A new pseudo-terminal at `path` (the device plugged in again)."""
        with self._lock:
            self._close()
            master, slave = pty.openpty()
            tty.setraw(slave, termios.TCSANOW)  # no echo, no line discipline: a raw line
            os.set_blocking(master, False)
            tmp = self.path.with_name(self.path.name + ".new")
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
            tmp.symlink_to(os.ttyname(slave))
            tmp.replace(self.path)
            self._master, self._slave = master, slave

    def unplug(self) -> None:
        """The device is unplugged: the terminal closes and `path` disappears."""
        with self._lock:
            self._close()
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()

    def _close(self) -> None:
        for fd in (self._master, self._slave):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._master = self._slave = None

    def step(self, pose: PoseSample, *, yaw_rate: float = 0.0, roll: float = 0.0,
             pitch: float = 0.0) -> int:
        """One instant: answer the commands received, then write the logs due at
        `pose.stamp_s` (`EllipseEmulator.output`); the bytes written."""
        with self._lock:
            if self._master is None:
                return 0
            self._write(self.emulator.receive(self._read()))
            return self._write(self.emulator.output(pose, yaw_rate=yaw_rate, roll=roll,
                                                    pitch=pitch))

    def _read(self) -> bytes:
        try:
            return os.read(self._master, 4096)
        except BlockingIOError:
            return b""
        except OSError as exc:  # EIO: no reader has the terminal open
            if exc.errno != errno.EIO:
                raise
            return b""

    def _write(self, data: bytes) -> int:
        written = 0
        while written < len(data):
            try:
                written += os.write(self._master, data[written:])
            except (BlockingIOError, OSError):
                self.dropped_bytes += len(data) - written
                break
        return written

    def stream(self, trajectory: Callable[[float], tuple[PoseSample, float]], *,
               period_s: float = 0.005) -> Streamer:
        """Run `trajectory(t) -> (pose, yaw_rate)` from a thread in real time, one step
        every `period_s` (the Ellipse's 200 Hz main loop by default); t from 0 s."""
        return Streamer(self, trajectory, period_s)


class Streamer:
    """A thread stepping a `PtyEllipse` along a trajectory in real time; `stop()` ends it."""

    def __init__(self, device: PtyEllipse,
                 trajectory: Callable[[float], tuple[PoseSample, float]],
                 period_s: float) -> None:
        self._device, self._trajectory, self._period_s = device, trajectory, period_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="ellipse-emulator", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        start = time.monotonic()
        k = 0
        while not self._stop.is_set():
            pose, yaw_rate = self._trajectory(k * self._period_s)
            self._device.step(pose, yaw_rate=yaw_rate)
            k += 1
            self._stop.wait(max(0.0, start + k * self._period_s - time.monotonic()))

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()


@dataclass(frozen=True)
class Arc:
    """A constant-curvature drive of the rear-axle centre in `map` (a straight line when
    `yaw_rate` is 0): the trajectory tests and benches feed the emulator."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    """At t = 0, rad ENU."""
    speed: float = 1.0
    """m/s along the body."""
    yaw_rate: float = 0.0
    """rad/s, ENU."""
    rtk_fixed: bool = True

    def __call__(self, t: float) -> tuple[PoseSample, float]:
        """(pose at t, yaw rate)."""
        yaw = self.yaw + self.yaw_rate * t
        if abs(self.yaw_rate) < 1e-12:
            x = self.x + self.speed * t * math.cos(self.yaw)
            y = self.y + self.speed * t * math.sin(self.yaw)
        else:
            radius = self.speed / self.yaw_rate
            x = self.x + radius * (math.sin(yaw) - math.sin(self.yaw))
            y = self.y - radius * (math.cos(yaw) - math.cos(self.yaw))
        pose = PoseSample(x=x, y=y, yaw=math.remainder(yaw, 2.0 * math.pi), speed=self.speed,
                          stamp_s=t, rtk_fixed=self.rtk_fixed)
        return pose, self.yaw_rate
