"""Look-ahead distance: a pluggable policy, and the driving-status vector an RL policy reads.

A `LookaheadPolicy` maps what the tracker sees (`LookaheadInput`) to the look-ahead distance D
(m), measured from the implement centre along the direction of travel (Fig. 64). The fixed
policy is the chapter's baseline; the RL issue adds a DQN policy whose state is
`driving_status` (Fig. 67): lateral and heading errors at 151 points every 5 cm from the
implement to 7.5 m ahead, normalised by 3 m and 90 deg (SPEC "Path tracking").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from paddy.errors import ConfigError
from paddy.tracking.geometry import RouteGeometry

STATUS_POINTS = 151
"""Points in each driving-status array (0 .. 7.5 m every 5 cm)."""
STATUS_SPACING_M = 0.05
STATUS_LATERAL_SCALE_M = 3.0
STATUS_HEADING_SCALE_RAD = math.pi / 2


@dataclass(frozen=True, slots=True)
class LookaheadInput:
    """What a policy may look at, at one tracker step (map frame, SI units)."""

    geometry: RouteGeometry
    segment: int
    """Current target segment (waypoint segment-1 -> segment)."""
    x: float
    """Implement centre, m."""
    y: float
    yaw: float
    """Direction of travel, rad (the body yaw, plus pi when reversing)."""
    speed_mps: float
    lateral_m: float
    """Implement lateral error (eq. 3.9), m."""
    heading_rad: float
    """Implement heading error (eq. 3.10), rad."""


class LookaheadPolicy(Protocol):
    def lookahead_m(self, state: LookaheadInput) -> float:
        """Look-ahead distance D (m, > 0) for this step."""
        ...


@dataclass(frozen=True, slots=True)
class FixedLookahead:
    """The constant look-ahead of the chapter's baseline controller, one per driving direction.

    `reverse_m` (None: `distance_m`) applies on segments driven in reverse. There the
    observer is frozen, so an uncompensated sideslip beta (wet soil: about 1 deg) leaves the
    implement about (D + K_D/K_P) beta off its line in steady state (eq. 5.2 holds the body,
    not the course, on the line D ahead): about 9 cm at D = 5 m, 6 cm at D = 3 m. Reversing,
    the look-ahead point leads the rear axle by D + a, so a short D stays damped.
    """

    distance_m: float = 5.0
    reverse_m: float | None = None

    def __post_init__(self) -> None:
        for distance in (self.distance_m, self.reverse_m):
            if distance is not None and not distance > 0.0:
                raise ConfigError(f"look-ahead distance must be positive, got {distance!r} m")

    def lookahead_m(self, state: LookaheadInput) -> float:
        if self.reverse_m is not None and state.geometry.reverse[state.segment]:
            return self.reverse_m
        return self.distance_m


def driving_status(
    state: LookaheadInput,
    *,
    points: int = STATUS_POINTS,
    spacing_m: float = STATUS_SPACING_M,
    normalise: bool = True,
) -> np.ndarray:
    """The two driving-status arrays of Fig. 67 as a (2 * points,) vector: lateral then heading.

    Point k lies k * `spacing_m` ahead of the implement centre along the direction of travel
    (the tractor "virtually located" there); its errors are taken against the route shifted
    by the same distance (`RouteGeometry.errors_ahead`), in the current driving block.
    Normalised by 3 m and pi/2 when `normalise`, else metres and radians.
    """
    g = state.geometry
    distance = np.arange(points) * spacing_m
    first, last = g.window(
        state.segment, g.arc_m[state.segment] - g.arc_m[state.segment - 1] + distance[-1] + 1.0
    )
    px = state.x + distance * math.cos(state.yaw)
    py = state.y + distance * math.sin(state.yaw)
    lateral, heading, _, _ = g.errors_ahead(px, py, state.yaw, distance, first, last)
    if normalise:
        return np.concatenate(
            [lateral / STATUS_LATERAL_SCALE_M, heading / STATUS_HEADING_SCALE_RAD]
        )
    return np.concatenate([lateral, heading])
