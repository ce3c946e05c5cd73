"""sbgECom configuration commands (class CMD_0, DEVICES.md sec. 2.5) and their ACK.

The driver sends OUTPUT_CONF to choose which logs the Ellipse outputs on its port and how
often; the device answers each command with an ACK naming the command and an error code
(0 = no error).

    OUTPUT_CONF (set) payload: OUTPUT_PORT u8 | MSG_ID u8 | CLASS u8 | OUTPUT_MODE u16
    ACK payload:               MSG_ID u8 | CLASS u8 | ERROR_CODE u16
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass

from paddy.devices.sbgecom.frame import Frame
from paddy.errors import FrameError

CMD_0 = 0x10
"""Class of the configuration commands."""


class CommandId(enum.IntEnum):
    ACK = 0
    OUTPUT_CONF = 30


class OutputPort(enum.IntEnum):
    """The Ellipse's serial ports that output logs."""

    A = 0
    B = 1
    C = 2
    D = 3
    E = 4


class OutputRate(enum.IntEnum):
    """OUTPUT_MODE codes: a divider of the 200 Hz main loop, or an event (sec. 2.5)."""

    DISABLED = 0
    HZ_200 = 1
    HZ_100 = 2
    HZ_50 = 4
    HZ_40 = 5
    HZ_25 = 8
    HZ_20 = 10
    HZ_10 = 20
    HZ_5 = 40
    HZ_2 = 100
    HZ_1 = 200
    NEW_DATA = 10001
    """On each new measurement (the GNSS logs)."""

    @property
    def period_s(self) -> float | None:
        """Seconds between two outputs of a main-loop divider; None for DISABLED or an event."""
        if self is OutputRate.DISABLED or self.value > 200:
            return None
        return self.value / 200.0


_OUTPUT_CONF = struct.Struct("<BBBH")
_ACK = struct.Struct("<BBH")


@dataclass(frozen=True, slots=True)
class OutputConf:
    """Output log `msg_id` of class `msg_class` on `port` at `rate`."""

    port: OutputPort
    msg_class: int
    msg_id: int
    rate: OutputRate

    def frame(self) -> Frame:
        payload = _OUTPUT_CONF.pack(self.port, self.msg_id, self.msg_class, self.rate)
        return Frame(CommandId.OUTPUT_CONF, CMD_0, payload)

    @classmethod
    def decode(cls, frame: Frame) -> OutputConf:
        """The OUTPUT_CONF (set) a frame carries (the emulator's side)."""
        _expect(frame, CommandId.OUTPUT_CONF, _OUTPUT_CONF.size)
        port, msg_id, msg_class, rate = _OUTPUT_CONF.unpack_from(frame.payload)
        try:
            return cls(OutputPort(port), msg_class, msg_id, OutputRate(rate))
        except ValueError as exc:
            raise FrameError(f"OUTPUT_CONF: {exc}") from None


@dataclass(frozen=True, slots=True)
class Ack:
    """The device's answer to command `msg_id` of class `msg_class`; `error` 0 = accepted."""

    msg_id: int
    msg_class: int
    error: int

    @property
    def ok(self) -> bool:
        return self.error == 0

    def frame(self) -> Frame:
        return Frame(CommandId.ACK, CMD_0, _ACK.pack(self.msg_id, self.msg_class, self.error))

    @classmethod
    def decode(cls, frame: Frame) -> Ack:
        _expect(frame, CommandId.ACK, _ACK.size)
        return cls(*_ACK.unpack_from(frame.payload))


def _expect(frame: Frame, command: CommandId, size: int) -> None:
    if frame.msg_class != CMD_0 or frame.msg_id != command:
        raise FrameError(f"frame 0x{frame.msg_class:02x}/{frame.msg_id} is not {command.name}")
    if len(frame.payload) < size:
        raise FrameError(f"{command.name} payload of {len(frame.payload)} bytes is shorter "
                         f"than {size}")
