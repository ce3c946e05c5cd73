"""The EPS message set: EPS_CMD (host -> board) and EPS_STATUS (board -> host), read from a DBC
file (the packaged `paddy/data/eps.dbc` or the real board's), encoded and decoded with cantools
over python-can messages.

Both messages carry a rolling counter (`Counter`, +1 modulo its range per frame) and a
checksum (`Checksum`, one byte): CRC-8/SAE-J1850 (polynomial 0x1D, initial value 0xFF, final
XOR 0xFF, check value 0x4B for "123456789", as AUTOSAR's E2E profile 1) over the 11-bit frame
id as two little-endian bytes followed by every payload byte but the checksum byte; the frame
id in the CRC makes a payload sent under another id fail. A received frame yields a value only
when its type and length, its checksum and its counter are all right; otherwise it is rejected
(`RejectedFrameError`) with one `Reject` reason. The first good frame after a start or `resync()`
only starts the counter sequence (`Reject.SYNC`): it is never taken on trust.

Angles are radians (positive turns left, REP 103) in the records, degrees on the wire.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import can
import cantools
from cantools.database.can import Message as DbcMessage

from paddy.errors import ConfigError, FrameError

COMMAND_MESSAGE = "EPS_CMD"
STATUS_MESSAGE = "EPS_STATUS"
COUNTER_SIGNAL = "Counter"
CHECKSUM_SIGNAL = "Checksum"
MAX_STANDARD_ID = 0x7FF


def packaged_dbc() -> Path:
    """The DBC file shipped with Paddy (`paddy/data/eps.dbc`)."""
    return Path(str(resources.files("paddy") / "data" / "eps.dbc"))


def _crc8_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_CRC8_TABLE = _crc8_table()


def crc8_sae_j1850(data: bytes) -> int:
    """CRC-8/SAE-J1850 of `data` (poly 0x1D, init 0xFF, xorout 0xFF, not reflected)."""
    crc = 0xFF
    for byte in data:
        crc = _CRC8_TABLE[crc ^ byte]
    return crc ^ 0xFF


class Reject(enum.StrEnum):
    """Why a received frame yields no value."""

    FRAME_TYPE = "frame_type"
    """Extended id, remote, error or CAN FD frame."""
    LENGTH = "length"
    """Not the DBC's length."""
    CHECKSUM = "checksum"
    """The checksum byte does not match the CRC of the frame."""
    COUNTER = "counter"
    """The counter is not the one after the previous frame's (repeated or skipped)."""
    LAYOUT = "layout"
    """Bits set outside the DBC's signals, or a value outside its signal's range: the frame
    is not one the encoder makes."""
    SYNC = "sync"
    """Good, but the first of a sequence: nothing to check its counter against."""


