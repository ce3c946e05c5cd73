"""An emulated MX-106R throttle servo answering Dynamixel packets on a pseudo-terminal.

`Mx106` is the servo: its control table (EEPROM and RAM bytes, model 320 in Protocol 1.0,
321 in 2.0), the instructions it executes (PING, READ, WRITE, REBOOT), and its motion when
`advance(dt)` is called: the present position moves toward the goal at the moving speed
(P1 Moving Speed / P2 Profile Velocity, 0 = the no-load speed, 45 rpm at 12 V), the load
is a constant holding load against the cable, the hardware faults (overheating above the
temperature limit, input voltage outside its limits, an injected overload) switch the torque
off as the shutdown register says, and the P2 bus watchdog (address 98) stops it when no instruction
came within its time. Left out: REG_WRITE/ACTION, SYNC/BULK instructions, the return delay,
status return level, multi-turn and the non-position operating modes.

`Mx106Emulator` puts one on a pty (`pty.openpty`; a client opens `path`): a thread parses the
instructions with the project's own codec, answers with status packets, and (real time)
advances the servo by the wall clock, or leaves that to a simulator calling `advance(dt)`
(`realtime=False`). It can drop or corrupt replies and be unplugged (the pty vanishes) and
plugged back; with `link_path` the client opens a stable symlink to the current pty, like a
/dev/serial/by-id/ name.
"""

from __future__ import annotations

import contextlib
import math
import os
import pty
import select
import threading
import time
import tty
from pathlib import Path

from paddy.devices.dynamixel.control_table import (
    NO_LOAD_SPEED_RPM,
    RAD_PER_TICK,
    STALL_CURRENT_A,
    TABLES,
    TICKS_PER_REV,
    Register,
)
from paddy.devices.dynamixel.faults import (
    ALERT,
    HardwareError,
    P1PacketError,
    P2PacketError,
)
from paddy.devices.dynamixel.packet import (
    BROADCAST_ID,
    Command,
    Instruction,
    PacketReader,
    Protocol,
    Reply,
    encode,
)

ARRIVED_TICKS = 1.0
"""Present position this close to the goal (ticks) counts as arrived (Moving = 0)."""
WATCHDOG_UNIT_S = 0.020
"""P2 bus watchdog unit (DEVICES.md 3.5)."""
POLL_S = 0.002
"""The emulator thread's wait for bytes before it advances a real-time servo again."""


class _RefusalError(Exception):
    """An instruction the servo refuses: the error byte's packet part, per protocol."""

    def __init__(self, p1: P1PacketError, p2: P2PacketError) -> None:
        super().__init__(p1, p2)
        self.p1, self.p2 = p1, p2


