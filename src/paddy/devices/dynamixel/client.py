"""An MX-106 on an RS-485 bus through `dynamixel-sdk` (DEVICES.md 3.6), Protocol 1.0 or 2.0.

The SDK's PortHandler (pyserial on a device path: a U2D2, a COM port in RS-485 mode, or a
pseudo-terminal) and PacketHandler carry the packets. What they return is judged here: a
missing, corrupt or short reply and every refusal in the status's error byte becomes a
`ServoError` with a one-line reason, counted in `ExchangeCounts`; a failing port (the adapter
unplugged) becomes `PortLostError`; nothing the SDK or pyserial raises gets past. A value is only
ever returned from a reply that arrived whole and passed its checksum/CRC.
"""

from __future__ import annotations

import math
import termios
from dataclasses import dataclass, field
from typing import Any

import dynamixel_sdk as sdk

from paddy.devices.dynamixel.control_table import (
    RAD_PER_TICK,
    STALL_CURRENT_A,
    TABLES,
    ControlTable,
)
from paddy.devices.dynamixel.faults import (
    ALERT,
    P1_HARDWARE_MASK,
    HardwareError,
    names,
    packet_error,
)
from paddy.devices.dynamixel.packet import Protocol
from paddy.errors import ConfigError, DeviceError

BAUDS_BPS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600,
             1000000, 1152000, 2000000, 2500000, 3000000, 3500000, 4000000)
"""Rates the SDK's PortHandler accepts (it refuses others, e.g. the servo's 4.5 Mbps)."""
RPM_TO_RAD_S = 2.0 * math.pi / 60.0
PORT_ERRORS = (OSError, termios.error)
"""What a vanished port raises inside pyserial: SerialException (an OSError), or termios's
own error from flushing a hung-up pty."""

STATE = ("torque_enable", "present_temperature", "moving")
"""Registers whose span one READ per cycle covers: with the others between them, the whole
state (P1: addresses 24..46, 23 bytes; P2: 64..146, 83 bytes, Hardware Error Status and the
bus watchdog included)."""


@dataclass(frozen=True, kw_only=True)
class BusConfig:
    """Where the servo is and how to talk to it."""

    port: str = "/dev/ttyUSB0"
    """Serial device of the RS-485 adapter (a stable /dev/serial/by-id/ path is best)."""
    baud_bps: int = field(default=57600, metadata={"range": (9600, 4000000)})
    """Bus rate, bps; one the SDK accepts. Factory default 57600 in both protocols."""
    servo_id: int = field(default=1, metadata={"range": (0, 252)})
    """The servo's ID (factory default 1)."""
    protocol: int = field(default=1, metadata={"range": (1, 2)})
    """1 = Protocol 1.0 (MX-106R as shipped, model 320), 2 = Protocol 2.0 (MX-106(2.0), 321)."""
    reply_timeout_ms: float = field(default=10.0, metadata={"range": (1.0, 200.0)})
    """Wait for a status packet beyond its transmission time, ms (the SDK's fixed 34 ms
    allows for a 16 ms FTDI latency timer twice; set the adapter's to 1 ms and this low)."""

    def __post_init__(self) -> None:
        if self.baud_bps not in BAUDS_BPS:
            raise ConfigError(f"baud_bps {self.baud_bps} is not one of {BAUDS_BPS}")
        if self.protocol not in (1, 2):
            raise ConfigError(f"protocol must be 1 or 2, got {self.protocol!r}")
        if not 0 <= self.servo_id <= 252:
            raise ConfigError(f"servo_id must be 0..252, got {self.servo_id}")
        if not self.port:
            raise ConfigError("port must name a serial device")
        if not 1.0 <= self.reply_timeout_ms <= 200.0:
            raise ConfigError(f"reply_timeout_ms must be 1..200, got {self.reply_timeout_ms}")


