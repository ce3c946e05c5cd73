"""What a status packet's error byte and the hardware-error register say (DEVICES.md 3.2-3.4).

Protocol 1.0 puts everything in the error byte of each status: packet faults (instruction,
checksum, range, angle limit) and hardware faults (input voltage, overheating, overload).
Protocol 2.0 gives the packet fault as a number in bits 0-6 and sets bit 7 (Alert) while a
hardware fault is latched, whose bits are read from Hardware Error Status (address 70). The
hardware bits sit at the same positions in both (0 voltage, 2 overheating, 5 overload), so
one flag type serves both.
"""

from __future__ import annotations

import enum


class HardwareError(enum.IntFlag):
    """Hardware faults: P1 error-byte bits and P2 Hardware Error Status bits alike."""

    INPUT_VOLTAGE = 0x01
    OVERHEATING = 0x04
    MOTOR_ENCODER = 0x08  # 2.0 only
    ELECTRICAL_SHOCK = 0x10  # 2.0 only
    OVERLOAD = 0x20


P1_HARDWARE_MASK = HardwareError.INPUT_VOLTAGE | HardwareError.OVERHEATING | HardwareError.OVERLOAD
"""Bits of a Protocol 1.0 error byte that report the servo, not the packet."""


class P1PacketError(enum.IntFlag):
    """Bits of a Protocol 1.0 error byte that refuse the instruction."""

    ANGLE_LIMIT = 0x02
    RANGE = 0x08
    CHECKSUM = 0x10
    INSTRUCTION = 0x40


class P2PacketError(enum.IntEnum):
    """Bits 0-6 of a Protocol 2.0 error byte, a number."""

    RESULT_FAIL = 0x01
    INSTRUCTION = 0x02
    CRC = 0x03
    DATA_RANGE = 0x04
    DATA_LENGTH = 0x05
    DATA_LIMIT = 0x06
    ACCESS = 0x07


ALERT = 0x80
"""Protocol 2.0 error-byte bit 7: a hardware fault is latched (read Hardware Error Status)."""


def names(flags: enum.IntFlag) -> str:
    """'overheating+overload' for a flag value, '' for none."""
    return "+".join(f.name.lower().replace("_", " ") for f in type(flags) if f in flags)


def packet_error(error: int, *, protocol_two: bool) -> str:
    """The refusal an error byte reports, '' when the instruction was accepted."""
    if protocol_two:
        code = error & ~ALERT
        if not code:
            return ""
        try:
            return P2PacketError(code).name.lower().replace("_", " ")
        except ValueError:
            return f"unknown error {code}"
    return names(P1PacketError(error & sum(P1PacketError)))
