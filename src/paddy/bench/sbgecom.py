"""The sbgECom decoder's figures for `paddy bench drivers`: throughput and a fuzz run.

`decoder_throughput` feeds `SbgStream` a long stream from the emulated Ellipse with its
high-rate logs at 200 Hz (IMU_SHORT, EKF_EULER, EKF_QUAT, EKF_NAV; the GNSS logs at 5 Hz,
STATUS and UTC_TIME at 1 Hz) in serial-read-sized pieces, on one core, after checking that
every frame came out; `decoder_fuzz` feeds it random and mutated bytes and counts what it
accepted, rejected and whether it ever raised. Both return plain dicts of figures.
"""

from __future__ import annotations

import time

import numpy as np

from paddy.devices.emulators.ellipse import Arc, EllipseEmulator
from paddy.devices.sbgecom.commands import OutputRate
from paddy.devices.sbgecom.logs import LogId
from paddy.devices.sbgecom.stream import SbgStream
from paddy.errors import PaddyError
from paddy.geo import Georeference

BENCH_FRAME = Georeference(200_000.0, 550_000.0, "EPSG:5186")
LEVER_ARM_M = (0.3, 0.0, 2.71)
HIGH_RATE = (LogId.IMU_SHORT, LogId.EKF_EULER, LogId.EKF_QUAT, LogId.EKF_NAV)
READ_SIZE = 92
"""Bytes per read: what 1 ms brings at 921600 bit/s (8N1)."""


def ellipse_stream(seconds: float, *, seed: int = 0) -> tuple[bytes, int]:
    """(bytes, frames) of `seconds` of the emulated Ellipse at its 200 Hz worst case."""
    emulator = EllipseEmulator(BENCH_FRAME, LEVER_ARM_M)
    for log in HIGH_RATE:
        emulator.rates[log] = OutputRate.HZ_200
    trajectory = Arc(x=5.0, y=5.0, yaw=0.3, speed=1.1, yaw_rate=0.05)
    chunks = []
    for k in range(round(seconds * 200)):
        pose, yaw_rate = trajectory(k / 200.0)
        chunks.append(emulator.output(pose, yaw_rate=yaw_rate))
    return b"".join(chunks), emulator.frames_out


def decoder_throughput(*, seconds: float = 60.0, repeats: int = 3) -> dict[str, float]:
    """Frames/s and MB/s of `SbgStream` on `seconds` of the 200 Hz stream (best of
    `repeats`), and the margin over what the Ellipse at 200 Hz needs."""
    data, frames = ellipse_stream(seconds)
    best_s = float("inf")
    for _ in range(repeats):
        stream = SbgStream()
        start = time.perf_counter()
        for pos in range(0, len(data), READ_SIZE):
            stream.feed(data[pos:pos + READ_SIZE])
        best_s = min(best_s, time.perf_counter() - start)
        if stream.logs != frames or stream.rejected:
            raise PaddyError(f"the decoder returned {stream.logs} of {frames} logs with "
                             f"{stream.rejected} rejected: {stream.counts()}")
    needed = frames / seconds
    return {
        "sbg_frames_per_s": round(frames / best_s),
        "sbg_mb_per_s": round(len(data) / best_s / 1e6, 3),
        "sbg_needed_frames_per_s": round(needed),
        "sbg_margin": round(frames / best_s / needed, 1),
        "sbg_stream_bytes": len(data),
    }


def _mutated(rng: np.random.Generator, good: bytes, size: int) -> bytes:
    """About `size` bytes of a valid stream mutated: bits flipped, bytes dropped, repeated
    or inserted, random stretches, stray syncs with random lengths."""
    start = int(rng.integers(0, max(1, len(good) - size)))
    out = bytearray(good[start:start + size])
    for _ in range(int(rng.integers(1, 12))):
        if not out:
            break
        at = int(rng.integers(len(out)))
        kind = int(rng.integers(6))
        if kind == 0:
            out[at] ^= 1 << int(rng.integers(8))
        elif kind == 1:
            del out[at:at + int(rng.integers(1, 40))]
        elif kind == 2:
            out[at:at] = out[at:at + int(rng.integers(1, 80))]
        elif kind == 3:
            out[at:at] = rng.integers(0, 256, int(rng.integers(1, 64)), dtype=np.uint8).tobytes()
        elif kind == 4:
            out[at:at] = b"\xff\x5a" + rng.integers(0, 256, 4, dtype=np.uint8).tobytes()
        else:
            out[at:at + 2] = int(rng.integers(0, 65536)).to_bytes(2, "little")
    return bytes(out)


def decoder_fuzz(*, n_bytes: int = 1 << 20, seed: int = 0) -> dict[str, int]:
    """Feed `SbgStream` at least `n_bytes` of random and mutated bytes in random read
    sizes; bytes tried, frames and logs accepted, frames rejected, exceptions raised (the
    stream goes on after one, as the driver's reader does)."""
    rng = np.random.default_rng(seed)
    good, _ = ellipse_stream(10.0, seed=seed)
    stream = SbgStream()
    tried = crashes = 0
    while tried < n_bytes:
        size = int(rng.integers(64, 4096))
        chunk = (rng.integers(0, 256, size, dtype=np.uint8).tobytes() if rng.random() < 0.3
                 else _mutated(rng, good, size))
        tried += len(chunk)
        pos = 0
        while pos < len(chunk):
            step = int(rng.integers(1, 512))
            try:
                stream.feed(chunk[pos:pos + step])
            except Exception:  # a crash is the finding
                crashes += 1
            pos += step
    counts = stream.counts()
    return {
        "fuzz_bytes": tried,
        "fuzz_frames_ok": counts["frames_ok"],
        "fuzz_logs_ok": counts["logs_ok"],
        "fuzz_rejected_frames": stream.rejected,
        "fuzz_skipped_bytes": counts["skipped_bytes"],
        "fuzz_crashes": crashes,
    }
