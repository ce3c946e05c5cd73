"""Path tracking: keep the implement on the route from GNSS/INS pose (dissertation chapter 6).

One module per idea, each a few small pure functions: `geometry` (errors of a point against the
route, points along it), `waypoints` (LBO progression, forward/reverse blocks), `steering`
(eq. 5.2), `sideslip` (the observer of eqs. 5.3-5.5), `lookahead` (pluggable look-ahead
policies and the RL driving-status vector), `safety` (when to stop and why), `records` (the
pose, command and status records mirroring `paddy_msgs`) and `tracker`, which composes them.
"""

from paddy.tracking.records import PoseSample, TrackerState, TrackerStatus, VehicleCommand
from paddy.tracking.tracker import Tracker, TrackerConfig

__all__ = [
    "PoseSample",
    "Tracker",
    "TrackerConfig",
    "TrackerState",
    "TrackerStatus",
    "VehicleCommand",
]
