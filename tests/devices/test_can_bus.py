"""Opening the CAN bus from settings, and bus-off from error frames."""

from __future__ import annotations

import can
import pytest

from paddy.devices.can_bus import CanBusConfig, is_bus_off, open_bus
from paddy.errors import ConfigError


def test_the_bus_opens_with_the_filters_given():
    config = CanBusConfig(interface="virtual", channel="can-bus-test")
    filters = [{"can_id": 0x311, "can_mask": 0x7FF, "extended": False}]
    bus = open_bus(config, bitrate_bps=500_000, can_filters=filters)
    sender = can.Bus(interface="virtual", channel="can-bus-test")
    try:
        sender.send(can.Message(arbitration_id=0x310, is_extended_id=False, data=b"\x01"))
        sender.send(can.Message(arbitration_id=0x311, is_extended_id=False, data=b"\x02"))
        assert bus.recv(1.0).arbitration_id == 0x311
        assert bus.recv(0.05) is None
    finally:
        bus.shutdown()
        sender.shutdown()


def test_bus_off_is_an_error_frame_of_class_busoff():
    assert is_bus_off(can.Message(arbitration_id=0x40, is_error_frame=True))
    assert not is_bus_off(can.Message(arbitration_id=0x04, is_error_frame=True))  # ctrl warning
    assert not is_bus_off(can.Message(arbitration_id=0x40, is_extended_id=False))


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"bitrate_bps": 2_000_000}, "bitrate_bps must lie in 1..1000000, got 2000000"),
    ({"udp_port": 0}, "udp_port must lie in 1..65535, got 0"),
])
def test_impossible_bus_settings_are_refused(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        CanBusConfig(**kwargs)
