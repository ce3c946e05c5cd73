"""The records the tracker reads and writes; they map 1:1 onto `paddy_msgs`.

`PoseSample` is what the GNSS/INS gives (the ROS node fills it from the driver's odometry),
`VehicleCommand` mirrors `paddy_msgs/VehicleCommand.msg` and `TrackerStatus` mirrors
`paddy_msgs/TrackingStatus.msg` (field for field, SI units, map frame, REP 103).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from paddy.route import SegmentKind


class TrackerState(enum.IntEnum):
    """`TrackingStatus.state`; the values are the message's constants."""

    IDLE = 0
    """No route loaded."""
    READY = 1
    """Route loaded, waiting for the start command."""
    FOLLOWING = 2
    SAFE_STOP = 3
    """Stopped for a safety reason (see `reason`); only `resume()` leaves it."""
    FINISHED = 4
    """End of route reached."""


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
    """What the tracker asks of the tractor (`paddy_msgs/VehicleCommand`)."""

    steering_rad: float = 0.0
    """Front-wheel angle, rad, positive left (`steering_angle`)."""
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
    """The tracker is in its safe state: stop and hold steering (`safe_stop`)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class TrackerStatus:
    """The tracker's state and errors at the implement centre (`paddy_msgs/TrackingStatus`)."""

    state: TrackerState
    reason: str = ""
    """Why the tracker is stopped (SAFE_STOP, FINISHED, READY), e.g. 'pose stale 0.52 s'."""
    lateral_error_m: float = 0.0
    """Implement lateral error, m, right of travel positive (eq. 3.9)."""
    heading_error_rad: float = 0.0
    """Heading error, rad, right of travel positive (eq. 3.10)."""
    lookahead_m: float = 0.0
    waypoint_index: int = 0
    """Index of the current target waypoint."""
    waypoint_count: int = 0
    segment: SegmentKind | None = None
    """Kind of the segment ending at the target waypoint (`segment` carries its code)."""
    sideslip_front_rad: float = 0.0
    """Observed beta_f (eqs. 5.3-5.5)."""
    sideslip_rear_rad: float = 0.0
    """Observed beta_r."""
