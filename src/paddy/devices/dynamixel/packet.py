"""Dynamixel packets on the wire, Protocol 1.0 and 2.0 (DEVICES.md 3.2, 3.3).

Protocol 1.0: `FF FF | ID | LEN | INST or ERR | PARAM... | CHK`, LEN = params + 2,
CHK = ~(ID + LEN + INST/ERR + params) & 0xFF. An instruction and a status look alike on the
wire (the byte after LEN is the instruction or the error), so a reader is told which it reads.

Protocol 2.0: `FF FF FD 00 | ID | LEN_L LEN_H | INST | (ERR) | PARAM... | CRC_L CRC_H`,
LEN = stuffed body + 2 (the body is INST, ERR for a status, and the params), CRC-16/BUYPASS
(poly 0x8005, init 0, MSB first, no reflection) over everything before the CRC after byte
stuffing: each `FF FF FD` inside the body is followed by an extra `FD`. A status has INST 0x55.

`encode` writes a packet; `PacketReader` finds packets in a byte stream (sync search, length,
checksum or CRC, stuffing), counts what it rejects and resynchronises after garbage. Every
packet it accepts re-encodes to exactly the bytes it came from (a non-canonical stuffing is
rejected), so `encode(packet) == raw` is a property the tests hold it to.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from functools import cache

BROADCAST_ID = 0xFE
"""Every servo executes it; none replies to a READ or WRITE sent to it."""
STATUS = 0x55
"""Protocol 2.0's instruction byte of a status packet."""
MAX_LENGTH = 1024
"""Longest LEN field accepted (dynamixel-sdk's receive buffer), bytes."""

P1_HEADER = b"\xff\xff"
P2_HEADER = b"\xff\xff\xfd\x00"
_STUFF_PATTERN = b"\xff\xff\xfd"


class Protocol(enum.IntEnum):
    ONE = 1
    TWO = 2


class Instruction(enum.IntEnum):
    """Instruction codes shared by both protocols (DEVICES.md 3.2, 3.3); REBOOT is 2.0 only."""

    PING = 0x01
    READ = 0x02
    WRITE = 0x03
    REG_WRITE = 0x04
    ACTION = 0x05
    FACTORY_RESET = 0x06
    REBOOT = 0x08
    SYNC_WRITE = 0x83


@dataclass(frozen=True)
class Command:
    """An instruction packet: what the controller asks of servo `servo_id`."""

    servo_id: int
    instruction: int
    params: bytes = b""


@dataclass(frozen=True)
class Reply:
    """A status packet: the servo's answer, its error byte and the data read."""

    servo_id: int
    error: int
    params: bytes = b""


Packet = Command | Reply


def checksum(body: bytes) -> int:
    """Protocol 1.0 checksum of ID..last param: the inverted low byte of their sum."""
    return ~sum(body) & 0xFF


@cache
def _crc_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else crc << 1
        table.append(crc & 0xFFFF)
    return tuple(table)


