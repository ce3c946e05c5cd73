"""The host's side of the EPS: from a steering request (or none: the safe state) to the EPS_CMD
it sends each period, and from the board's EPS_STATUS to the front-wheel angle and the reasons
for the safe state.

The limits are the machine's (`paddy.machine`): targets are clamped to
`tractor.max_steer_rad`, the rate limit sent is `eps.steer_rate_rad_s`, and the wheel angle is
read from the sensor voltage through `wheel_angle_sensor`; a voltage outside
`sensor_min_v..sensor_max_v` is a sensor fault and yields no angle.

The safe state is one of two, as configured: HOLD keeps commanding the last target angle with
the EPS enabled (disabled when there was none yet); RELEASE disables the EPS, so the hydrostatic
steering is the driver's again. It applies while the request is missing (no command yet, stale
or latched: `paddy.devices.watchdog`), asks for it (`safe_stop`), the board's status is stale
(older than `status_timeout_periods` of its period), the board reports a fault, or the sensor
is out of range.
"""

from __future__ import annotations

import collections
import enum
import math
from dataclasses import dataclass, field

import can

from paddy.devices.eps.protocol import (
    MAX_STANDARD_ID,
    EpsCommand,
    EpsProtocol,
    EpsState,
    EpsStatus,
    Reject,
    RejectedFrameError,
    fault_names,
)
from paddy.errors import ConfigError, require_numbers
from paddy.machine import Machine


class SafeState(enum.Enum):
    HOLD = "hold"
    """Keep steering to the last target angle."""
    RELEASE = "release"
    """Disable the EPS: the hydrostatic steering is the driver's."""


@dataclass(frozen=True, kw_only=True)
class EpsConfig:
    dbc_file: str = field(default="", metadata={"read_only": True})
    """DBC file with EPS_CMD and EPS_STATUS; empty: the packaged paddy/data/eps.dbc."""
    command_id: int | None = field(default=None, metadata={"read_only": True})
    """11-bit CAN id of EPS_CMD; None (-1): the DBC's."""
    status_id: int | None = field(default=None, metadata={"read_only": True})
    """11-bit CAN id of EPS_STATUS; None (-1): the DBC's."""
    status_rate_hz: float = field(default=50.0, metadata={"range": (1.0, 200.0)})
    """The board's EPS_STATUS rate, Hz."""
    status_timeout_periods: float = field(default=3.0, metadata={"range": (1.0, 50.0)})
    """EPS_STATUS older than this many of its periods is stale: reported, safe state."""
    safe_state: SafeState = SafeState.HOLD
    """What the steering does in the safe state: hold (the last angle) or release."""
    sensor_min_v: float = field(default=0.1, metadata={"range": (0.0, 2.5)})
    """Lowest plausible wheel-angle sensor voltage, V; below: sensor fault."""
    sensor_max_v: float = field(default=4.9, metadata={"range": (2.5, 5.0)})
    """Highest plausible wheel-angle sensor voltage, V; above: sensor fault."""

    def __post_init__(self) -> None:
        require_numbers(self, "eps", positive=("status_rate_hz", "status_timeout_periods"))
        if not self.sensor_min_v < self.sensor_max_v:
            raise ConfigError(f"eps sensor_min_v {self.sensor_min_v} must lie below "
                              f"sensor_max_v {self.sensor_max_v}")
        for name in ("command_id", "status_id"):
            frame_id = getattr(self, name)
            if frame_id is not None and not 0 <= frame_id <= MAX_STANDARD_ID:
                raise ConfigError(f"eps {name} must be an 11-bit id (0..0x7ff), got {frame_id}")
        if self.command_id is not None and self.command_id == self.status_id:
            raise ConfigError(f"eps command_id and status_id are both {self.command_id:#x}")

    @property
    def status_timeout_s(self) -> float:
        return self.status_timeout_periods / self.status_rate_hz

    def protocol(self) -> EpsProtocol:
        """The message set these settings name."""
        return EpsProtocol(dbc_file=self.dbc_file or None, command_id=self.command_id,
                           status_id=self.status_id)


@dataclass(frozen=True, kw_only=True)
class SteeringRequest:
    """What the vehicle command asks of the steering."""

    angle_rad: float
    """Front-wheel angle, rad, positive left; NaN: hold the last one."""
    safe_stop: bool = False
    """The sender is in its safe state: so is the steering."""


