"""Settings of the entry-exit planner (chapter 5) and the pose every stage takes."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from paddy.errors import ConfigError, require_numbers
from paddy.machine import ROTARY, Implement, Tractor, default_machine
from paddy.route import KMH


class Pose2D(NamedTuple):
    """A planar pose in `map` (ENU): implement centre x, y (m) and body yaw (rad, CCW from east)."""

    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    @property
    def direction(self) -> np.ndarray:
        """Unit vector of the yaw."""
        return np.array([math.cos(self.yaw), math.sin(self.yaw)])


@dataclass(frozen=True, kw_only=True)
class EntryExitConfig:
    """Settings of the entry-exit planner (chapter 5); metres, m/s."""

    lookahead_m: float = 3.0
    """Look-ahead distance: length of the straight buffer track at start and goal."""
    grid_m: float = 0.1
    """Grid size r of the search space (10 cm in the dissertation)."""
    speed_mps: float = 4.0 * KMH
    """Transit speed on the straights (4 km/h in the dissertation)."""
    turn_speed_mps: float = 1.0 * KMH
    """Speed on arcs, buffer tracks and reverses, the turning zones (1 km/h in the
    dissertation)."""
    u_obstacles: bool = True
    """Place the U-shaped virtual obstacles; False gives the plain A* path for comparison."""
    lbo_m: float = 0.1
    """Limit of boundary offset written into every waypoint."""
    keep_entrance_edge: bool = True
    """Keep the whole entrance edge in the search space, as the dissertation does; False
    keeps only a gate one implement wide at the entrance, so that no path runs along the
    entrance edge's levee closer than 0.5 w."""
    tractor: Tractor = field(default_factory=lambda: default_machine().tractor)
    """Body outline of the body-clearance checks, and R (`min_turn_radius_m`)."""
    implement: Implement = field(default_factory=lambda: default_machine().implement(ROTARY))
    """The implement, hitch up: its `offset_m` behind the rear axle and its folded outline."""
    towed: Implement | None = None
    """A second implement on the hitch behind it (the harrow behind the rotary when
    puddling, chapter 4), its wings folded: its outline is checked too."""
    entrance_gap_m: float = 4.0
    """Width of the opening in the levee at the entrance: the outlines may leave the field
    only through it."""
    max_reverse_m: float = 20.0
    """Longest straight reverse tried at a work end where forward travel has no room."""
    levee_margin_m: float = 0.05
    """Gap the drivable stage keeps between the levee and every outline corner (as
    `TillageConfig.levee_margin_m` does in the turns), outside the entrance gap."""

    @property
    def rig(self) -> tuple[Implement, ...]:
        """The implements on the hitch: `implement`, then `towed` if any."""
        return (self.implement,) if self.towed is None else (self.implement, self.towed)

    def __post_init__(self) -> None:
        require_numbers(self, "entry-exit", positive=(
            "lookahead_m", "grid_m",
            "speed_mps", "turn_speed_mps", "lbo_m",
        ), non_negative=("max_reverse_m",))
        narrowest = max(self.tractor.width_m, *(part.width_m for part in self.rig))
        if not self.entrance_gap_m >= narrowest:
            raise ConfigError(
                f"entrance_gap_m {self.entrance_gap_m!r} is narrower than the tractor or the "
                f"folded implement ({narrowest:g} m)"
            )
        if not 0.0 <= self.levee_margin_m < 0.5 * self.implement_width_m:
            raise ConfigError(
                f"levee_margin_m {self.levee_margin_m!r} must lie in [0, 0.5 w = "
                f"{0.5 * self.implement_width_m:g})"
            )
        if self.grid_m > 0.25 * min(self.implement_width_m, self.lookahead_m):
            raise ConfigError(
                f"grid_m {self.grid_m} m is too coarse for implement_width_m "
                f"{self.implement_width_m} m and lookahead_m {self.lookahead_m} m "
                "(at most a quarter of either)"
            )
        if self.turn_speed_mps > self.speed_mps:
            raise ConfigError(
                f"turn_speed_mps {self.turn_speed_mps} exceeds speed_mps {self.speed_mps}"
            )
        if self.lbo_m >= self.lookahead_m:
            raise ConfigError(f"lbo_m {self.lbo_m} must be below lookahead_m {self.lookahead_m}")

    @property
    def implement_width_m(self) -> float:
        """Implement width w, wings folded (entry and exit are driven folded, hitch up); the
        search space is the levee moved in by 0.5 w."""
        return self.implement.width_m

    @property
    def min_turn_radius_m(self) -> float:
        """Minimum turning radius R of the U-shaped obstacles' arcs: the tractor's."""
        return self.tractor.min_turn_radius_m