def crc16(data: bytes) -> int:
    """CRC-16/BUYPASS (poly 0x8005, init 0, no reflection, no final xor), Protocol 2.0."""
    table = _crc_table()
    crc = 0
    for byte in data:
        crc = ((crc << 8) ^ table[((crc >> 8) ^ byte) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """The body with an `FD` inserted after every `FF FF FD` (Protocol 2.0 byte stuffing)."""
    if _STUFF_PATTERN not in body:
        return body
    out = bytearray()
    for byte in body:
        out.append(byte)
        if out[-3:] == _STUFF_PATTERN:
            out.append(0xFD)
    return bytes(out)


def unstuff(stuffed: bytes) -> bytes:
    """Undo `stuff`: drop the `FD` that follows each `FF FF FD`."""
    if _STUFF_PATTERN not in stuffed:
        return stuffed
    out = bytearray()
    skip = False
    for byte in stuffed:
        if skip:
            skip = False
            if byte == 0xFD:
                continue
        out.append(byte)
        skip = out[-3:] == _STUFF_PATTERN
    return bytes(out)


def _body(packet: Packet, protocol: Protocol) -> bytes:
    if isinstance(packet, Command):
        return bytes((packet.instruction,)) + packet.params
    if protocol is Protocol.TWO:
        return bytes((STATUS, packet.error)) + packet.params
    return bytes((packet.error,)) + packet.params


def encode(packet: Packet, protocol: Protocol) -> bytes:
    """The packet's bytes in `protocol` (with stuffing and CRC in 2.0)."""
    body = _body(packet, protocol)
    if protocol is Protocol.ONE:
        framed = bytes((packet.servo_id, len(body) + 1)) + body
        return P1_HEADER + framed + bytes((checksum(framed),))
    stuffed = stuff(body)
    length = len(stuffed) + 2
    head = P2_HEADER + bytes((packet.servo_id, length & 0xFF, length >> 8))
    crc = crc16(head + stuffed)
    return head + stuffed + bytes((crc & 0xFF, crc >> 8))


@dataclass
class ReaderCounts:
    """What a `PacketReader` has seen, for diagnostics and the fuzz figures."""

    bytes_in: int = 0
    packets: int = 0
    rejected: int = 0
    """Candidate packets (a header and a plausible start) refused: checksum, CRC, stuffing,
    a field out of range."""
    skipped_bytes: int = 0
    """Bytes dropped while searching for a header (garbage, or the start of a rejected one)."""
    reasons: dict[str, int] = field(default_factory=dict)


class PacketReader:
    """Finds `Command`s (`replies=False`) or `Reply`s in a byte stream of one protocol.

    `feed(data)` returns the packets completed by `data`, each with its raw bytes; a partial
    packet waits for more bytes. It never raises on any input.
    """

    def __init__(self, protocol: Protocol, *, replies: bool) -> None:
        self.protocol = protocol
        self.replies = replies
        self.counts = ReaderCounts()
        self._buffer = bytearray()
        self._header = P1_HEADER if protocol is Protocol.ONE else P2_HEADER

    def feed(self, data: bytes) -> list[tuple[Packet, bytes]]:
        self.counts.bytes_in += len(data)
        self._buffer += data
        found = []
        while True:
            start = self._buffer.find(self._header)
            if start < 0:
                self._skip(len(self._buffer) - self._header_tail())
                return found
            self._skip(start)
            outcome = self._parse()
            if outcome is None:
                return found  # incomplete: wait for more bytes
            if isinstance(outcome, str):
                self._reject(outcome)
                continue
            packet, size = outcome
            found.append((packet, bytes(self._buffer[:size])))
            del self._buffer[:size]
            self.counts.packets += 1

    def _header_tail(self) -> int:
        """Length of the longest end of the buffer that could begin a header."""
        for n in range(min(len(self._header) - 1, len(self._buffer)), 0, -1):
            if self._buffer.endswith(self._header[:n]):
                return n
        return 0

    def _skip(self, n: int) -> None:
        if n:
            del self._buffer[:n]
            self.counts.skipped_bytes += n

    def _reject(self, reason: str) -> None:
        """Refuse the candidate at the buffer's start; resync from its next byte."""
        self.counts.rejected += 1
        self.counts.reasons[reason] = self.counts.reasons.get(reason, 0) + 1
        self._skip(1)

    def _parse(self) -> tuple[Packet, int] | str | None:
        """(packet, size) at the buffer's start, a rejection reason, or None if incomplete."""
        if self.protocol is Protocol.ONE:
            return self._parse_p1()
        return self._parse_p2()

    def _parse_p1(self) -> tuple[Packet, int] | str | None:
        buf = self._buffer
        if len(buf) < 4:
            return None
        servo_id, length = buf[2], buf[3]
        if servo_id == 0xFF:
            return "id"  # FF FF FF: the header may start one byte later
        if length < 2:
            return "length"
        size = 4 + length
        if len(buf) < size:
            return None
        if checksum(buf[2 : size - 1]) != buf[size - 1]:
            return "checksum"
        code, params = buf[4], bytes(buf[5 : size - 1])
        if self.replies:
            if servo_id > 0xFD or code > 0x7F:
                return "field"
            return Reply(servo_id, code, params), size
        return Command(servo_id, code, params), size

    def _parse_p2(self) -> tuple[Packet, int] | str | None:
        buf = self._buffer
        if len(buf) < 7:
            return None
        servo_id = buf[4]
        length = buf[5] | buf[6] << 8
        if servo_id in (0xFD, 0xFF) or length < (4 if self.replies else 3) or length > MAX_LENGTH:
            return "field"
        size = 7 + length
        if len(buf) < size:
            return None
        if crc16(buf[: size - 2]) != (buf[size - 2] | buf[size - 1] << 8):
            return "crc"
        stuffed = bytes(buf[7 : size - 2])
        body = unstuff(stuffed)
        if stuff(body) != stuffed:
            return "stuffing"
        if self.replies:
            if body[0] != STATUS or len(body) < 2 or servo_id == BROADCAST_ID:
                return "field"
            return Reply(servo_id, body[1], body[2:]), size
        if body[0] == STATUS:
            return "field"
        return Command(servo_id, body[0], body[1:]), size