class ServoError(DeviceError):
    """One exchange failed: no reply, a corrupt reply, or the servo refused the instruction.

    `kind` is 'timeout', 'corrupt', 'refused' or 'model'.
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class PortLostError(DeviceError):
    """The serial port cannot be opened or failed (adapter unplugged, pty gone)."""


@dataclass
class ExchangeCounts:
    exchanges: int = 0
    timeouts: int = 0
    corrupt: int = 0
    refused: int = 0
    port_errors: int = 0


@dataclass(frozen=True)
class ServoState:
    """One reading of the servo (P1 units converted; CCW positive)."""

    position_rad: float
    """Present position, rad on 0..2 pi (4096 ticks a turn)."""
    goal_rad: float
    velocity_rad_s: float
    load: float
    """Signed fraction of the stall torque: P1 Present Load, P2 Present Current / stall
    current (an estimate)."""
    voltage_v: float
    temperature_c: float
    moving: bool
    torque_on: bool
    hardware_errors: HardwareError
    watchdog_fired: bool
    """P2 bus watchdog went off (register 98 = -1): goal writes refused until cleared."""

    @property
    def errors(self) -> str:
        return names(self.hardware_errors)


_COMM = {
    sdk.COMM_RX_TIMEOUT: ("timeout", "no reply"),
    sdk.COMM_RX_CORRUPT: ("corrupt", "corrupt or truncated reply"),
    sdk.COMM_RX_FAIL: ("corrupt", "reply not received"),
    sdk.COMM_TX_FAIL: ("port", "instruction not sent whole"),
    sdk.COMM_TX_ERROR: ("port", "instruction malformed"),
    sdk.COMM_PORT_BUSY: ("port", "port busy"),
    sdk.COMM_NOT_AVAILABLE: ("refused", "instruction not available"),
}


class _Port(sdk.PortHandler):  # type: ignore[misc]
    """The SDK's port with the reply allowance as a setting instead of its fixed 34 ms."""

    def __init__(self, path: str, reply_timeout_ms: float) -> None:
        super().__init__(path)
        self.reply_timeout_ms = reply_timeout_ms

    def setPacketTimeout(self, packet_length: int) -> None:  # noqa: N802 (the SDK's name)
        self.packet_start_time = self.getCurrentTime()
        self.packet_timeout = self.tx_time_per_byte * packet_length + self.reply_timeout_ms


