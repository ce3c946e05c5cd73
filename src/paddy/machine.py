"""The machine: tractor, implements, steering and sensors, as one frozen description.

Every component that needs to know the hardware (planners, tracker, simulator, watchdog,
drivers) is given one `Machine`, loaded from one file (`load_machine`): by default the
dissertation's test platform, a TYM TX853 (63.4 kW, 3421 kg, wheelbase 2.2 m, +-35 deg
steering, minimum turning radius 4 m; SPEC "The machine") with the rotary cultivator
(2.2 m) and the paddy drive harrow (2.4 m folded, 5.64 m unfolded), in the package data
file `paddy/data/machine.yaml`. The classes carry no numbers of their own: the file is the
one place they are written. `Machine.digest` names the description, so that nodes can show
they were given the same machine.

The file is in metres, degrees and seconds; the objects in metres, radians and seconds.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.resources
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from paddy.errors import ConfigError, require_numbers
from paddy.geometry.frames import centre_from_rear_axle, place, rear_axle_from_centre

ROTARY = "rotary"
"""Name of the rotary cultivator in a machine file: the tillage implement (chapter 3), and
the one whose centre the puddling route follows (chapter 4)."""
HARROW = "harrow"
"""Name of the paddy drive harrow with wings: the leveling implement (chapter 4)."""


@dataclass(frozen=True, kw_only=True)
class Tractor:
    """Rigid tractor outline and kinematics, reference point at the rear-axle centre."""

    wheelbase_m: float
    """Distance from rear to front axle."""
    min_turn_radius_m: float
    """Smallest radius of the rear-axle path the tractor can drive (R)."""
    max_steer_rad: float
    """Steering angle limit of the front wheels, either side."""
    length_m: float
    """Overall length of the body outline."""
    width_m: float
    """Overall width of the body outline."""
    rear_overhang_m: float
    """Distance from the rear-axle centre back to the rear of the body."""
    mass_kg: float
    """Operating mass (used by the simulator's slip model)."""

    def __post_init__(self) -> None:
        require_numbers(self, "tractor", positive=(
            "wheelbase_m", "min_turn_radius_m", "length_m", "width_m", "mass_kg"
        ))
        if not 0.0 < self.max_steer_rad < math.pi / 2:
            raise ConfigError(f"max_steer_rad must lie in (0, pi/2), got {self.max_steer_rad!r}")
        if not 0.0 <= self.rear_overhang_m < self.length_m:
            raise ConfigError(
                f"rear_overhang_m {self.rear_overhang_m} must lie in [0, length_m {self.length_m})"
            )
        kinematic_radius = self.wheelbase_m / math.tan(self.max_steer_rad)
        if self.min_turn_radius_m < kinematic_radius - 1e-9:
            raise ConfigError(
                f"min_turn_radius_m {self.min_turn_radius_m} is below what the steering allows "
                f"(wheelbase / tan(max_steer) = {kinematic_radius:.2f} m)"
            )

    def outline(self, x: float, y: float, heading: float) -> np.ndarray:
        """Corners (4x2, map frame) of the body rectangle for a rear-axle pose."""
        rear, front = -self.rear_overhang_m, self.length_m - self.rear_overhang_m
        half = 0.5 * self.width_m
        local = np.array([[rear, -half], [front, -half], [front, half], [rear, half]])
        return place(local, (x, y, heading))


@dataclass(frozen=True, kw_only=True)
class Implement:
    """An implement on the three-point hitch, its centre a rigid point behind the rear axle."""

    name: str
    """Its name in the machine file, e.g. rotary (cultivator) or harrow (paddy drive harrow)."""
    width_m: float
    """Working width with the wings folded (w)."""
    wings_width_m: float | None
    """Working width with the wings unfolded; None for an implement without wings."""
    offset_m: float
    """Distance from the rear-axle centre back to the implement's working centre."""
    depth_m: float
    """Length of the implement along the driving direction (for its outline)."""

    def __post_init__(self) -> None:
        if not self.width_m > 0.0:
            raise ConfigError(f"implement width_m must be positive, got {self.width_m!r}")
        if self.wings_width_m is not None and not self.wings_width_m >= self.width_m:
            raise ConfigError(
                f"wings_width_m {self.wings_width_m} must be at least width_m {self.width_m}"
            )
        if not self.offset_m >= 0.0 or not self.depth_m > 0.0:
            raise ConfigError(
                f"implement offset_m {self.offset_m} must be >= 0 and depth_m {self.depth_m} > 0"
            )

    def working_width(self, wings: bool) -> float:
        """Swath width (m) with the wings unfolded (True) or folded (False)."""
        if wings and self.wings_width_m is not None:
            return self.wings_width_m
        return self.width_m

    def centre_from_rear_axle(self, x: float, y: float, heading: float) -> tuple[float, float]:
        """Implement centre (map frame) for a rear-axle pose; heading is the body yaw."""
        cx, cy = centre_from_rear_axle(x, y, heading, self.offset_m)
        return float(cx), float(cy)

    def rear_axle_from_centre(self, x: float, y: float, heading: float) -> tuple[float, float]:
        """Rear-axle centre (map frame) for an implement-centre position and body yaw."""
        ax, ay = rear_axle_from_centre(x, y, heading, self.offset_m)
        return float(ax), float(ay)

    def outline(self, x: float, y: float, heading: float, *, wings: bool = False) -> np.ndarray:
        """Corners (4x2, map frame) of the implement rectangle around its centre."""
        half_w, half_d = 0.5 * self.working_width(wings), 0.5 * self.depth_m
        local = np.array(
            [[-half_d, -half_w], [half_d, -half_w], [half_d, half_w], [-half_d, half_w]]
        )
        return place(local, (x, y, heading))


@dataclass(frozen=True, kw_only=True)
class Eps:
    """The electric power steering that turns the front wheels (SPEC "Steering")."""

    steer_rate_rad_s: float
    """Slew-rate limit of the front-wheel angle, rad/s."""
    can_bitrate_bps: int
    """Bit rate of its control board's CAN bus."""

    def __post_init__(self) -> None:
        require_numbers(self, "eps", positive=("steer_rate_rad_s", "can_bitrate_bps"))


@dataclass(frozen=True, kw_only=True)
class WheelAngleSensor:
    """The analog front-wheel angle sensor, linear through two calibration points
    (SPEC: 0 V = 100 deg, 2.5 V = 0 deg; which side is positive is not documented)."""

    volts: tuple[float, float]
    """Sensor output at the two calibration points, V."""
    angles_rad: tuple[float, float]
    """Wheel angle at those points, rad."""

    def __post_init__(self) -> None:
        if self.volts[0] == self.volts[1] or self.angles_rad[0] == self.angles_rad[1]:
            raise ConfigError(
                f"wheel_angle_sensor needs two distinct calibration points, got volts "
                f"{list(self.volts)} and angles {list(self.angles_rad)}"
            )

    @property
    def rad_per_volt(self) -> float:
        return (self.angles_rad[1] - self.angles_rad[0]) / (self.volts[1] - self.volts[0])

    def angle_rad(self, volts: float) -> float:
        """Wheel angle (rad) for a sensor output (V)."""
        return self.angles_rad[0] + (volts - self.volts[0]) * self.rad_per_volt

    def volts_at(self, angle_rad: float) -> float:
        """Sensor output (V) at a wheel angle (rad)."""
        return self.volts[0] + (angle_rad - self.angles_rad[0]) / self.rad_per_volt


@dataclass(frozen=True, kw_only=True)
class Throttle:
    """The hand throttle, pulled by a servo through a steel cable (SPEC "Throttle": an
    MX-106R): throttle 0..1 maps linearly to the servo's absolute position between the idle
    and the full-throttle positions, which are calibrated on the tractor."""

    idle_rad: float
    """Servo position at idle (the safe state), rad on the servo's 0..2 pi scale."""
    full_rad: float
    """Servo position at full throttle, rad."""
    full_speed_mps: float
    """Ground speed at full throttle in the working gear, m/s (throttle = speed / this)."""

    def __post_init__(self) -> None:
        require_numbers(self, "throttle", positive=("full_speed_mps",))
        inside = all(0.0 <= a <= 2.0 * math.pi for a in (self.idle_rad, self.full_rad))
        if not inside or self.idle_rad == self.full_rad:
            raise ConfigError(
                f"throttle positions must be distinct and within 0..360 deg, got idle "
                f"{math.degrees(self.idle_rad):g} and full {math.degrees(self.full_rad):g} deg"
            )

    def throttle_for(self, speed_mps: float) -> float:
        """Throttle 0..1 for a ground speed (m/s), clamped."""
        return _unit(speed_mps / self.full_speed_mps)

    def position_rad(self, throttle: float) -> float:
        """Servo position (rad) for a throttle 0..1 (clamped to it)."""
        return self.idle_rad + _unit(throttle) * (self.full_rad - self.idle_rad)

    def throttle_at(self, position_rad: float) -> float:
        """Throttle 0..1 of a servo position (rad), clamped."""
        return _unit((position_rad - self.idle_rad) / (self.full_rad - self.idle_rad))


def _unit(value: float) -> float:
    """`value` clamped to 0..1."""
    return min(max(value, 0.0), 1.0)


@dataclass(frozen=True, kw_only=True)
class Ins:
    """The GNSS/INS (SPEC "GNSS/INS": an SBG Ellipse-D on the roof canopy)."""

    lever_arm_m: tuple[float, float, float]
    """Where the INS reports its position, in base_link (x forward, y left, z up from the
    rear-axle centre on the ground), m."""

    def __post_init__(self) -> None:
        require_numbers(self, "ins")


@dataclass(frozen=True, kw_only=True)
class Machine:
    """The tractor, the implements it can carry, its steering and its sensors."""

    name: str
    """Human name of the machine, e.g. 'TYM TX853'."""
    tractor: Tractor
    implements: tuple[Implement, ...]
    """Every implement the machine carries (`Implement.name`s distinct)."""
    hitch_delay_s: float
    """Time from a hitch command to the implement reaching its new position."""
    wings_delay_s: float
    """Time from a wings command to the wings reaching their new position."""
    eps: Eps
    wheel_angle_sensor: WheelAngleSensor
    throttle: Throttle
    ins: Ins

    def __post_init__(self) -> None:
        require_numbers(self, "machine", non_negative=("hitch_delay_s", "wings_delay_s"))
        names = [i.name for i in self.implements]
        if not names or len(set(names)) != len(names):
            raise ConfigError(f"machine needs implements with distinct names, got {names}")

    def implement(self, name: str) -> Implement:
        """The implement called `name`; ConfigError naming the ones there are otherwise."""
        for implement in self.implements:
            if implement.name == name:
                return implement
        known = ", ".join(i.name for i in self.implements)
        raise ConfigError(f"machine {self.name!r} has no implement {name!r}; it has {known}")

    @functools.cached_property
    def digest(self) -> str:
        """sha256 (hex) of the canonical serialisation: the sorted-key JSON of every value,
        SI units. Equal machines have equal digests, however their files are written."""
        canonical = json.dumps(dataclasses.asdict(self), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()

    @property
    def short_digest(self) -> str:
        """The first 12 hex digits of `digest`, for logs and diagnostics."""
        return self.digest[:12]


DEFAULT_MACHINE_FILE = importlib.resources.files("paddy") / "data" / "machine.yaml"
"""The TX853 description, package data of the core."""


def load_machine(path: str | Path | None = None) -> Machine:
    """The machine described by the YAML file `path`; None (or '') gives the default
    (`DEFAULT_MACHINE_FILE`, read once). ConfigError with one line naming the file and
    what is wrong with it."""
    if not path:
        return default_machine()
    return _read(Path(path))


@functools.cache
def default_machine() -> Machine:
    """The default machine, the TX853 (`DEFAULT_MACHINE_FILE`), loaded once."""
    with importlib.resources.as_file(DEFAULT_MACHINE_FILE) as path:
        return _read(path)


def _read(path: Path) -> Machine:
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(f"machine file {path}: cannot read it ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"machine file {path}: not YAML ({' '.join(str(exc).split())})") from None
    try:
        return machine_from_mapping(data)
    except ConfigError as exc:
        raise ConfigError(f"machine file {path}: {exc}") from None


def machine_from_mapping(data: Any) -> Machine:
    """The machine of a parsed machine file (the layout of `DEFAULT_MACHINE_FILE`)."""
    top = _Section(data, "")
    tractor = top.section("tractor")
    eps = top.section("eps")
    sensor = top.section("wheel_angle_sensor")
    throttle = top.section("throttle")
    ins = top.section("ins")
    implements = top.section("implements")
    machine = Machine(
        name=top.text("name"),
        tractor=Tractor(
            wheelbase_m=tractor.number("wheelbase_m"),
            min_turn_radius_m=tractor.number("min_turn_radius_m"),
            max_steer_rad=math.radians(tractor.number("max_steer_deg")),
            length_m=tractor.number("length_m"),
            width_m=tractor.number("width_m"),
            rear_overhang_m=tractor.number("rear_overhang_m"),
            mass_kg=tractor.number("mass_kg"),
        ),
        implements=tuple(  # by name: the file's order means nothing
            _implement(name, implements.section(name)) for name in sorted(implements.names())
        ),
        hitch_delay_s=top.number("hitch_delay_s"),
        wings_delay_s=top.number("wings_delay_s"),
        eps=Eps(
            steer_rate_rad_s=math.radians(eps.number("steer_rate_deg_s")),
            can_bitrate_bps=int(eps.number("can_bitrate_bps", integer=True)),
        ),
        wheel_angle_sensor=WheelAngleSensor(
            volts=sensor.pair("volts"),
            angles_rad=tuple(math.radians(a) for a in sensor.pair("angles_deg")),
        ),
        throttle=Throttle(
            idle_rad=math.radians(throttle.number("idle_deg")),
            full_rad=math.radians(throttle.number("full_deg")),
            full_speed_mps=throttle.number("full_speed_kmh") / 3.6,
        ),
        ins=Ins(lever_arm_m=ins.numbers("lever_arm_m", 3)),
    )
    for section in (top, tractor, eps, sensor, implements, throttle, ins):
        section.refuse_unread()
    return machine


def _implement(name: str, section: _Section) -> Implement:
    wings = section.number("wings_width_m") if section.has("wings_width_m") else None
    implement = Implement(
        name=name, width_m=section.number("width_m"), wings_width_m=wings,
        offset_m=section.number("offset_m"), depth_m=section.number("depth_m"),
    )
    section.refuse_unread()
    return implement


class _Section:
    """One mapping of a machine file; remembers which keys were read to refuse the others."""

    def __init__(self, data: Any, where: str) -> None:
        if not isinstance(data, Mapping):
            raise ConfigError(f"{where or 'the file'} must be a mapping, got {data!r}")
        self._data, self._where, self._read = data, where, set()

    def _name(self, key: str) -> str:
        return f"{self._where}.{key}" if self._where else key

    def _get(self, key: str) -> Any:
        if key not in self._data:
            raise ConfigError(f"missing {self._name(key)}")
        self._read.add(key)
        return self._data[key]

    def has(self, key: str) -> bool:
        return key in self._data

    def names(self) -> list[str]:
        return [str(key) for key in self._data]

    def section(self, key: str) -> _Section:
        return _Section(self._get(key), self._name(key))

    def text(self, key: str) -> str:
        value = self._get(key)
        if not isinstance(value, str) or not value:
            raise ConfigError(f"{self._name(key)} must be a non-empty string, got {value!r}")
        return value

    def number(self, key: str, *, integer: bool = False) -> float:
        value = self._get(key)
        valid = isinstance(value, int if integer else int | float) and not isinstance(value, bool)
        if not valid or not math.isfinite(value):
            kind = "an integer" if integer else "a number"
            raise ConfigError(f"{self._name(key)} must be {kind}, got {value!r}")
        return float(value)

    def pair(self, key: str) -> tuple[float, float]:
        return self.numbers(key, 2)

    def numbers(self, key: str, count: int) -> tuple[float, ...]:
        value = self._get(key)
        numbers = isinstance(value, list) and len(value) == count and all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        )
        if not numbers:
            raise ConfigError(f"{self._name(key)} must be {count} numbers, got {value!r}")
        return tuple(float(v) for v in value)

    def refuse_unread(self) -> None:
        """ConfigError naming a key no one read (a typo, or a setting this code lacks)."""
        unknown = [str(key) for key in self._data if key not in self._read]
        if unknown:
            raise ConfigError(f"unknown {', '.join(self._name(k) for k in unknown)}")
