"""A device connection that comes back by itself.

A serial adapter is unplugged, a CAN bus goes bus-off, a pseudo-terminal closes: the driver
must not die, block or publish stale data, and it must pick the device up again when it
returns. `DeviceLink` holds the open port, notes why it was lost, and reopens it at most every
`retry_s` when the driver next asks for it (DEVICES.md sec. 5.2: a lost device is reported and
leads to the safe state; reconnecting restores the data, never the motion, which stays
latched until re-enabled).
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from typing import Generic, TypeVar

Port = TypeVar("Port")


class DeviceLink(Generic[Port]):
    """The open port of one device, or why there is none.

    `open()` returns a new open port or raises one of `errors`; `close(port)` releases it
    (its own errors are ignored: the device may already be gone). Times are seconds on
    `clock` (monotonic by default)."""

    def __init__(
        self, open: Callable[[], Port], close: Callable[[Port], None], *, retry_s: float,
        errors: tuple[type[BaseException], ...] = (OSError,),
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not retry_s > 0.0:
            raise ValueError(f"retry_s must be > 0, got {retry_s}")
        self._open, self._close, self._errors, self._clock = open, close, errors, clock
        self.retry_s = retry_s
        self._port: Port | None = None
        self._next_try_s = -math.inf
        self._down_since_s: float | None = clock()
        self.reason = "not opened yet"
        """Why the device is down (the last error), or '' while connected."""
        self.connects = 0
        """How many times the device was opened."""
        self.losses = 0
        """How many times an open device was lost."""

    @property
    def connected(self) -> bool:
        return self._port is not None

    def port(self) -> Port | None:
        """The open port; while down, one attempt to open it if `retry_s` has passed since
        the last (None while it stays down)."""
        if self._port is not None:
            return self._port
        now = self._clock()
        if now < self._next_try_s:
            return None
        self._next_try_s = now + self.retry_s
        try:
            self._port = self._open()
        except self._errors as exc:
            self.reason = _one_line(exc)
            return None
        self.connects += 1
        self.reason, self._down_since_s = "", None
        return self._port

    def lost(self, reason: str) -> None:
        """The device failed (`reason`, one line): close it; reconnect after `retry_s`."""
        port, self._port = self._port, None
        if port is not None:
            self.losses += 1
            self._down_since_s = self._clock()
            self._next_try_s = self._down_since_s + self.retry_s
            with contextlib.suppress(Exception):  # a vanished device may fail to close
                self._close(port)
        self.reason = reason

    def close(self) -> None:
        """Release the port for good (node shutdown)."""
        self.lost("closed")

    def down_s(self) -> float:
        """Seconds the device has been down (0 while connected)."""
        return 0.0 if self._down_since_s is None else self._clock() - self._down_since_s


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