class ServoClient:
    """One MX-106 with ID `config.servo_id` on the bus at `config.port`."""

    def __init__(self, config: BusConfig, *, counts: ExchangeCounts | None = None) -> None:
        self.config = config
        self.protocol = Protocol(config.protocol)
        self.table: ControlTable = TABLES[self.protocol]
        self.counts = counts if counts is not None else ExchangeCounts()
        self.hardware_errors = HardwareError(0)
        """Hardware faults the last reply reported (P1 error byte; P2 Alert, then register 70)."""
        self._port = _Port(config.port, config.reply_timeout_ms)
        self._packets = sdk.PacketHandler(float(config.protocol))

    def open(self) -> None:
        """Open the port and check that the servo answers as an MX-106 of this protocol."""
        try:
            if not self._port.setBaudRate(self.config.baud_bps):  # opens the port at it
                raise PortLostError(f"{self.config.port}: cannot set {self.config.baud_bps} bps")
        except PORT_ERRORS as exc:
            raise PortLostError(f"{self.config.port}: {exc}") from None
        try:
            model = self.ping()
        except DeviceError:
            self.close()
            raise
        if model != self.table.model_number:
            self.close()
            raise ServoError(
                "model", f"servo {self.config.servo_id} is model {model}, expected MX-106 "
                f"{self.table.model_number} (Protocol {self.protocol.value})")

    def close(self) -> None:
        if self._port.is_open:
            try:
                self._port.closePort()
            except PORT_ERRORS:
                self._port.is_open = False

    def ping(self) -> int:
        """The model number the servo reports."""
        model, _ = self._exchange("ping", self._packets.ping, self._port, self.config.servo_id)
        return int(model)

    def read(self, *register_names: str) -> dict[str, int]:
        """The named registers, read in one READ covering them all."""
        start, length = self.table.span(register_names)
        data = self._read(start, length, ",".join(register_names))
        return {
            name: self.table[name].decode(data[self.table[name].address - start :])
            for name in register_names
        }

    def write(self, name: str, value: int) -> None:
        register = self.table[name]
        data = list(register.encode(value))
        self._exchange(f"write {name}={value}", self._packets.writeTxRx, self._port,
                       self.config.servo_id, register.address, register.size, data)

    def reboot(self) -> None:
        """Protocol 2.0 REBOOT: clears a latched hardware error (torque comes back off)."""
        self._exchange("reboot", self._packets.reboot, self._port, self.config.servo_id)

    def read_state(self) -> ServoState:
        """Position, speed, load, voltage, temperature, moving and faults in one READ."""
        start, length = self.table.span(STATE)
        data = self._read(start, length, "state")
        value = {n: r.decode(data[r.address - start :]) for n, r in self.table.registers.items()
                 if start <= r.address and r.address + r.size <= start + length}
        if self.protocol is Protocol.ONE:
            velocity_rpm = _sign_magnitude(value["present_speed"]) * 0.114
            load = _sign_magnitude(value["present_load"]) * 0.001
            voltage = value["present_voltage"] * 0.1
            watchdog_fired = False
        else:
            self.hardware_errors = HardwareError(value["hardware_error_status"])
            velocity_rpm = value["present_velocity"] * 0.229
            load = value["present_current"] * 0.00336 / STALL_CURRENT_A
            voltage = value["present_input_voltage"] * 0.1
            watchdog_fired = value["bus_watchdog"] == -1
        return ServoState(
            position_rad=value["present_position"] * RAD_PER_TICK,
            goal_rad=value["goal_position"] * RAD_PER_TICK,
            velocity_rad_s=velocity_rpm * RPM_TO_RAD_S,
            load=load,
            voltage_v=voltage,
            temperature_c=float(value["present_temperature"]),
            moving=bool(value["moving"]),
            torque_on=bool(value["torque_enable"]),
            hardware_errors=self.hardware_errors,
            watchdog_fired=watchdog_fired,
        )

    def _read(self, address: int, length: int, what: str) -> bytes:
        data, _ = self._exchange(f"read {what}", self._packets.readTxRx, self._port,
                                 self.config.servo_id, address, length)
        if len(data) != length:
            self.counts.corrupt += 1
            raise ServoError("corrupt", self._reason(f"read {what}",
                                                     f"{len(data)} of {length} bytes"))
        return bytes(data)

    def _exchange(self, what: str, call: Any, *args: Any) -> tuple[Any, int]:
        """Run one SDK exchange; (its value, the status error byte), or raise."""
        self.counts.exchanges += 1
        try:
            *value, result, error = call(*args)
        except PORT_ERRORS as exc:
            self._port.is_using = False
            self.counts.port_errors += 1
            raise PortLostError(self._reason(what, str(exc))) from None
        if result != sdk.COMM_SUCCESS:
            kind, text = _COMM.get(result, ("corrupt", f"result {result}"))
            if kind == "port":
                self.counts.port_errors += 1
                raise PortLostError(self._reason(what, text))
            counter = "timeouts" if kind == "timeout" else kind
            setattr(self.counts, counter, getattr(self.counts, counter) + 1)
            raise ServoError(kind, self._reason(what, text))
        self._note_hardware(error)
        refusal = packet_error(error, protocol_two=self.protocol is Protocol.TWO)
        if refusal:
            self.counts.refused += 1
            raise ServoError("refused", self._reason(what, f"refused: {refusal}"))
        return (value[0] if value else None), error

    def _note_hardware(self, error: int) -> None:
        if self.protocol is Protocol.ONE:
            self.hardware_errors = HardwareError(error & P1_HARDWARE_MASK)
        elif not error & ALERT:
            self.hardware_errors = HardwareError(0)
        # P2 with Alert set: which faults, `read_state` learns from Hardware Error Status

    def _reason(self, what: str, text: str) -> str:
        return f"servo {self.config.servo_id} on {self.config.port}: {what}: {text}"


def _sign_magnitude(raw: int) -> int:
    """P1 speed and load: bits 0-9 the magnitude, bit 10 set for CW (negative)."""
    magnitude = raw & 0x3FF
    return -magnitude if raw & 0x400 else magnitude
