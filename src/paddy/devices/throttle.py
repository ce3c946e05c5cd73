"""The hand throttle, pulled by the MX-106R through its steel cable (SPEC "Throttle").

Throttle 0..1 maps to the servo's goal position through the machine description
(`machine.throttle.position_rad`, idle and full-throttle positions calibrated there, never
copied here); the servo's own position limits are set to that travel as a backstop. The
safe state is the idle position. `ThrottleDriver` keeps the servo's connection
(`paddy.devices.link.DeviceLink`: reopened by itself after the adapter vanishes or after
`lost_after` exchanges in a row failed) and runs one cycle per call: the goal written, the
state read back as a `ThrottleReading`. On Protocol 2.0 the servo's bus watchdog (DEVICES.md
3.5) stops it if the driver goes silent.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from paddy.devices.dynamixel.client import (
    BusConfig,
    ExchangeCounts,
    PortLostError,
    ServoClient,
    ServoError,
    ServoState,
)
from paddy.devices.dynamixel.control_table import (
    POSITION_LIMITS,
    RAD_PER_TICK,
    STALL_TORQUE_NM,
    TICKS_PER_REV,
    ticks,
)
from paddy.devices.dynamixel.packet import Protocol
from paddy.devices.link import DeviceLink
from paddy.errors import ConfigError, DeviceError
from paddy.machine import Throttle

WATCHDOG_UNIT_MS = 20


@dataclass(frozen=True, kw_only=True)
class ThrottleConfig:
    bus: BusConfig = field(default_factory=BusConfig)
    retry_s: float = field(default=1.0, metadata={"range": (0.05, 30.0)})
    """While the servo is down, try to reopen it this often, s."""
    lost_after: int = field(default=3, metadata={"range": (1, 100)})
    """Exchanges in a row without a good reply after which the servo counts as lost (the
    port is reopened and the servo pinged again)."""
    bus_watchdog_ms: int = field(default=200, metadata={"range": (0, 2540)})
    """Protocol 2.0 only: the servo stops by itself when no instruction came for this long,
    ms, a multiple of 20 (0 = off). Must exceed the driver's write period."""

    def __post_init__(self) -> None:
        if self.bus_watchdog_ms % WATCHDOG_UNIT_MS or not 0 <= self.bus_watchdog_ms <= 2540:
            raise ConfigError(
                f"bus_watchdog_ms must be a multiple of 20 in 0..2540, got {self.bus_watchdog_ms}")
        if not self.retry_s > 0.0 or self.lost_after < 1:
            raise ConfigError(
                f"retry_s must be > 0 and lost_after >= 1, got {self.retry_s}, {self.lost_after}")


@dataclass(frozen=True)
class ThrottleReading:
    """What the servo said, as a throttle."""

    throttle: float
    """Throttle 0..1 of the present position (`machine.throttle.throttle_at`)."""
    servo: ServoState

    @property
    def effort_nm(self) -> float:
        """Estimated output torque: the load fraction times the stall torque (8.4 N m)."""
        return self.servo.load * STALL_TORQUE_NM


class ThrottleServo:
    """The throttle on one opened servo: travel limits, goal positions, readings."""

    def __init__(self, client: ServoClient, throttle: Throttle) -> None:
        self.client = client
        self.throttle = throttle
        low = min(throttle.idle_rad, throttle.full_rad) / RAD_PER_TICK
        high = max(throttle.idle_rad, throttle.full_rad) / RAD_PER_TICK
        self.limits_ticks = (max(math.floor(low), 0), min(math.ceil(high), TICKS_PER_REV - 1))
        """The servo's goal-position limits: the throttle's travel, rounded outward."""

    def start(self, bus_watchdog_ms: int) -> None:
        """Make the servo ready: bus watchdog cleared, travel limits set (torque off only
        when they must change), goal at idle, torque on, bus watchdog armed (P2)."""
        p2 = self.client.protocol is Protocol.TWO
        if p2:
            self.client.write("bus_watchdog", 0)  # clears a fired watchdog's lock on goals
        names = POSITION_LIMITS[self.client.protocol]
        present = self.client.read(*names)
        if (present[names[0]], present[names[1]]) != self.limits_ticks:
            self.client.write("torque_enable", 0)
            for name, value in zip(names, self.limits_ticks, strict=True):
                self.client.write(name, value)
        self.command(None)
        self.client.write("torque_enable", 1)
        if p2 and bus_watchdog_ms:
            self.client.write("bus_watchdog", bus_watchdog_ms // WATCHDOG_UNIT_MS)

    def goal_rad(self, throttle: float | None) -> float:
        """Servo position for a throttle 0..1 (clamped); idle for None or a non-number."""
        if throttle is None or not math.isfinite(throttle):
            return self.throttle.idle_rad
        return self.throttle.position_rad(throttle)

    def command(self, throttle: float | None) -> None:
        """Write the goal position of `throttle` (None: idle, the safe state)."""
        low, high = self.limits_ticks
        goal = min(max(ticks(self.goal_rad(throttle)), low), high)
        self.client.write("goal_position", goal)

    def read(self) -> ThrottleReading:
        state = self.client.read_state()
        return ThrottleReading(self.throttle.throttle_at(state.position_rad), state)

    def close(self) -> None:
        self.client.close()


class ThrottleDriver:
    """The throttle servo's connection and its cycle: `step(throttle)` commands and reads."""

    def __init__(self, config: ThrottleConfig, throttle: Throttle, *,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.config = config
        self.throttle = throttle
        self.link: DeviceLink[ThrottleServo] = DeviceLink(
            self._open, ThrottleServo.close, retry_s=config.retry_s,
            errors=(DeviceError, OSError), clock=clock)
        self.reading: ThrottleReading | None = None
        """The last good reading (None before one, and while the servo is down)."""
        self.error = ""
        """The last failed exchange, one line ('' after a good cycle)."""
        self.counts = ExchangeCounts()
        """Exchanges with the servo and their failures, over every connection."""
        self.failed_cycles = 0
        self._in_row = 0

    def _open(self) -> ThrottleServo:
        client = ServoClient(self.config.bus, counts=self.counts)
        client.open()
        servo = ThrottleServo(client, self.throttle)
        try:
            servo.start(self.config.bus_watchdog_ms)
        except DeviceError:
            client.close()
            raise
        return servo

    def step(self, throttle: float | None) -> ThrottleReading | None:
        """Command `throttle` (None: idle) and read the servo back; None while it is down or
        when this cycle failed (`error` says why)."""
        servo = self.link.port()
        if servo is None:
            self.reading = None
            return None
        try:
            servo.command(throttle)
            reading = servo.read()
        except PortLostError as exc:
            return self._failed(str(exc), lost=True)
        except ServoError as exc:
            self._in_row += 1
            return self._failed(str(exc), lost=self._in_row >= self.config.lost_after)
        self._in_row, self.error, self.reading = 0, "", reading
        return reading

    def _failed(self, reason: str, *, lost: bool) -> None:
        self.failed_cycles += 1
        self.error = reason
        if lost:
            self._in_row = 0
            self.reading = None
            self.link.lost(reason)

    def close(self) -> None:
        self.link.close()
