"""When the tracker must stop, why, and the command it sends then.

The safe state (issue 6): speed 0, steering held at its last value, the hitch as configured
(by default held as it is: the implement is never raised or lowered unexpectedly), wings
held, shuttle in neutral, `safe_stop` set. Only an explicit resume leaves it.
"""

from __future__ import annotations

import enum
from dataclasses import replace

from paddy.signals import NEUTRAL, VehicleCommand


class SafeHitch(enum.Enum):
    """What the hitch does in the safe state."""

    HOLD = "hold"
    RAISE = "raise"
    LOWER = "lower"


END_OF_ROUTE = "end of route"
ESTOP = "e-stop"
RTK_LOST = "RTK fix lost"


def stop_reason(
    *,
    estop: bool,
    pose_age_s: float,
    pose_timeout_s: float,
    rtk_fixed: bool,
    require_rtk: bool,
    lateral_m: float,
    max_lateral_m: float,
) -> str | None:
    """The reason to stop now, or None; the first of e-stop, stale pose, RTK, lateral error."""
    if estop:
        return ESTOP
    if pose_age_s > pose_timeout_s:
        return f"pose stale {pose_age_s:.2f} s (timeout {pose_timeout_s:.2f} s)"
    if require_rtk and not rtk_fixed:
        return RTK_LOST
    if abs(lateral_m) > max_lateral_m:
        return f"lateral error {lateral_m:+.2f} m beyond {max_lateral_m:.2f} m"
    return None


def safe_command(last: VehicleCommand, *, hitch: SafeHitch) -> VehicleCommand:
    """The safe-state command after `last`: stop, neutral, steering and wings held."""
    hitch_down = {SafeHitch.HOLD: last.hitch, SafeHitch.RAISE: False, SafeHitch.LOWER: True}[hitch]
    return replace(
        last, speed_mps=0.0, throttle=0.0, direction=NEUTRAL, hitch=hitch_down, safe_stop=True
    )
