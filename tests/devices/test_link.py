"""A device link reopens a lost device by itself, at most every retry_s, and says why it is down."""

from __future__ import annotations

import pytest

from paddy.devices.link import DeviceLink


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


class Device:
    """A device that is plugged in or not; counts how often it was opened and closed."""

    def __init__(self) -> None:
        self.present, self.attempts, self.opened, self.closed = True, 0, 0, 0

    def open(self) -> str:
        self.attempts += 1
        if not self.present:
            raise FileNotFoundError(2, "No such file or directory: '/dev/ttyUSB0'")
        self.opened += 1
        return f"port{self.opened}"

    def close(self, port: str) -> None:
        self.closed += 1
        raise OSError("device gone")  # closing a vanished device may fail: ignored


@pytest.fixture
def rig():
    clock, device = FakeClock(), Device()
    return clock, device, DeviceLink(device.open, device.close, retry_s=0.5, clock=clock)


def test_the_first_request_opens_the_device(rig):
    _, device, link = rig
    assert not link.connected and link.reason == "not opened yet"
    assert link.port() == "port1" and link.port() == "port1"
    assert link.connected and link.reason == "" and link.connects == 1 and device.opened == 1


def test_a_lost_device_is_closed_and_reopened_after_retry_s(rig):
    clock, device, link = rig
    link.port()
    link.lost("read failed: EIO")
    assert not link.connected and link.reason == "read failed: EIO" and link.losses == 1
    assert device.closed == 1
    clock.now = 0.4
    assert link.port() is None and device.opened == 1  # not before retry_s
    assert link.down_s() == pytest.approx(0.4)
    clock.now = 0.5
    assert link.port() == "port2" and link.connects == 2 and link.down_s() == 0.0


def test_an_absent_device_is_tried_every_retry_s_with_its_reason(rig):
    clock, device, link = rig
    device.present = False
    assert link.port() is None
    assert link.reason.startswith("FileNotFoundError: ") and "/dev/ttyUSB0" in link.reason
    for step in range(1, 21):  # asked every 0.1 s for 2 s
        clock.now = 0.1 * step
        assert link.port() is None
    assert device.attempts == 1 + 4  # at 0, 0.5, 1.0, 1.5, 2.0
    device.present = True
    clock.now = 2.5
    assert link.port() == "port1" and link.connects == 1


def test_errors_other_than_the_declared_ones_are_not_swallowed():
    def broken() -> str:
        raise ValueError("a bug, not a vanished device")

    link = DeviceLink(broken, lambda port: None, retry_s=1.0)
    with pytest.raises(ValueError):
        link.port()


def test_retry_s_must_be_positive():
    with pytest.raises(ValueError, match="retry_s must be > 0"):
        DeviceLink(lambda: None, lambda port: None, retry_s=0.0)
