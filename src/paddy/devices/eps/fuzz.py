"""Fuzzing the EPS decoders (`paddy bench drivers`): a seeded stream of CAN frames on the EPS
ids, fed to a receiving `EpsProtocol` as the host (EPS_STATUS) and as the board (EPS_CMD).

The stream mixes good frames from a sending `EpsProtocol`, corrupted copies of them (one bit
flipped, cut short or padded, replayed: each must be rejected) and random payloads of 0-8
bytes with random frame flags (rejected unless their checksum and counter happen to be right,
a chance of 1/256 x 1/16 each).
"""

from __future__ import annotations

import collections
import random
from collections.abc import Callable
from dataclasses import dataclass, field

import can

from paddy.devices.eps.protocol import (
    EpsCommand,
    EpsProtocol,
    EpsState,
    EpsStatus,
    RejectedFrameError,
)

GOOD, CORRUPTED, RANDOM = "good", "corrupted", "random"


@dataclass(kw_only=True)
class FuzzFigures:
    bytes: int = 0
    """Payload bytes fed to the decoders."""
    frames: int = 0
    accepted: int = 0
    """Frames that yielded a value (good frames, and random ones that passed by chance)."""
    rejected: collections.Counter[str] = field(default_factory=collections.Counter)
    """Frames that yielded nothing, by reason."""
    corrupted_accepted: int = 0
    """Corrupted copies of good frames that yielded a value (a wrong value): must be 0."""
    random_accepted: int = 0
    """Random payloads that yielded a value, their checksum and counter right by chance."""
    crashes: int = 0
    """Decoder errors other than a rejection: must be 0."""

    @property
    def rejected_frames(self) -> int:
        return sum(self.rejected.values())


def fuzz_eps(min_bytes: int = 1_000_000, *, seed: int = 12) -> FuzzFigures:
    """Feed at least `min_bytes` payload bytes to both EPS decoders; the figures."""
    rng = random.Random(seed)
    figures = FuzzFigures()
    sender, receiver = EpsProtocol(), EpsProtocol()
    directions: list[tuple[Callable[[], can.Message], Callable[[can.Message], object], int]] = [
        (lambda: sender.encode_status(_random_status(rng)), receiver.decode_status,
         sender.status.frame_id),
        (lambda: sender.encode_command(_random_command(rng)), receiver.decode_command,
         sender.command.frame_id),
    ]
    while figures.bytes < min_bytes:
        encode, decode, frame_id = rng.choice(directions)
        good = encode()
        roll = rng.random()
        if roll < 0.4:
            frames = [(good, GOOD)]
        elif roll < 0.55:
            frames = [(good, GOOD), (_copy(good, bytes(good.data)), CORRUPTED)]  # a replay
        elif roll < 0.7:
            frames = [(_corrupted(good, rng), CORRUPTED)]
        else:
            frames = [(_random_frame(frame_id, rng), RANDOM)]
        for frame, kind in frames:
            figures.frames += 1
            figures.bytes += len(frame.data)
            try:
                decode(frame)
            except RejectedFrameError as exc:
                figures.rejected[str(exc.reason)] += 1
                continue
            except Exception:  # a crash is what this counts
                figures.crashes += 1
                continue
            figures.accepted += 1
            figures.corrupted_accepted += kind == CORRUPTED
            figures.random_accepted += kind == RANDOM
    return figures


def _random_status(rng: random.Random) -> EpsStatus:
    return EpsStatus(state=rng.choice(list(EpsState)), angle_rad=rng.uniform(-1.0, 1.0),
                     sensor_volts=rng.uniform(0.0, 5.0), motor_current_a=rng.uniform(-7.0, 7.0))


def _random_command(rng: random.Random) -> EpsCommand:
    return EpsCommand(enable=rng.random() < 0.5, angle_rad=rng.uniform(-1.0, 1.0),
                      max_rate_rad_s=rng.uniform(0.0, 1.0))


def _corrupted(good: can.Message, rng: random.Random) -> can.Message:
    """A copy of `good` that must not decode: one bit flipped, or another length."""
    data = bytearray(good.data)
    if rng.random() < 0.5:
        bit = rng.randrange(8 * len(data))
        data[bit // 8] ^= 1 << (bit % 8)
    else:
        length = rng.choice([n for n in range(9) if n != len(data)])
        data = (data + bytearray(rng.randbytes(8)))[:length]
    return _copy(good, bytes(data))


def _copy(good: can.Message, data: bytes) -> can.Message:
    return can.Message(arbitration_id=good.arbitration_id, is_extended_id=False, data=data)


def _random_frame(frame_id: int, rng: random.Random) -> can.Message:
    length = rng.randrange(9)
    flags = rng.random()
    return can.Message(
        arbitration_id=frame_id, data=rng.randbytes(length), dlc=length,
        is_extended_id=flags < 0.05, is_remote_frame=0.05 <= flags < 0.1,
    )
