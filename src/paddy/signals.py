"""The signals between the tractor and whatever drives it; they map 1:1 onto `paddy_msgs`.

`PoseSample` is what the GNSS/INS gives (the Ellipse driver and the simulator alike; the
tracker node fills it from `nav_msgs/Odometry`), `VehicleCommand` what the actuators take
(`paddy_msgs/VehicleCommand.msg`, field for field). SI units, map frame, REP 103. The
tracker reads the one and writes the other; the simulator's plant does the opposite.
"""

from __future__ import annotations

from dataclasses import dataclass

FORWARD, NEUTRAL, REVERSE = 1, 0, -1
"""`VehicleCommand.direction` values."""


@dataclass(frozen=True, slots=True, kw_only=True)
class PoseSample:
    """Pose of the tractor reference point (rear-axle centre) from the GNSS/INS, map frame."""

    x: float
    """m east."""
    y: float
    """m north."""
    yaw: float
    """Body yaw, rad, ENU (0 = east, CCW positive)."""
    speed: float
    """Signed speed along the body axis, m/s (negative when reversing)."""
    stamp_s: float
    """Time of measurement, s (same clock as the `now_s` given to `Tracker.step`)."""
    rtk_fixed: bool = True
    """RTK fixed solution; a float or single-point solution is not good enough to work."""


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleCommand:
    """What the tractor is asked to do (`paddy_msgs/VehicleCommand`)."""

    steering_rad: float = 0.0
    """Front-wheel angle, rad, positive left (`steering_angle`); NaN: hold the wheels where
    they are (the watchdog's safe state before any command)."""
    speed_mps: float = 0.0
    """Target speed magnitude, m/s; 0 = stop (`speed`)."""
    throttle: float = 0.0
    """Hand-throttle position 0..1 for the throttle servo (`throttle`)."""
    direction: int = NEUTRAL
    """FORWARD (1), NEUTRAL (0) or REVERSE (-1) (`direction`)."""
    hitch: bool = False
    """Lower (True) or raise (False) the implement (`hitch_down`)."""
    wings: bool = False
    """Unfold (True) or fold (False) the harrow wings (`wings_unfolded`)."""
    safe_stop: bool = True
    """The sender is in its safe state: stop and hold steering (`safe_stop`)."""