class Mx106:
    """The servo's table and physics, without I/O (not thread-safe: the emulator locks it)."""

    def __init__(
        self,
        protocol: Protocol = Protocol.ONE,
        *,
        servo_id: int = 1,
        position_rad: float = math.pi,
        no_load_speed_rpm: float = NO_LOAD_SPEED_RPM,
        holding_load: float = 0.1,
        voltage_v: float = 12.0,
        temperature_c: float = 40.0,
    ) -> None:
        self.protocol = protocol
        self.table = TABLES[protocol]
        self.no_load_speed_rpm = no_load_speed_rpm
        self.holding_load = holding_load
        """Signed fraction of the stall torque the servo holds against the cable's pull
        while torque is on (+ = CCW)."""
        self.voltage_v = voltage_v
        self.temperature_c = temperature_c
        self.overload = False
        """An injected overload: load beyond the maximum torque (see `advance`)."""
        self.goal_writes = 0
        """Goal positions written (a simulator tells a fresh command by it)."""
        self.clock_s = 0.0
        self._memory = bytearray(self.table.size)
        for name, register in self.table.registers.items():
            self._set(name, register.initial)
        self._set("id", servo_id)
        self._position_ticks = position_rad / RAD_PER_TICK
        self._set("goal_position", round(self._position_ticks))
        self._last_instruction_s = 0.0
        self._latched = HardwareError(0)  # P2 Hardware Error Status, kept until REBOOT
        self.advance(0.0)

    # -- what a simulator or a test looks at ------------------------------------------

    @property
    def servo_id(self) -> int:
        return self.get("id")

    @property
    def position_rad(self) -> float:
        return self._position_ticks * RAD_PER_TICK

    @property
    def goal_rad(self) -> float:
        """The goal position written last, rad."""
        return self.get("goal_position") * RAD_PER_TICK

    @property
    def torque_on(self) -> bool:
        return bool(self.get("torque_enable"))

    @property
    def hardware_errors(self) -> HardwareError:
        """Faults present now (P1) or latched until REBOOT (P2)."""
        return self._latched if self.protocol is Protocol.TWO else self._conditions()

    def get(self, name: str) -> int:
        register = self.table[name]
        return register.decode(self._memory[register.address :])

    # -- physics ------------------------------------------------------------------------

    def advance(self, dt_s: float) -> None:
        """Move the servo on by `dt_s` seconds: watchdog, faults, motion, present values."""
        self.clock_s += dt_s
        self._watch()
        self._shut_down_on_faults()
        goal = float(self.get("goal_position"))
        step = self._speed_ticks_s() * dt_s if self.torque_on else 0.0
        error = goal - self._position_ticks
        moved = math.copysign(min(abs(error), step), error)
        self._position_ticks += moved
        moving = self.torque_on and abs(goal - self._position_ticks) > ARRIVED_TICKS
        velocity_rpm = (moved / dt_s if dt_s > 0 else 0.0) / TICKS_PER_REV * 60.0
        load = self.holding_load if self.torque_on else 0.0
        if self.overload:
            load = 1.2  # beyond the maximum torque: the fault it stands for
        self._present(round(self._position_ticks), velocity_rpm, load, moving)

    def _speed_ticks_s(self) -> float:
        if self.protocol is Protocol.ONE:
            rpm = self.get("moving_speed") * 0.114
        else:
            rpm = self.get("profile_velocity") * 0.229
        if rpm <= 0.0 or rpm > self.no_load_speed_rpm:
            rpm = self.no_load_speed_rpm
        return rpm / 60.0 * TICKS_PER_REV

    def _present(self, ticks: int, velocity_rpm: float, load: float, moving: bool) -> None:
        self._set("present_position", min(max(ticks, 0), TICKS_PER_REV - 1))
        self._set("present_temperature", round(self.temperature_c))
        self._set("moving", int(moving))
        self._set("realtime_tick", round(self.clock_s * 1000.0) % 32768)
        if self.protocol is Protocol.ONE:
            self._set("present_speed", _sign_magnitude(velocity_rpm / 0.114))
            self._set("present_load", _sign_magnitude(load * 1000.0))
            self._set("present_voltage", round(self.voltage_v * 10.0))
        else:
            self._set("present_velocity", round(velocity_rpm / 0.229))
            self._set("present_current", round(load * STALL_CURRENT_A / 0.00336))
            self._set("present_input_voltage", round(self.voltage_v * 10.0))
            self._set("hardware_error_status", int(self._latched))

    def _conditions(self) -> HardwareError:
        """Faults the servo sees now."""
        faults = HardwareError(0)
        if self.temperature_c > self.get("temperature_limit"):
            faults |= HardwareError.OVERHEATING
        if not self.get("min_voltage_limit") <= self.voltage_v * 10.0 <= self.get(
                "max_voltage_limit"):
            faults |= HardwareError.INPUT_VOLTAGE
        if self.overload:
            faults |= HardwareError.OVERLOAD
        return faults

    def _shut_down_on_faults(self) -> None:
        """Torque off on a fault the shutdown register names (P2: latched until REBOOT)."""
        shutdown = HardwareError(self.get("shutdown")) & self._conditions()
        if self.protocol is Protocol.TWO:
            self._latched |= shutdown
            shutdown = self._latched
        if shutdown:
            self._set("torque_enable", 0)

    def _watch(self) -> None:
        """P2 bus watchdog: no instruction within its time with torque on -> stop, -1."""
        if self.protocol is not Protocol.TWO or not self.torque_on:
            return
        units = self.get("bus_watchdog")
        if units > 0 and self.clock_s - self._last_instruction_s > units * WATCHDOG_UNIT_S:
            self._set("bus_watchdog", -1)
            self._set("goal_position", round(self._position_ticks))

    # -- instructions -------------------------------------------------------------------

    def handle(self, command: Command) -> Reply | None:
        """Execute an instruction; the status packet to send back (None: no reply)."""
        if command.servo_id not in (self.servo_id, BROADCAST_ID):
            return None
        self._last_instruction_s = self.clock_s
        params = b""
        try:
            if command.instruction == Instruction.PING:
                params = self._ping()
            elif command.instruction == Instruction.READ:
                params = self._read(command.params)
            elif command.instruction == Instruction.WRITE:
                self._write(command.params)
            elif command.instruction == Instruction.REBOOT and self.protocol is Protocol.TWO:
                self._reboot()
            else:
                raise _RefusalError(P1PacketError.INSTRUCTION, P2PacketError.INSTRUCTION)
            packet_error = 0
        except _RefusalError as refusal:
            packet_error = refusal.p1 if self.protocol is Protocol.ONE else refusal.p2
            params = b""
        if command.servo_id == BROADCAST_ID:
            return None
        return Reply(self.servo_id, self._error_byte(int(packet_error)), params)

    def _error_byte(self, packet_error: int) -> int:
        if self.protocol is Protocol.ONE:
            return packet_error | int(self._conditions())
        return packet_error | (ALERT if self._latched else 0)

    def _ping(self) -> bytes:
        if self.protocol is Protocol.ONE:
            return b""
        return self.table["model_number"].encode(self.table.model_number) + bytes(
            (self.get("firmware_version"),))

    def _read(self, params: bytes) -> bytes:
        if self.protocol is Protocol.ONE:
            if len(params) != 2:
                raise _RefusalError(P1PacketError.RANGE, P2PacketError.DATA_LENGTH)
            address, length = params[0], params[1]
        else:
            if len(params) != 4:
                raise _RefusalError(P1PacketError.RANGE, P2PacketError.DATA_LENGTH)
            address, length = params[0] | params[1] << 8, params[2] | params[3] << 8
        if length == 0 or address + length > self.table.size:
            raise _RefusalError(P1PacketError.RANGE, P2PacketError.ACCESS)
        return bytes(self._memory[address : address + length])

    def _write(self, params: bytes) -> None:
        width = 1 if self.protocol is Protocol.ONE else 2
        if len(params) <= width:
            raise _RefusalError(P1PacketError.RANGE, P2PacketError.DATA_LENGTH)
        address = int.from_bytes(params[:width], "little")
        data = params[width:]
        registers = self.table.covering(address, len(data))
        whole = all(address <= r.address and r.address + r.size <= address + len(data)
                    for r in registers)
        if not registers or not whole or address + len(data) > self.table.size:
            raise _RefusalError(P1PacketError.RANGE, P2PacketError.DATA_LENGTH)
        for register in registers:
            self._check_write(register, register.decode(data[register.address - address :]))
        for register in registers:
            self._store(register, register.decode(data[register.address - address :]))

    def _check_write(self, register: Register, value: int) -> None:
        """Refuse what the servo refuses: read-only, EEPROM with torque on (P2) or locked
        (P1), goals outside the limits or while the bus watchdog has fired (P2)."""
        if not register.writable:
            raise _RefusalError(P1PacketError.RANGE, P2PacketError.ACCESS)
        if register.eeprom and (self.get("lock") if self.protocol is Protocol.ONE
                                else self.torque_on):
            raise _RefusalError(P1PacketError.RANGE, P2PacketError.ACCESS)
        if register is self.table["goal_position"]:
            if self.protocol is Protocol.ONE:
                low, high = self.get("cw_angle_limit"), self.get("ccw_angle_limit")
            else:
                low, high = self.get("min_position_limit"), self.get("max_position_limit")
                if self.get("bus_watchdog") == -1:
                    raise _RefusalError(P1PacketError.RANGE, P2PacketError.DATA_RANGE)
            if not low <= value <= high:
                raise _RefusalError(P1PacketError.ANGLE_LIMIT, P2PacketError.DATA_LIMIT)
        if register is self.table["torque_enable"]:
            if value not in (0, 1):
                raise _RefusalError(P1PacketError.RANGE, P2PacketError.DATA_RANGE)
            if value and self.protocol is Protocol.TWO and self._latched:
                raise _RefusalError(P1PacketError.RANGE, P2PacketError.RESULT_FAIL)
        watchdog = self.protocol is Protocol.TWO and register is self.table["bus_watchdog"]
        if watchdog and not 0 <= value <= 127:
            raise _RefusalError(P1PacketError.RANGE, P2PacketError.DATA_RANGE)

    def _store(self, register: Register, value: int) -> None:
        self._memory[register.address : register.address + register.size] = register.encode(
            value)
        if register is self.table["torque_enable"]:
            self._last_instruction_s = self.clock_s
            self._shut_down_on_faults()
        if register is self.table["goal_position"]:
            self.goal_writes += 1

    def _reboot(self) -> None:
        """P2 REBOOT: RAM back to its power-up values (goal at the present position),
        latched faults cleared; a fault still present latches again."""
        for name, register in self.table.registers.items():
            if not register.eeprom and register.writable:
                self._set(name, register.initial)
        self._set("goal_position", round(self._position_ticks))
        self._latched = HardwareError(0)
        self.advance(0.0)

    def _set(self, name: str, value: int) -> None:
        register = self.table[name]
        self._memory[register.address : register.address + register.size] = register.encode(
            value)


