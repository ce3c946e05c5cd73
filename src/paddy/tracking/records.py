"""What the tracker reports about itself; it maps 1:1 onto `paddy_msgs`.

`TrackerStatus` mirrors `paddy_msgs/TrackingStatus.msg` (field for field, SI units, map
frame, REP 103) and `TrackerState` its state constants. The pose it reads and the command it
writes are shared with the plant: `paddy.signals`.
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
