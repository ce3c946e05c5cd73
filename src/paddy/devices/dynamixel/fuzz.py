"""Fuzzing the Dynamixel packet readers, for `paddy bench drivers` (issue 12 "fuzz figures").

Each of the four readers (Protocol 1.0 / 2.0, instructions / statuses) is fed a seeded
stream of random bytes, valid packets (parameters full of `FF FF FD` to exercise stuffing),
valid packets with one byte changed and packets cut short, in chunks of random size. An
exception is a crash; an accepted packet that does not re-encode to its own bytes is a
mismatch. Both should stay 0.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from paddy.devices.dynamixel.packet import (
    Command,
    Packet,
    PacketReader,
    Protocol,
    Reply,
    encode,
)

READERS = tuple((protocol, replies) for protocol in Protocol for replies in (False, True))


@dataclass(frozen=True)
class FuzzFigures:
    bytes_tried: int
    packets_accepted: int
    packets_rejected: int
    """Candidates refused for a checksum/CRC, stuffing or a field out of range."""
    crashes: int
    mismatches: int
    """Accepted packets whose re-encoding differs from the bytes they came from."""


def _packet(rng: random.Random, *, replies: bool) -> Packet:
    params = bytes(rng.choice((0xFF, 0xFD, 0x00, rng.randrange(256)))
                   for _ in range(rng.randrange(12)))
    servo_id = rng.randrange(0xFD)
    if replies:
        return Reply(servo_id, rng.randrange(0x80), params)
    return Command(servo_id, rng.choice((1, 2, 3, 8, rng.randrange(0x55))), params)


def fuzz_stream(rng: random.Random, protocol: Protocol, *, replies: bool, n_bytes: int) -> bytes:
    """At least `n_bytes` of garbage, packets, damaged and truncated packets."""
    out = bytearray()
    while len(out) < n_bytes:
        kind = rng.random()
        if kind < 0.25:
            out += rng.randbytes(rng.randrange(1, 40))
            continue
        raw = bytearray(encode(_packet(rng, replies=replies), protocol))
        if kind < 0.45:
            raw[rng.randrange(len(raw))] = rng.randrange(256)
        elif kind < 0.55:
            del raw[rng.randrange(1, len(raw)) :]
        out += raw
    return bytes(out)


def fuzz(n_bytes: int = 1 << 20, *, seed: int = 0) -> FuzzFigures:
    """Run every reader on its own `n_bytes` stream; the figures summed over the four."""
    rng = random.Random(seed)
    tried = accepted = rejected = crashes = mismatches = 0
    for protocol, replies in READERS:
        stream = fuzz_stream(rng, protocol, replies=replies, n_bytes=n_bytes)
        reader = PacketReader(protocol, replies=replies)
        at = 0
        while at < len(stream):
            chunk = stream[at : at + rng.randrange(1, 256)]
            at += len(chunk)
            try:
                found = reader.feed(chunk)
            except Exception:  # counting crashes is the point
                crashes += 1
                rejected += reader.counts.rejected
                reader = PacketReader(protocol, replies=replies)
                continue
            accepted += len(found)
            mismatches += sum(encode(packet, protocol) != raw for packet, raw in found)
        tried += len(stream)
        rejected += reader.counts.rejected
    return FuzzFigures(tried, accepted, rejected, crashes, mismatches)
