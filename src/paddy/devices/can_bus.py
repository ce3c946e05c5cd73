"""Opening a CAN bus with python-can from settings, and reading bus-off from error frames.

On the tractor the interface is `socketcan` (`can0`; its bit rate is set outside the program,
`ip link set can0 type can bitrate 500000 restart-ms 100`); interfaces that set the bit rate
themselves (pcan, kvaser, slcan, ...) take `bitrate_bps`. Tests use `virtual` (one process)
and, between processes, `udp_multicast` (needs `msgpack`, python-can's `multicast` extra).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import can

from paddy.errors import ConfigError, require_numbers

MAX_BITRATE_BPS = 1_000_000
"""Classic CAN's highest bit rate."""
CAN_ERR_BUSOFF = 0x40
"""Error-frame class bit of a controller gone bus-off (linux/can/error.h)."""


@dataclass(frozen=True, kw_only=True)
class CanBusConfig:
    interface: str = field(default="socketcan", metadata={"read_only": True})
    """python-can interface: socketcan on the tractor, virtual or udp_multicast in tests."""
    channel: str = field(default="can0", metadata={"read_only": True})
    """The interface's channel (can0; a virtual bus name; a multicast group)."""
    bitrate_bps: int | None = field(default=None, metadata={"read_only": True})
    """Bit rate for interfaces that set it; None (-1): the machine's eps.can_bitrate_bps."""
    udp_port: int | None = field(default=None, metadata={"read_only": True})
    """udp_multicast only: the UDP port (one per simultaneous run); None (-1): python-can's."""
    retry_s: float = field(default=1.0, metadata={"range": (0.05, 30.0)})
    """While the bus is down, try to reopen it this often, s."""

    def __post_init__(self) -> None:
        require_numbers(self, "can", positive=("retry_s",))
        if self.bitrate_bps is not None and not 0 < self.bitrate_bps <= MAX_BITRATE_BPS:
            raise ConfigError(f"can bitrate_bps must lie in 1..{MAX_BITRATE_BPS}, got "
                              f"{self.bitrate_bps}")
        if self.udp_port is not None and not 0 < self.udp_port < 65536:
            raise ConfigError(f"can udp_port must lie in 1..65535, got {self.udp_port}")


def open_bus(
    config: CanBusConfig, *, bitrate_bps: int, can_filters: list[dict[str, Any]],
) -> can.BusABC:
    """The bus these settings name, passing only `can_filters`; `bitrate_bps` unless the
    settings give their own. Raises can.CanError or OSError when it cannot be opened."""
    options: dict[str, Any] = {}
    if config.interface == "udp_multicast" and config.udp_port is not None:
        options["port"] = config.udp_port
    return can.Bus(
        interface=config.interface, channel=config.channel,
        bitrate=config.bitrate_bps or bitrate_bps, can_filters=can_filters, **options,
    )


def is_bus_off(frame: can.Message) -> bool:
    """Whether `frame` is the error frame of a controller gone bus-off."""
    return frame.is_error_frame and bool(frame.arbitration_id & CAN_ERR_BUSOFF)
