"""An EPS board emulator and the host's steering on one in-process virtual CAN bus, stepped in
emulated time (shared by the EPS tests)."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass

import can

from paddy.devices.emulators.eps_board import EpsBoard, EpsBoardConfig
from paddy.devices.eps.steering import EpsConfig, EpsSteering, SteeringRequest
from paddy.machine import Machine, default_machine

_channels = itertools.count()


def virtual_bus_pair() -> tuple[can.BusABC, can.BusABC]:
    """Two ends of a fresh virtual CAN bus of this process."""
    channel = f"eps-test-{next(_channels)}"
    return (can.Bus(interface="virtual", channel=channel),
            can.Bus(interface="virtual", channel=channel))


@dataclass
class EpsRig:
    """Host steering + emulated board; `step` sends the host's command for the period, steps
    the board and takes in its status."""

    machine: Machine
    steering: EpsSteering
    board: EpsBoard
    host_bus: can.BusABC
    board_bus: can.BusABC
    now_s: float = 0.0

    def step(self, request: SteeringRequest | None, dt_s: float = 0.02) -> None:
        self.host_bus.send(self.steering.command_frame(request, self.now_s))
        self.listen(dt_s)

    def listen(self, dt_s: float = 0.02) -> None:
        """Step the board without a command; take in its status."""
        self.board.advance(dt_s)
        self.now_s += dt_s
        while (frame := self.host_bus.recv(0.0)) is not None:
            self.steering.receive(frame, self.now_s)

    def run(self, request: SteeringRequest | None, seconds: float, dt_s: float = 0.02) -> None:
        for _ in range(round(seconds / dt_s)):
            self.step(request, dt_s)

    def close(self) -> None:
        self.host_bus.shutdown()
        self.board_bus.shutdown()


def eps_rig(
    config: EpsConfig | None = None, board_config: EpsBoardConfig | None = None,
) -> Iterator[EpsRig]:
    """A rig, its buses shut down afterwards (use as a fixture body: `yield from`)."""
    machine = default_machine()
    host_bus, board_bus = virtual_bus_pair()
    rig = EpsRig(machine, EpsSteering(config or EpsConfig(), machine),
                 EpsBoard(board_bus, machine, config=board_config), host_bus, board_bus)
    host_bus.set_filters(rig.steering.protocol.status.can_filters)
    yield rig
    rig.close()
