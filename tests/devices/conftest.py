"""Fixtures for the device tests: an emulated MX-106 on a pseudo-terminal, a client on it."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from paddy.devices.dynamixel.client import BusConfig, ServoClient
from paddy.devices.dynamixel.packet import Protocol
from paddy.devices.emulators.mx106 import Mx106, Mx106Emulator

REPLY_TIMEOUT_MS = 100.0
"""The client's wait for a reply in these tests: the emulator's thread shares the GIL with
the SDK's receive loop, which spins, so a reply can take a few switch intervals (5 ms)."""


def _bus(emulator: Mx106Emulator, **change: object) -> BusConfig:
    return BusConfig(**{"port": emulator.path, "protocol": emulator.servo.protocol.value,
                        "reply_timeout_ms": REPLY_TIMEOUT_MS, **change})


@pytest.fixture
def bus_of() -> Callable[..., BusConfig]:
    """`bus_of(emulator, **change)`: the bus config of a client for `emulator`."""
    return _bus


@pytest.fixture(params=[Protocol.ONE, Protocol.TWO], ids=["p1", "p2"])
def protocol(request: pytest.FixtureRequest) -> Protocol:
    return request.param


@pytest.fixture
def start_servo(tmp_path: Path) -> Iterator[Callable[..., Mx106Emulator]]:
    """Start an emulated MX-106 (keyword arguments for `Mx106`) on a pty behind the stable
    symlink tmp_path/ttyDXL; stopped at the end of the test."""
    started: list[Mx106Emulator] = []

    def start(protocol: Protocol, *, realtime: bool = True, **servo: object) -> Mx106Emulator:
        emulator = Mx106Emulator(Mx106(protocol, **servo), realtime=realtime,
                                 link_path=tmp_path / "ttyDXL")
        started.append(emulator.start())
        return emulator

    yield start
    for emulator in started:
        emulator.stop()


@pytest.fixture
def servo(start_servo: Callable[..., Mx106Emulator], protocol: Protocol) -> Mx106Emulator:
    """An emulated servo in real time, in the test's protocol."""
    return start_servo(protocol)


@pytest.fixture
def client(servo: Mx106Emulator) -> Iterator[ServoClient]:
    """A client opened on `servo` (same protocol, ID 1)."""
    client = ServoClient(_bus(servo))
    client.open()
    yield client
    client.close()