def _sign_magnitude(value: float) -> int:
    """P1 speed and load: magnitude in bits 0-9 (saturated), bit 10 for CW (negative)."""
    magnitude = min(round(abs(value)), 1023)
    return magnitude | (0x400 if value < 0 and magnitude else 0)


class Mx106Emulator:
    """An `Mx106` answering on a pseudo-terminal from its own thread (a context manager)."""

    def __init__(
        self,
        servo: Mx106 | None = None,
        *,
        realtime: bool = True,
        link_path: Path | None = None,
    ) -> None:
        self.servo = servo if servo is not None else Mx106()
        self.realtime = realtime
        self.link_path = link_path
        self.lock = threading.Lock()
        """Held while the servo changes; hold it to read several of its values together."""
        self.drop_replies = 0
        """Instructions still to leave unanswered (a dropout)."""
        self.corrupt_replies = 0
        """Replies still to send with a wrong checksum/CRC."""
        self.replies = 0
        self.reader = PacketReader(self.servo.protocol, replies=False)
        self._master: int | None = None
        self._slave: int | None = None
        self._slave_name = ""
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def path(self) -> str:
        """What a client opens: the symlink if one was asked for, else the pty's slave."""
        return str(self.link_path) if self.link_path is not None else self._slave_name

    @property
    def position_rad(self) -> float:
        """The servo's present position (rad), what a simulator turns into a throttle."""
        with self.lock:
            return self.servo.position_rad

    @property
    def plugged(self) -> bool:
        return self._master is not None

    def start(self) -> Mx106Emulator:
        self.plug()
        self._thread = threading.Thread(target=self._serve, name="mx106-emulator", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self.unplug()

    def __enter__(self) -> Mx106Emulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def plug(self) -> None:
        """A fresh pty (a new /dev/pts name), the symlink pointed at it."""
        if self._master is not None:
            return
        master, slave = pty.openpty()
        tty.setraw(slave)  # no echo, no line discipline: bytes pass as they are
        self._slave_name = os.ttyname(slave)
        if self.link_path is not None:
            tmp = self.link_path.with_name(self.link_path.name + ".new")
            tmp.unlink(missing_ok=True)
            tmp.symlink_to(self._slave_name)
            tmp.replace(self.link_path)
        self.reader = PacketReader(self.servo.protocol, replies=False)
        self._slave, self._master = slave, master

    def unplug(self) -> None:
        """The adapter pulled out: the pty closes (the client's reads and writes fail) and
        the symlink goes."""
        master, slave = self._master, self._slave
        self._master = self._slave = None
        if self.link_path is not None:
            self.link_path.unlink(missing_ok=True)
        for fd in (master, slave):
            if fd is not None:
                os.close(fd)

    def advance(self, dt_s: float) -> None:
        """Advance the servo by simulated time (with `realtime=False`)."""
        with self.lock:
            self.servo.advance(dt_s)

    def _serve(self) -> None:
        last = time.monotonic()
        while not self._stop.is_set():
            master = self._master
            data = b""
            if master is None:
                time.sleep(POLL_S)
            else:
                try:
                    ready, _, _ = select.select([master], [], [], POLL_S)
                    data = os.read(master, 4096) if ready else b""
                except OSError:  # unplugged meanwhile
                    data = b""
            with self.lock:
                if self.realtime:
                    now = time.monotonic()
                    self.servo.advance(now - last)
                    last = now
                out = b"".join(self._answer(c) for c, _ in self.reader.feed(data)
                               if isinstance(c, Command))
            if out and master is not None:
                with contextlib.suppress(OSError):  # unplugged meanwhile
                    os.write(master, out)

    def _answer(self, command: Command) -> bytes:
        reply = self.servo.handle(command)
        if reply is None:
            return b""
        if self.drop_replies > 0:
            self.drop_replies -= 1
            return b""
        raw = encode(reply, self.servo.protocol)
        self.replies += 1
        if self.corrupt_replies > 0:
            self.corrupt_replies -= 1
            raw = raw[:-1] + bytes((raw[-1] ^ 0xFF,))
        return raw
