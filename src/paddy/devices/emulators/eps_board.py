"""An emulated EPS control board on a python-can bus (the EPS message set of
`paddy.devices.eps.protocol`).

It takes EPS_CMD frames (rejecting those with a wrong counter or checksum, counted by reason
and flagged in the next status as `BAD_COMMAND`), steers the front-wheel angle toward the
target at the commanded rate, capped by the machine's `eps.steer_rate_rad_s` and clamped to
`tractor.max_steer_rad`, and sends EPS_STATUS every `1 / status_rate_hz` with the angle, the
wheel-angle sensor voltage of that angle (`wheel_angle_sensor.volts_at`) and a motor current.
Without a valid command for `command_timeout_s` it drops to DISABLED with the
`COMMAND_TIMEOUT` fault. Tests inject faults: a sensor voltage (out of range -> FAULT), an
over-current or over-temperature (FAULT), and silence (bus-off: it neither sends nor hears).

Time is the emulator's own: `advance(dt_s)` reads the bus, moves the wheels and sends what is
due, so a simulator steps it with the plant (and may set the measured angle from its own
plant, `set_angle`); `start()` instead runs it in real time on a thread.
"""

from __future__ import annotations

import collections
import math
import threading
import time
from dataclasses import dataclass, field

import can

from paddy.devices.eps.protocol import (
    EpsCommand,
    EpsFault,
    EpsProtocol,
    EpsState,
    EpsStatus,
    Reject,
    RejectedFrameError,
)
from paddy.errors import ConfigError, require_numbers
from paddy.machine import Machine

LATCHED_FAULTS = EpsFault.SENSOR_RANGE | EpsFault.OVER_CURRENT | EpsFault.OVER_TEMPERATURE
"""Faults that put the board in FAULT (motor free) while present."""


@dataclass(frozen=True, kw_only=True)
class EpsBoardConfig:
    status_rate_hz: float = field(default=50.0, metadata={"range": (1.0, 200.0)})
    """EPS_STATUS rate, Hz."""
    command_timeout_s: float = field(default=0.25, metadata={"range": (0.01, 5.0)})
    """No valid EPS_CMD for this long: DISABLED with COMMAND_TIMEOUT."""
    sensor_min_v: float = field(default=0.1, metadata={"range": (0.0, 2.5)})
    """The board's own sensor check: below this voltage, V, SENSOR_RANGE."""
    sensor_max_v: float = field(default=4.9, metadata={"range": (2.5, 5.0)})
    """Above this voltage, V, SENSOR_RANGE."""
    idle_current_a: float = field(default=0.3, metadata={"range": (0.0, 7.0)})
    """Motor current while enabled and still, A."""
    full_rate_current_a: float = field(default=5.0, metadata={"range": (0.0, 7.0)})
    """Motor current while steering at the full rate, A."""
    step_s: float = field(default=0.002, metadata={"range": (1e-4, 0.05)})
    """Real-time mode (`start`): seconds between two steps."""

    def __post_init__(self) -> None:
        require_numbers(self, "eps board", positive=("status_rate_hz", "command_timeout_s",
                                                     "step_s"),
                        non_negative=("idle_current_a", "full_rate_current_a"))
        if not self.sensor_min_v < self.sensor_max_v:
            raise ConfigError(f"eps board sensor_min_v {self.sensor_min_v} must lie below "
                              f"sensor_max_v {self.sensor_max_v}")


