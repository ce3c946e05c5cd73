"""The tractor and its implements: dimensions the planners and the tracker share.

Defaults are those of the dissertation's test platform, a TYM TX853 (63.4 kW, 3421 kg,
wheelbase 2.2 m, +-35 deg steering, minimum turning radius 4 m; SPEC "The machine"), with
the rotary cultivator (2.2 m) or the paddy drive harrow (2.4 m folded, 5.64 m unfolded).
All lengths in metres, angles in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from paddy.errors import ConfigError, require_numbers
from paddy.geometry.frames import centre_from_rear_axle, place, rear_axle_from_centre


@dataclass(frozen=True, kw_only=True)
class Tractor:
    """Rigid tractor outline and kinematics, reference point at the rear-axle centre."""

    wheelbase_m: float = 2.2
    """Distance from rear to front axle."""
    min_turn_radius_m: float = 4.0
    """Smallest radius of the rear-axle path the tractor can drive (R)."""
    max_steer_rad: float = math.radians(35.0)
    """Steering angle limit of the front wheels."""
    length_m: float = 3.7
    """Overall length of the body outline."""
    width_m: float = 2.0
    """Overall width of the body outline."""
    rear_overhang_m: float = 0.8
    """Distance from the rear-axle centre back to the rear of the body."""
    mass_kg: float = 3421.0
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

    name: str = "rotary"
    """Human name: rotary cultivator or paddy drive harrow."""
    width_m: float = 2.2
    """Working width with the wings folded (w)."""
    wings_width_m: float | None = None
    """Working width with the wings unfolded; None for an implement without wings."""
    offset_m: float = 1.6
    """Distance from the rear-axle centre back to the implement's working centre."""
    depth_m: float = 0.9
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


ROTARY_CULTIVATOR = Implement(name="rotary", width_m=2.2, offset_m=1.6)
"""The 2.2 m rotary cultivator of the tillage chapter."""

PADDY_HARROW = Implement(name="harrow", width_m=2.4, wings_width_m=5.64, offset_m=1.7)
"""The paddy drive harrow of chapter 4: 2.4 m folded, 5.64 m with its wings unfolded."""

