"""Path tracking: keep the implement on the route from GNSS/INS pose (dissertation chapter 6).

One module per idea, each a few small pure functions: `geometry` (errors of a point against the
route, points along it), `waypoints` (LBO progression, forward/reverse blocks), `steering`
(eq. 5.2), `sideslip` (the observer of eqs. 5.3-5.5), `lookahead` (pluggable look-ahead
policies and the RL driving-status vector), `safety` (when to stop and why), `records` (the
tracker's status, mirroring `paddy_msgs`) and `tracker`, which composes them. The pose it reads
and the command it writes are `paddy.signals`, shared with the simulator.
"""

from paddy.tracking.records import TrackerState, TrackerStatus
from paddy.tracking.tracker import Tracker, TrackerConfig

__all__ = [
    "Tracker",
    "TrackerConfig",
    "TrackerState",
    "TrackerStatus",
]