class RejectedFrameError(FrameError):
    """A received CAN frame that yields no value, with the reason."""

    def __init__(self, reason: Reject, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason


class ProtectedMessage:
    """One DBC message with a rolling counter and a checksum, under frame id `frame_id`:
    `encode` stamps the next counter value and the checksum, `decode` checks both."""

    def __init__(self, message: DbcMessage, frame_id: int) -> None:
        if not 0 <= frame_id <= MAX_STANDARD_ID:
            raise ConfigError(f"{message.name} frame id {frame_id:#x} is not an 11-bit id")
        names = {s.name for s in message.signals}
        missing = {COUNTER_SIGNAL, CHECKSUM_SIGNAL} - names
        if missing:
            raise ConfigError(f"{message.name} has no {' or '.join(sorted(missing))} signal")
        checksum = message.get_signal_by_name(CHECKSUM_SIGNAL)
        if checksum.length != 8 or checksum.start % 8 or checksum.byte_order != "little_endian":
            raise ConfigError(f"{message.name} Checksum must be one whole byte, got start bit "
                              f"{checksum.start}, length {checksum.length}")
        self.message, self.frame_id = message, frame_id
        self.counter_modulo = 1 << message.get_signal_by_name(COUNTER_SIGNAL).length
        self._checksum_byte = checksum.start // 8
        self._sent_counter = -1
        self._received_counter: int | None = None

    @property
    def name(self) -> str:
        return str(self.message.name)

    @property
    def can_filters(self) -> list[dict[str, Any]]:
        """python-can receive filters that pass only this message's frames."""
        return [{"can_id": self.frame_id, "can_mask": MAX_STANDARD_ID, "extended": False}]

    def checksum(self, data: bytes) -> int:
        """The checksum of payload `data` (its checksum byte left out) under this frame id."""
        covered = data[: self._checksum_byte] + data[self._checksum_byte + 1 :]
        return crc8_sae_j1850(self.frame_id.to_bytes(2, "little") + covered)

    def encode(self, signals: dict[str, float]) -> can.Message:
        """A frame of these physical values (clamped to each signal's DBC range), with the
        next counter value and the checksum."""
        self._sent_counter = (self._sent_counter + 1) % self.counter_modulo
        data = self.payload(signals, self._sent_counter)
        return can.Message(arbitration_id=self.frame_id, is_extended_id=False, data=data)

    def payload(self, signals: dict[str, float], counter: int) -> bytes:
        """The payload of these physical values (clamped to their ranges) with `counter`
        and the checksum; the sending state is left as it is."""
        values = {s.name: _clamped(s, signals.get(s.name, 0.0)) for s in self.message.signals}
        values[COUNTER_SIGNAL], values[CHECKSUM_SIGNAL] = counter, 0
        data = bytearray(self.message.encode(values))
        data[self._checksum_byte] = self.checksum(bytes(data))
        return bytes(data)

    def decode(self, frame: can.Message) -> dict[str, Any]:
        """The physical values of a frame on this id; RejectedFrameError when it yields none."""
        if frame.is_extended_id or frame.is_remote_frame or frame.is_error_frame or frame.is_fd:
            raise RejectedFrameError(Reject.FRAME_TYPE, f"{self.name} must be a classic 11-bit "
                                                   "data frame")
        data = bytes(frame.data)
        if len(data) != self.message.length:
            raise RejectedFrameError(Reject.LENGTH, f"{self.name} of {len(data)} bytes, expected "
                                               f"{self.message.length}")
        expected = self.checksum(data)
        if data[self._checksum_byte] != expected:
            raise RejectedFrameError(Reject.CHECKSUM, f"{self.name} checksum "
                                                 f"{data[self._checksum_byte]:#04x}, expected "
                                                 f"{expected:#04x}")
        values = self.message.decode(data, decode_choices=False)
        counter = int(values[COUNTER_SIGNAL])
        if self.payload(values, counter) != data:
            raise RejectedFrameError(Reject.LAYOUT, f"{self.name} {data.hex()} is not a frame "
                                                    "the encoder makes (reserved bits or a "
                                                    "value out of range)")
        previous, self._received_counter = self._received_counter, counter
        if previous is None:
            raise RejectedFrameError(Reject.SYNC, f"{self.name} counter {counter} starts the "
                                                  "sequence")
        if counter != (previous + 1) % self.counter_modulo:
            raise RejectedFrameError(Reject.COUNTER, f"{self.name} counter {counter} after "
                                                     f"{previous}")
        return values

    def resync(self) -> None:
        """Forget the received counter sequence (after a reconnect): the next good frame
        starts a new one."""
        self._received_counter = None


def _clamped(signal: Any, value: float) -> float:
    low = signal.minimum if signal.minimum is not None else -math.inf
    high = signal.maximum if signal.maximum is not None else math.inf
    return min(max(float(value), low), high)


class EpsState(enum.IntEnum):
    """The board's state (EPS_STATUS State)."""

    DISABLED = 0
    """Motor free: the hydrostatic steering is the driver's."""
    READY = 1
    """Enabled by the host, not yet steering."""
    ACTIVE = 2
    """Steering to the target angle."""
    FAULT = 3
    """Disabled by a fault (see the fault bits)."""


class EpsFault(enum.Flag):
    """The board's fault bits (EPS_STATUS Fault*)."""

    NONE = 0
    COMMAND_TIMEOUT = enum.auto()
    SENSOR_RANGE = enum.auto()
    OVER_CURRENT = enum.auto()
    OVER_TEMPERATURE = enum.auto()
    BAD_COMMAND = enum.auto()


FAULT_SIGNALS = {
    EpsFault.COMMAND_TIMEOUT: "FaultCommandTimeout",
    EpsFault.SENSOR_RANGE: "FaultSensorRange",
    EpsFault.OVER_CURRENT: "FaultOverCurrent",
    EpsFault.OVER_TEMPERATURE: "FaultOverTemperature",
    EpsFault.BAD_COMMAND: "FaultBadCommand",
}


def fault_names(faults: EpsFault) -> list[str]:
    """The names of the set fault bits, lower case ('command_timeout', ...)."""
    return [str(f.name).lower() for f in FAULT_SIGNALS if f in faults]


@dataclass(frozen=True, kw_only=True)
class EpsCommand:
    """EPS_CMD: what the host asks of the board."""

    enable: bool
    angle_rad: float
    """Target front-wheel angle, rad, positive left."""
    max_rate_rad_s: float
    """Slew-rate limit of the wheel angle, rad/s."""


@dataclass(frozen=True, kw_only=True)
class EpsStatus:
    """EPS_STATUS: what the board reports."""

    state: EpsState
    angle_rad: float
    """Front-wheel angle as the board measures it, rad, positive left."""
    sensor_volts: float
    """Wheel-angle sensor output, V."""
    motor_current_a: float
    faults: EpsFault = EpsFault.NONE


class EpsProtocol:
    """EPS_CMD and EPS_STATUS of a DBC file (default: the packaged one), optionally under
    other frame ids than the DBC's. One instance per end of the bus: the host encodes
    commands and decodes status, the board (emulator) the other way round."""

    def __init__(
        self,
        *,
        dbc_file: str | Path | None = None,
        command_id: int | None = None,
        status_id: int | None = None,
    ) -> None:
        path = Path(dbc_file) if dbc_file else packaged_dbc()
        try:
            db = cantools.database.load_file(str(path), database_format="dbc")
        except (OSError, cantools.database.UnsupportedDatabaseFormatError) as exc:
            raise ConfigError(f"cannot read the EPS DBC file {path}: "
                              f"{str(exc).splitlines()[0]}") from None
        self.dbc_file = path
        self.command = ProtectedMessage(*_message(db, COMMAND_MESSAGE, command_id, path))
        self.status = ProtectedMessage(*_message(db, STATUS_MESSAGE, status_id, path))
        if self.command.frame_id == self.status.frame_id:
            raise ConfigError(f"EPS_CMD and EPS_STATUS share frame id {self.command.frame_id:#x}")

    def encode_command(self, command: EpsCommand) -> can.Message:
        return self.command.encode({
            "Enable": float(command.enable),
            "TargetAngle": math.degrees(command.angle_rad),
            "MaxRate": math.degrees(command.max_rate_rad_s),
        })

    def decode_command(self, frame: can.Message) -> EpsCommand:
        values = self.command.decode(frame)
        return EpsCommand(
            enable=bool(values["Enable"]),
            angle_rad=math.radians(values["TargetAngle"]),
            max_rate_rad_s=math.radians(values["MaxRate"]),
        )

    def encode_status(self, status: EpsStatus) -> can.Message:
        signals = {
            "State": float(status.state),
            "MeasuredAngle": math.degrees(status.angle_rad),
            "SensorVoltage": status.sensor_volts,
            "MotorCurrent": status.motor_current_a,
        }
        signals.update({name: float(f in status.faults) for f, name in FAULT_SIGNALS.items()})
        return self.status.encode(signals)

    def decode_status(self, frame: can.Message) -> EpsStatus:
        values = self.status.decode(frame)
        faults = EpsFault.NONE
        for fault, name in FAULT_SIGNALS.items():
            if values[name]:
                faults |= fault
        return EpsStatus(
            state=EpsState(int(values["State"])),
            angle_rad=math.radians(values["MeasuredAngle"]),
            sensor_volts=float(values["SensorVoltage"]),
            motor_current_a=float(values["MotorCurrent"]),
            faults=faults,
        )


def _message(
    db: Any, name: str, frame_id: int | None, path: Path
) -> tuple[DbcMessage, int]:
    try:
        message = db.get_message_by_name(name)
    except KeyError:
        raise ConfigError(f"the EPS DBC file {path} has no message {name}") from None
    if message.is_extended_frame and frame_id is None:
        raise ConfigError(f"{name} in {path} has an extended id; give an 11-bit one")
    return message, message.frame_id if frame_id is None else frame_id
