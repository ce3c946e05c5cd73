"""The throttle servo's figures for `paddy bench drivers`: the Dynamixel codec's fuzz run and
the round trip of one driver cycle over a pseudo-terminal.

`servo_round_trip` runs the emulated MX-106 in a process of its own (so it does not share the
GIL with the SDK's spinning receive loop, as a real servo would not) and times the driver's
cycle, a goal write and a state read through dynamixel-sdk, after checking that a goal
written reads back. `codec_fuzz` is `paddy.devices.dynamixel.fuzz.fuzz` as a dict of figures.
"""

from __future__ import annotations

import multiprocessing
import time
from multiprocessing.connection import Connection

from paddy.devices.dynamixel.client import BusConfig, ServoClient, ServoError
from paddy.devices.dynamixel.fuzz import fuzz
from paddy.devices.dynamixel.packet import Protocol
from paddy.devices.emulators.mx106 import Mx106, Mx106Emulator
from paddy.errors import DeviceError

REPLY_TIMEOUT_MS = 50.0


def codec_fuzz(*, n_bytes: int = 1 << 20, seed: int = 0) -> dict[str, int]:
    """The four Dynamixel readers fed `n_bytes` each (`fuzz`); bytes, packets, crashes."""
    figures = fuzz(n_bytes, seed=seed)
    return {
        "dxl_fuzz_bytes": figures.bytes_tried,
        "dxl_fuzz_accepted_packets": figures.packets_accepted,
        "dxl_fuzz_rejected_frames": figures.packets_rejected,
        "dxl_fuzz_crashes": figures.crashes,
        "dxl_fuzz_mismatches": figures.mismatches,
    }


def _serve(protocol: int, pipe: Connection) -> None:
    with Mx106Emulator(Mx106(Protocol(protocol))) as emulator:
        pipe.send(emulator.path)
        pipe.recv()  # until the bench is done


def servo_round_trip(*, cycles: int = 2000, protocol: int = 1) -> dict[str, float]:
    """p50/p99 (ms) of `cycles` driver cycles (write goal, read state) against the emulated
    servo, and the exchanges that failed; DeviceError if a written goal does not read back
    (checked before timing)."""
    context = multiprocessing.get_context("spawn")
    here, there = context.Pipe()
    server = context.Process(target=_serve, args=(protocol, there), daemon=True)
    server.start()
    try:
        path = here.recv()
        client = ServoClient(BusConfig(port=path, protocol=protocol,
                                       reply_timeout_ms=REPLY_TIMEOUT_MS))
        client.open()
        try:
            client.write("torque_enable", 1)
            client.write("goal_position", 1500)
            if client.read("goal_position") != {"goal_position": 1500}:
                raise DeviceError("the emulated servo did not keep the goal written")
            times_ms = []
            for k in range(cycles):
                start = time.perf_counter()
                try:
                    client.write("goal_position", 1024 + k % 1024)
                    client.read_state()
                except ServoError:
                    pass  # counted by the client; the cycle's time includes its timeout
                times_ms.append((time.perf_counter() - start) * 1e3)
        finally:
            client.close()
    finally:
        here.send("done")
        server.join(timeout=5.0)
    times_ms.sort()
    return {
        "dxl_protocol": protocol,
        "dxl_cycle_p50_ms": round(times_ms[len(times_ms) // 2], 3),
        "dxl_cycle_p99_ms": round(times_ms[min(int(len(times_ms) * 0.99), cycles - 1)], 3),
        "dxl_exchanges": client.counts.exchanges,
        "dxl_timeouts": client.counts.timeouts,
        "dxl_corrupt_replies": client.counts.corrupt,
    }
