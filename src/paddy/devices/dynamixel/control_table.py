"""The MX-106's control tables: the MX-106R as shipped (Protocol 1.0, model 320) and the
MX-106(2.0) after its firmware change (Protocol 2.0, model 321), as data (DEVICES.md 3.4,
ROBOTIS e-Manual /dxl/mx/mx-106/ and /dxl/mx/mx-106-2/).

Each register: address, size in bytes (little-endian), whether it may be written, whether it
lives in EEPROM (written only with torque off), its value at power-up and whether it is
signed. The client reads and writes by name; the emulator keeps a table's bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from paddy.devices.dynamixel.packet import Protocol

TICKS_PER_REV = 4096
"""AS5045 encoder: 0.088 deg per tick, position 0..4095 over one turn (CCW increasing)."""
RAD_PER_TICK = 2.0 * math.pi / TICKS_PER_REV
STALL_TORQUE_NM = 8.4
"""MX-106 stall torque at 12 V (DEVICES.md 3.1), N m."""
STALL_CURRENT_A = 5.2
"""MX-106 stall current at 12 V, A."""
NO_LOAD_SPEED_RPM = 45.0
"""MX-106 no-load speed at 12 V, rpm (the seed's "345 RPM" is a typo, DEVICES.md 1)."""


@dataclass(frozen=True)
class Register:
    address: int
    size: int
    """Bytes, 1, 2 or 4, little-endian."""
    writable: bool = False
    eeprom: bool = False
    initial: int = 0
    signed: bool = False

    def decode(self, data: bytes) -> int:
        return int.from_bytes(data[: self.size], "little", signed=self.signed)

    def encode(self, value: int) -> bytes:
        """The register's bytes; ValueError if `value` does not fit its size."""
        try:
            return value.to_bytes(self.size, "little", signed=self.signed)
        except OverflowError as exc:
            raise ValueError(f"{value} does not fit {self.size} byte(s)") from exc


@dataclass(frozen=True)
class ControlTable:
    protocol: Protocol
    model_number: int
    registers: dict[str, Register]
    size: int
    """Bytes of the table (the last register's end)."""

    def __getitem__(self, name: str) -> Register:
        return self.registers[name]

    def span(self, names: tuple[str, ...]) -> tuple[int, int]:
        """(first address, length) of one READ that covers every named register."""
        regs = [self.registers[n] for n in names]
        start = min(r.address for r in regs)
        return start, max(r.address + r.size for r in regs) - start

    def covering(self, address: int, length: int) -> list[Register]:
        """Registers that overlap address..address+length-1."""
        end = address + length
        return [
            r for r in self.registers.values() if r.address < end and address < r.address + r.size
        ]


def _table(protocol: Protocol, model: int, rows: dict[str, Register]) -> ControlTable:
    size = max(r.address + r.size for r in rows.values())
    return ControlTable(protocol, model, rows, size)


def _ee(address: int, size: int, initial: int = 0, *, writable: bool = True) -> Register:
    return Register(address, size, writable=writable, eeprom=True, initial=initial)


def _ram(address: int, size: int, initial: int = 0, *, writable: bool = True,
         signed: bool = False) -> Register:
    return Register(address, size, writable=writable, initial=initial, signed=signed)


MX106_P1 = _table(Protocol.ONE, 320, {
    "model_number": _ee(0, 2, 320, writable=False),
    "firmware_version": _ee(2, 1, 41, writable=False),
    "id": _ee(3, 1, 1),
    "baud_rate": _ee(4, 1, 34),  # 2 000 000 / (34 + 1) = 57 143 bps, nominally 57 600
    "return_delay_time": _ee(5, 1, 250),  # 2 us units
    "cw_angle_limit": _ee(6, 2, 0),
    "ccw_angle_limit": _ee(8, 2, 4095),
    "drive_mode": _ee(10, 1, 0),
    "temperature_limit": _ee(11, 1, 80),  # deg C
    "min_voltage_limit": _ee(12, 1, 60),  # 0.1 V
    "max_voltage_limit": _ee(13, 1, 160),  # 0.1 V
    "max_torque": _ee(14, 2, 1023),  # 0.1 % of stall torque
    "status_return_level": _ee(16, 1, 2),
    "alarm_led": _ee(17, 1, 36),
    "shutdown": _ee(18, 1, 36),  # error bits that turn the torque off: overheating, overload
    "multi_turn_offset": _ee(20, 2, 0),
    "resolution_divider": _ee(22, 1, 1),
    "torque_enable": _ram(24, 1),
    "led": _ram(25, 1),
    "d_gain": _ram(26, 1),
    "i_gain": _ram(27, 1),
    "p_gain": _ram(28, 1, 32),
    "goal_position": _ram(30, 2),
    "moving_speed": _ram(32, 2),  # 0.114 rpm units, 0 = as fast as it goes
    "torque_limit": _ram(34, 2, 1023),
    "present_position": _ram(36, 2, writable=False),
    "present_speed": _ram(38, 2, writable=False),  # 0.114 rpm units, bit 10 = CW
    "present_load": _ram(40, 2, writable=False),  # 0.1 % of max torque, bit 10 = CW
    "present_voltage": _ram(42, 1, writable=False),  # 0.1 V
    "present_temperature": _ram(43, 1, writable=False),  # deg C
    "registered": _ram(44, 1, writable=False),
    "moving": _ram(46, 1, writable=False),
    "lock": _ram(47, 1),
    "punch": _ram(48, 2),
    "realtime_tick": _ram(50, 2, writable=False),
    "current": _ram(68, 2),
    "torque_control_mode_enable": _ram(70, 1),
    "goal_torque": _ram(71, 2),
    "goal_acceleration": _ram(73, 1),
})
"""MX-106R, Protocol 1.0, as shipped: EEPROM 0..23, RAM 24..."""

MX106_P2 = _table(Protocol.TWO, 321, {
    "model_number": _ee(0, 2, 321, writable=False),
    "model_information": _ee(2, 4, writable=False),
    "firmware_version": _ee(6, 1, 45, writable=False),
    "id": _ee(7, 1, 1),
    "baud_rate": _ee(8, 1, 1),  # 1 = 57 600 bps
    "return_delay_time": _ee(9, 1, 250),
    "drive_mode": _ee(10, 1, 0),
    "operating_mode": _ee(11, 1, 3),  # 3 = position control
    "secondary_id": _ee(12, 1, 255),
    "protocol_type": _ee(13, 1, 2),
    "homing_offset": _ee(20, 4),
    "moving_threshold": _ee(24, 4, 10),
    "temperature_limit": _ee(31, 1, 80),
    "max_voltage_limit": _ee(32, 2, 160),
    "min_voltage_limit": _ee(34, 2, 95),
    "pwm_limit": _ee(36, 2, 885),
    "current_limit": _ee(38, 2, 2047),  # 3.36 mA units
    "acceleration_limit": _ee(40, 4, 32767),
    "velocity_limit": _ee(44, 4, 360),  # 0.229 rpm units (DEVICES.md 3.4)
    "max_position_limit": _ee(48, 4, 4095),
    "min_position_limit": _ee(52, 4, 0),
    "shutdown": _ee(63, 1, 52),  # overheating, electrical shock, overload
    "torque_enable": _ram(64, 1),
    "led": _ram(65, 1),
    "status_return_level": _ram(68, 1, 2),
    "registered_instruction": _ram(69, 1, writable=False),
    "hardware_error_status": _ram(70, 1, writable=False),
    "velocity_i_gain": _ram(76, 2, 1920),
    "velocity_p_gain": _ram(78, 2, 100),
    "position_d_gain": _ram(80, 2),
    "position_i_gain": _ram(82, 2),
    "position_p_gain": _ram(84, 2, 850),
    "feedforward_2nd_gain": _ram(88, 2),
    "feedforward_1st_gain": _ram(90, 2),
    "bus_watchdog": _ram(98, 1, signed=True),  # 20 ms units, 0 off, -1 = it fired
    "goal_pwm": _ram(100, 2, signed=True),
    "goal_current": _ram(102, 2, signed=True),
    "goal_velocity": _ram(104, 4, signed=True),
    "profile_acceleration": _ram(108, 4),
    "profile_velocity": _ram(112, 4),  # 0.229 rpm units, 0 = as fast as it goes
    "goal_position": _ram(116, 4, signed=True),
    "realtime_tick": _ram(120, 2, writable=False),
    "moving": _ram(122, 1, writable=False),
    "moving_status": _ram(123, 1, writable=False),
    "present_pwm": _ram(124, 2, writable=False, signed=True),
    "present_current": _ram(126, 2, writable=False, signed=True),  # 3.36 mA units
    "present_velocity": _ram(128, 4, writable=False, signed=True),  # 0.229 rpm units
    "present_position": _ram(132, 4, writable=False, signed=True),
    "velocity_trajectory": _ram(136, 4, writable=False, signed=True),
    "position_trajectory": _ram(140, 4, writable=False, signed=True),
    "present_input_voltage": _ram(144, 2, writable=False),  # 0.1 V
    "present_temperature": _ram(146, 1, writable=False),
})
"""MX-106(2.0), Protocol 2.0 (the X-series layout): EEPROM 0..63, RAM 64..."""

TABLES = {Protocol.ONE: MX106_P1, Protocol.TWO: MX106_P2}

POSITION_LIMITS = {
    Protocol.ONE: ("cw_angle_limit", "ccw_angle_limit"),
    Protocol.TWO: ("min_position_limit", "max_position_limit"),
}
"""(low, high) goal-position limit registers, EEPROM (P1: both 0 would mean wheel mode)."""


def ticks(position_rad: float) -> int:
    """Encoder ticks of a position on 0..2 pi, nearest, within 0..4095."""
    return min(max(round(position_rad / RAD_PER_TICK), 0), TICKS_PER_REV - 1)