class EpsSteering:
    """One EPS on the host: `command(request, now)` is the EPS_CMD to send this period,
    `receive(frame, now)` takes the board's frames in."""

    def __init__(self, config: EpsConfig, machine: Machine) -> None:
        self.config, self.machine = config, machine
        self.protocol = config.protocol()
        self.rejected: collections.Counter[Reject] = collections.Counter()
        """Received status frames that yielded nothing, by reason (but the SYNC of a start)."""
        self.ignored = 0
        """Received frames on other ids (the bus filter should keep them away)."""
        self.status: EpsStatus | None = None
        """The last accepted board status."""
        self._status_s = -math.inf
        self._target_rad: float | None = None

    @property
    def target_rad(self) -> float | None:
        """The last target front-wheel angle (rad, clamped), None before the first."""
        return self._target_rad

    def receive(self, frame: can.Message, now_s: float) -> EpsStatus | None:
        """Take one received frame at `now_s`: the board's status when it is a good EPS_STATUS,
        else None (a rejected one counted by reason in `rejected`)."""
        if frame.arbitration_id != self.protocol.status.frame_id or frame.is_extended_id:
            self.ignored += 1
            return None
        try:
            status = self.protocol.decode_status(frame)
        except RejectedFrameError as exc:
            if exc.reason is not Reject.SYNC:  # a start, not a fault
                self.rejected[exc.reason] += 1
            return None
        self.status, self._status_s = status, now_s
        return status

    def resync(self) -> None:
        """After a reconnect: the board's counter sequence starts afresh."""
        self.protocol.status.resync()

    def status_age_s(self, now_s: float) -> float:
        """Seconds since the last good status (inf before the first)."""
        return now_s - self._status_s

    def status_stale(self, now_s: float) -> bool:
        return self.status_age_s(now_s) > self.config.status_timeout_s

    def sensor_ok(self, volts: float) -> bool:
        return self.config.sensor_min_v <= volts <= self.config.sensor_max_v

    def wheel_angle_rad(self, now_s: float) -> float | None:
        """The front-wheel angle (rad, positive left) from the last status's sensor voltage
        through the machine's calibration; None while the status is stale or the voltage is
        out of range."""
        if self.status is None or self.status_stale(now_s):
            return None
        if not self.sensor_ok(self.status.sensor_volts):
            return None
        return self.machine.wheel_angle_sensor.angle_rad(self.status.sensor_volts)

    def device_faults(self, now_s: float) -> list[str]:
        """What is wrong with the board now: no status yet or a stale one, a fault it reports,
        a sensor voltage out of range (empty: nothing). Each reason stays the same text while
        it lasts, so a change of the list is a change of the faults."""
        if self.status is None:
            return ["no board status yet"]
        if self.status_stale(now_s):
            return [f"board status stale (none for {1e3 * self.config.status_timeout_s:.0f} ms)"]
        reasons = []
        if self.status.state is EpsState.FAULT:
            reasons.append("board fault: " + (", ".join(fault_names(self.status.faults))
                                              or "unspecified"))
        volts = self.status.sensor_volts
        if volts < self.config.sensor_min_v:
            reasons.append(f"sensor voltage below {self.config.sensor_min_v:g} V")
        elif volts > self.config.sensor_max_v:
            reasons.append(f"sensor voltage above {self.config.sensor_max_v:g} V")
        return reasons

    def faults(self, request: SteeringRequest | None, now_s: float) -> list[str]:
        """Why the steering is in its safe state now (empty: it is not)."""
        reasons = self.device_faults(now_s)
        if request is None:
            reasons.insert(0, "no fresh command")
        elif request.safe_stop:
            reasons.insert(0, "safe stop requested")
        return reasons

    def command(self, request: SteeringRequest | None, now_s: float) -> EpsCommand:
        """The EPS_CMD for this period: the request's angle (clamped to the steering limit;
        NaN holds the last), or the safe state while `faults` gives any reason."""
        safe = bool(self.faults(request, now_s))
        if not safe and request is not None and math.isfinite(request.angle_rad):
            limit = self.machine.tractor.max_steer_rad
            self._target_rad = min(max(request.angle_rad, -limit), limit)
        rate = self.machine.eps.steer_rate_rad_s
        release = safe and self.config.safe_state is SafeState.RELEASE
        if self._target_rad is not None and not release:
            return EpsCommand(enable=True, angle_rad=self._target_rad, max_rate_rad_s=rate)
        resting = self.wheel_angle_rad(now_s)
        return EpsCommand(enable=False, angle_rad=resting if resting is not None else 0.0,
                          max_rate_rad_s=rate)

    def command_frame(self, request: SteeringRequest | None, now_s: float) -> can.Message:
        """`command` as the frame to send."""
        return self.protocol.encode_command(self.command(request, now_s))