class EpsBoard:
    """The board; `bus` is its end of the CAN bus (the caller opens and closes it)."""

    def __init__(
        self, bus: can.BusABC, machine: Machine, *, config: EpsBoardConfig | None = None,
        protocol: EpsProtocol | None = None, angle_rad: float = 0.0,
    ) -> None:
        self.bus, self.machine = bus, machine
        self.config = config or EpsBoardConfig()
        self.protocol = protocol or EpsProtocol()
        bus.set_filters(self.protocol.command.can_filters)
        self.now_s = 0.0
        """Emulated time, s."""
        self.angle_rad = angle_rad
        """Front-wheel angle, rad, positive left."""
        self.command: EpsCommand | None = None
        """The last valid command."""
        self.commands = 0
        """Valid commands taken."""
        self.rejected: collections.Counter[Reject] = collections.Counter()
        """Command frames rejected, by reason."""
        self.sent = 0
        """Status frames sent."""
        self.sensor_volts_override: float | None = None
        """Injected sensor voltage (V) instead of the angle's."""
        self.injected = EpsFault.NONE
        """Injected OVER_CURRENT / OVER_TEMPERATURE."""
        self.silent = False
        """Bus-off: neither sends nor hears."""
        self._command_s = -math.inf
        self._next_status_s = 0.0
        self._rate_rad_s = 0.0
        self._bad_command = False
        self._timed_out = False
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    # -- the plant side --------------------------------------------------------------------

    def set_angle(self, angle_rad: float) -> None:
        """The plant's wheel angle (rad) replaces the board's own."""
        with self._lock:
            self.angle_rad = angle_rad

    @property
    def target_rad(self) -> float | None:
        """The angle the board steers to while ACTIVE (clamped), None while not steering."""
        with self._lock:
            return self._target() if self._state() is EpsState.ACTIVE else None

    @property
    def state(self) -> EpsState:
        with self._lock:
            return self._state()

    @property
    def faults(self) -> EpsFault:
        with self._lock:
            return self._faults()

    def inject(
        self, *, sensor_volts: float | None = None, faults: EpsFault = EpsFault.NONE,
        silent: bool = False,
    ) -> None:
        """Set the injected faults (all of them: call with no arguments to clear)."""
        with self._lock:
            self.sensor_volts_override, self.injected, self.silent = sensor_volts, faults, silent

    # -- time ----------------------------------------------------------------------------

    def advance(self, dt_s: float) -> None:
        """Step `dt_s` seconds: take the commands received, steer, send the status if due."""
        with self._lock:
            self._receive()
            self.now_s += dt_s
            self._steer(dt_s)
            if self.now_s + 1e-9 >= self._next_status_s:
                self._next_status_s = max(self._next_status_s + 1.0 / self.config.status_rate_hz,
                                          self.now_s)
                self._send_status()

    def start(self) -> None:
        """Run in real time on a thread until `stop()`."""
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="eps-board", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.wait(self.config.step_s):
            now = time.monotonic()
            self.advance(now - last)
            last = now

    # -- the board -------------------------------------------------------------------------

    def _receive(self) -> None:
        while (frame := self.bus.recv(0.0)) is not None:
            if self.silent:
                continue
            try:
                command = self.protocol.decode_command(frame)
            except RejectedFrameError as exc:
                if exc.reason is not Reject.SYNC:
                    self.rejected[exc.reason] += 1
                    self._bad_command = True
                continue
            self.command, self._command_s = command, self.now_s
            self.commands += 1

    def _sensor_volts(self) -> float:
        if self.sensor_volts_override is not None:
            return self.sensor_volts_override
        return min(max(self.machine.wheel_angle_sensor.volts_at(self.angle_rad), 0.0), 5.0)

    def _faults(self) -> EpsFault:
        faults = self.injected
        volts = self._sensor_volts()
        if not self.config.sensor_min_v <= volts <= self.config.sensor_max_v:
            faults |= EpsFault.SENSOR_RANGE
        if self._timed_out:
            faults |= EpsFault.COMMAND_TIMEOUT
        if self._bad_command:
            faults |= EpsFault.BAD_COMMAND
        return faults

    def _state(self) -> EpsState:
        if self._faults() & LATCHED_FAULTS:
            return EpsState.FAULT
        if self.command is None or self._timed_out:
            return EpsState.DISABLED
        return EpsState.ACTIVE if self.command.enable else EpsState.READY

    def _target(self) -> float:
        limit = self.machine.tractor.max_steer_rad
        assert self.command is not None
        return min(max(self.command.angle_rad, -limit), limit)

    def _steer(self, dt_s: float) -> None:
        self._timed_out = self.command is not None and (
            self.now_s - self._command_s > self.config.command_timeout_s
        )
        self._rate_rad_s = 0.0
        if self._state() is not EpsState.ACTIVE or dt_s <= 0.0:
            return
        assert self.command is not None
        rate = min(self.command.max_rate_rad_s, self.machine.eps.steer_rate_rad_s)
        error = self._target() - self.angle_rad
        step = min(abs(error), rate * dt_s)
        self.angle_rad += math.copysign(step, error)
        self._rate_rad_s = step / dt_s

    def _motor_current_a(self, state: EpsState) -> float:
        if state is not EpsState.ACTIVE:
            return 0.0
        full = self.machine.eps.steer_rate_rad_s
        return self.config.idle_current_a + (
            self.config.full_rate_current_a - self.config.idle_current_a
        ) * min(self._rate_rad_s / full, 1.0)

    def _send_status(self) -> None:
        if self.silent:
            return
        state = self._state()
        status = EpsStatus(
            state=state, angle_rad=self.angle_rad, sensor_volts=self._sensor_volts(),
            motor_current_a=self._motor_current_a(state), faults=self._faults(),
        )
        self.bus.send(self.protocol.encode_status(status))
        self.sent += 1
        self._bad_command = False
