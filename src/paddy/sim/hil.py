"""Hardware in the loop: the tractor's devices emulated around the plant, spoken to in their
own bytes (issue 12).

The simulator node in devices mode gives each GNSS/INS sample to an emulated Ellipse-D on a
pseudo-terminal (sbgECom frames, `paddy.devices.emulators.ellipse`), and takes the steering
and the throttle from what the drivers wrote to an emulated EPS board on a CAN bus
(`emulators.eps_board`) and an emulated MX-106R on a pseudo-terminal (`emulators.mx106`).
The drivers (`paddy_drivers`: ellipse, eps, throttle) talk to them as they would to the
tractor's. The emulators run on simulated time: the plant advances them one sensor period
at a time, and the board measures the plant's wheel angle. The throttle the servo was sent
becomes the plant's target speed (`Throttle.throttle_at` x `full_speed_mps`); the plant's
own first-order speed response stands for the hand throttle's.

What no driver carries yet (direction, hitch and wings: their interfaces on the TX853 are
not known, DEVICES.md 4.5) still comes from the command the simulator receives.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from paddy.devices.can_bus import CanBusConfig, open_bus
from paddy.devices.dynamixel.packet import Protocol
from paddy.devices.emulators.ellipse import EllipseEmulator, PtyEllipse
from paddy.devices.emulators.eps_board import EpsBoard
from paddy.devices.emulators.mx106 import Mx106, Mx106Emulator
from paddy.geo import Georeference
from paddy.machine import Machine
from paddy.signals import PoseSample, VehicleCommand
from paddy.sim.vehicle import VehicleState

HIL_CAN_GROUP = "239.74.163.2"
"""IPv4 multicast group of the emulated CAN bus (python-can's udp_multicast)."""
DEVICES = ("EPS board", "throttle servo")
"""The devices a period's answer writes."""
BOARD_STEP_S = 0.005
"""Step of the EPS board within one sensor period (its status goes out at its own rate)."""


@dataclass(frozen=True, kw_only=True)
class HilConfig:
    """Where the emulated devices are reached (the drivers' ports and bus)."""

    ellipse_port: str = field(default="/tmp/paddy-hil/ellipse", metadata={"read_only": True})
    """Symlink to the emulated Ellipse's pseudo-terminal (the ellipse driver's port)."""
    servo_port: str = field(default="/tmp/paddy-hil/throttle", metadata={"read_only": True})
    """Symlink to the emulated servo's pseudo-terminal (the throttle driver's bus.port)."""
    servo_protocol: int = field(default=1, metadata={"range": (1, 2), "read_only": True})
    """Dynamixel protocol the emulated servo speaks (1: as shipped)."""
    servo_id: int = field(default=1, metadata={"range": (0, 252), "read_only": True})
    crs: str = field(default="EPSG:5186", metadata={"read_only": True})
    """Projected CRS of the map frame until a route gives one (the Ellipse speaks latitude
    and longitude; the ellipse driver must be given the same frame)."""
    origin_easting: float = field(default=200_000.0, metadata={"range": (-1e8, 1e8)})
    """Map origin in `crs`, m (by default the projection's own: 38 N, 127 E)."""
    origin_northing: float = field(default=600_000.0, metadata={"range": (-1e8, 1e8)})
    """Map origin in `crs`, m."""
    can: CanBusConfig = field(default_factory=lambda: CanBusConfig(
        interface="udp_multicast", channel=HIL_CAN_GROUP))
    """The EPS board's bus (udp_multicast: the eps driver runs in another process)."""


class HilDevices:
    """The Ellipse-D, the EPS board and the throttle servo of `machine`, emulated; positions
    in the map frame of `config` until `set_georeference`. A context manager: `close()`
    unplugs them."""

    def __init__(self, machine: Machine, config: HilConfig, start: VehicleState) -> None:
        self.machine = machine
        georef = Georeference(config.origin_easting, config.origin_northing, config.crs)
        for port in (config.ellipse_port, config.servo_port):
            Path(port).parent.mkdir(parents=True, exist_ok=True)
        self.ellipse = PtyEllipse(EllipseEmulator(georef, machine.ins.lever_arm_m),
                                  Path(config.ellipse_port))
        self._bus = open_bus(config.can, bitrate_bps=machine.eps.can_bitrate_bps,
                             can_filters=[])
        self.board = EpsBoard(self._bus, machine, angle_rad=start.steer)
        servo = Mx106(Protocol(config.servo_protocol), servo_id=config.servo_id,
                      position_rad=machine.throttle.idle_rad)
        self.servo = Mx106Emulator(servo, realtime=False,
                                   link_path=Path(config.servo_port)).start()
        self._marks = (0, 0)

    def __enter__(self) -> HilDevices:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self.servo.stop()
        self.ellipse.unplug()
        self._bus.shutdown()

    def set_georeference(self, georef: Georeference) -> None:
        """The map frame from now on (a route's; it must have a CRS)."""
        self.ellipse.emulator.georef = georef

    def sense(self, truth: VehicleState, sample: PoseSample | None, period_s: float) -> None:
        """One sensor period begins: the devices move on by `period_s` (the board measuring
        the plant's wheel angle), and the Ellipse sends the logs of `sample` (none in a
        dropout). From now on `answered` waits for the drivers' next writes."""
        self.servo.advance(period_s)
        self.board.set_angle(truth.steer)
        steps = max(1, round(period_s / BOARD_STEP_S))
        for _ in range(steps):
            self.board.advance(period_s / steps)
        if sample is not None:
            self.ellipse.step(sample, yaw_rate=truth.yaw_rate)
        self._marks = (self.board.commands, self._goal_writes())

    def _goal_writes(self) -> int:
        with self.servo.lock:
            return self.servo.servo.goal_writes

    def unanswered(self) -> list[str]:
        """The devices not written since the period began ('EPS board', 'throttle servo')."""
        self.board.advance(0.0)  # takes the frames received
        written = (self.board.commands > self._marks[0], self._goal_writes() > self._marks[1])
        return [name for name, done in zip(DEVICES, written, strict=True) if not done]

    def answered(self) -> bool:
        """Whether both the EPS board and the servo were written since the period began."""
        return not self.unanswered()

    def command(self, received: VehicleCommand) -> VehicleCommand:
        """`received` with the steering and the speed the devices were given: the board's
        target (NaN, hold, while it is not steering) and the servo's goal as a throttle."""
        target = self.board.target_rad
        with self.servo.lock:
            goal = self.servo.servo.goal_rad
        throttle = self.machine.throttle.throttle_at(goal)
        return dataclasses.replace(
            received, steering_rad=math.nan if target is None else target,
            throttle=throttle, speed_mps=throttle * self.machine.throttle.full_speed_mps,
        )
