"""The sbgECom frame (DEVICES.md sec. 2.2) and a streaming decoder for it.

    SYNC1 0xFF | SYNC2 0x5A | MSG u8 | CLASS u8 | LENGTH u16 | DATA | CRC u16 | ETX 0x33

Multi-byte fields little-endian; LENGTH 0..4086 (the whole frame at most 4096 bytes); the
CRC (CRC-16/KERMIT) covers MSG, CLASS, LENGTH and DATA. The decoder takes bytes as they
come from the serial port, in pieces of any size, and returns the frames that pass every
check. A frame that fails one is counted by its `Rejection` and the search for the next
sync restarts one byte after the rejected frame's first sync byte (the reference parser's
resynchronisation), so a good frame hidden behind a false sync is still found.
"""

from __future__ import annotations

import binascii
import enum
from collections import Counter
from dataclasses import dataclass

SYNC = b"\xff\x5a"
ETX = 0x33
HEADER_SIZE = 6
"""SYNC1, SYNC2, MSG, CLASS, LENGTH."""
TRAILER_SIZE = 3
"""CRC, ETX."""
MAX_PAYLOAD = 4086
"""Largest DATA section, bytes (a frame is at most 4096 bytes)."""


_REVERSED_BITS = bytes(int(f"{b:08b}"[::-1], 2) for b in range(256))
"""Each byte with its bit order reversed."""


def crc16(data: bytes | bytearray | memoryview) -> int:
    """CRC-16/KERMIT of `data`: reflected polynomial 0x8408 (0x1021 LSB first), init 0, no
    final xor (check value of b'123456789': 0x2189).

    The reflected CRC is the plain (MSB-first) one of the bit-reversed bytes, bit-reversed:
    `binascii.crc_hqx` computes the plain CRC-16/XMODEM in C.
    """
    plain = binascii.crc_hqx(bytes(data).translate(_REVERSED_BITS), 0)
    return _REVERSED_BITS[plain >> 8] | _REVERSED_BITS[plain & 0xFF] << 8


@dataclass(frozen=True, slots=True)
class Frame:
    """One sbgECom frame: message id, class and DATA."""

    msg_id: int
    msg_class: int
    payload: bytes

    def encode(self) -> bytes:
        """The frame's bytes on the wire."""
        if len(self.payload) > MAX_PAYLOAD:
            raise ValueError(f"payload of {len(self.payload)} bytes exceeds {MAX_PAYLOAD}")
        body = bytes((self.msg_id, self.msg_class)) + len(self.payload).to_bytes(2, "little")
        body += self.payload
        return SYNC + body + crc16(body).to_bytes(2, "little") + bytes((ETX,))


class Rejection(enum.Enum):
    """Why a candidate frame (bytes after a sync) was thrown away."""

    BAD_CRC = "bad_crc"
    BAD_ETX = "bad_etx"
    OVERSIZE = "oversize"
    """LENGTH above `MAX_PAYLOAD`."""
    TRUNCATED = "truncated"
    """The stream stopped (`FrameDecoder.flush`) inside a frame."""


class FrameDecoder:
    """Streaming sbgECom frame decoder: `feed(bytes)` returns the complete, valid frames.

    `rejected` counts candidate frames by `Rejection`; `frames` the accepted ones;
    `skipped_bytes` the bytes passed over while searching for a sync; `bytes_in` all bytes
    fed. A frame split across any number of `feed` calls is reassembled.
    """

    def __init__(self) -> None:
        self._buffer = bytearray()
        self.frames = 0
        self.bytes_in = 0
        self.skipped_bytes = 0
        self.rejected: Counter[Rejection] = Counter()

    def feed(self, data: bytes | bytearray | memoryview) -> list[Frame]:
        """Append `data` to the stream; the frames completed by it, in order."""
        buffer = self._buffer
        buffer += data
        self.bytes_in += len(data)
        frames: list[Frame] = []
        pos = 0
        size = len(buffer)
        while True:
            start = buffer.find(SYNC, pos)
            if start < 0:
                # a trailing 0xFF may be the first half of the next sync
                keep = size - 1 if size > pos and buffer[size - 1] == 0xFF else size
                self.skipped_bytes += keep - pos
                pos = keep
                break
            self.skipped_bytes += start - pos
            pos = start
            if size - start < HEADER_SIZE:
                break
            length = buffer[start + 4] | buffer[start + 5] << 8
            if length > MAX_PAYLOAD:
                self.rejected[Rejection.OVERSIZE] += 1
                pos = start + 1
                continue
            end = start + HEADER_SIZE + length + TRAILER_SIZE
            if size < end:
                break
            if buffer[end - 1] != ETX:
                self.rejected[Rejection.BAD_ETX] += 1
                pos = start + 1
                continue
            crc = buffer[end - 3] | buffer[end - 2] << 8
            if crc16(buffer[start + 2:end - TRAILER_SIZE]) != crc:
                self.rejected[Rejection.BAD_CRC] += 1
                pos = start + 1
                continue
            frames.append(Frame(buffer[start + 2], buffer[start + 3],
                                bytes(buffer[start + HEADER_SIZE:end - TRAILER_SIZE])))
            pos = end
        del buffer[:pos]
        self.frames += len(frames)
        return frames

    @property
    def pending(self) -> int:
        """Bytes held back: the start of a frame not complete yet."""
        return len(self._buffer)

    def flush(self) -> list[Frame]:
        """The stream stopped (read timeout, port lost): a partial frame is dropped as
        TRUNCATED, after any complete frame found behind its false sync is returned."""
        frames: list[Frame] = []
        while self._buffer:
            if self._buffer.startswith(SYNC):
                self.rejected[Rejection.TRUNCATED] += 1
            else:
                self.skipped_bytes += 1
            rest = self._buffer[1:]
            self._buffer.clear()
            self.bytes_in -= len(rest)  # fed again below, not counted twice
            frames += self.feed(rest)
        return frames
