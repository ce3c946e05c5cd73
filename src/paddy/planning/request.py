"""One planning request, as the tablet (planner service) and the CLI both make it.

`plan(field, request)` is the single entry point behind `paddy plan` and the planner
node's `plan_coverage` service, so both return the same route for the same input: the
coverage route of the operation (tillage, chapter 3; puddling and leveling, chapter 4),
and, when asked, the entry and exit paths from and back to the entrance (chapter 5).
The request says what to do and which implement to do it with; the geometry of tractor and
implement is the machine's (`paddy.machine`), never the request's.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass
from typing import ClassVar

from paddy.errors import ConfigError, require_numbers
from paddy.field import Field
from paddy.machine import HARROW, ROTARY, Implement, Machine, default_machine
from paddy.planning import budget
from paddy.planning.budget import PlanBudget
from paddy.planning.entry_exit.config import EntryExitConfig
from paddy.planning.entry_exit.planner import complete_route
from paddy.planning.puddling import PuddlingConfig, plan_puddling
from paddy.planning.sequence.orderers import orderer_named
from paddy.planning.sequence.problem import TrackOrderer
from paddy.planning.tillage import TillageConfig, TurnPattern, plan_tillage
from paddy.route import KMH, Route


class Operation(enum.Enum):
    TILLAGE = "tillage"
    """Rotary tillage of the dry field (chapter 3)."""
    PUDDLING = "puddling"
    """Puddling and two leveling passes of the wet field (chapter 4)."""

    @property
    def implement(self) -> str:
        """The machine's implement that does the work: the rotary cultivator for tillage, the
        paddy drive harrow (towed behind the rotary, wings as the route sets them) for
        puddling."""
        return ROTARY if self is Operation.TILLAGE else HARROW


@dataclass(frozen=True, kw_only=True)
class PlanRequest:
    """What to plan, with which of the machine's implements; SI units, angles in radians."""

    operation: Operation = Operation.TILLAGE
    """tillage or puddling."""
    pattern: str = "C"
    """Headland-turn pattern for tillage: X (one-way) or C; puddling always uses C."""
    sequence: str = ""
    """Track order: '' (the operation's default: one-way for X, gathering for tillage C, GA
    for puddling), one_way, gathering, ga or exact (tillage: the C pattern only)."""
    implement: str = ""
    """The machine's implement to plan for, by name: '' is the operation's, the rotary
    cultivator for tillage and the harrow with wings (behind the rotary) for puddling."""
    overlap_init_m: float = dataclasses.field(default=0.1, metadata={"range": (0.07, 1.0)})
    """Initial overlap w_o-init (eq. 3.1)."""
    overlap_min_m: float = dataclasses.field(default=0.07, metadata={"range": (0.0, 0.1)})
    """Lower limit of the adaptive overlap."""
    driving_angle_rad: float | None = None
    """Direction of the inner tracks, ENU; None: along the longest edge."""
    search_driving_angle: bool = False
    """Search the driving angle that minimises the predicted time."""
    headland_passes: int | None = None
    """n_h; None: the smallest that passes the diagnostics."""
    work_speed_mps: float = dataclasses.field(default=4.0 * KMH, metadata={"range": (0.1, 3.0)})
    """Speed on work segments."""
    turn_speed_mps: float = dataclasses.field(default=2.0 * KMH, metadata={"range": (0.1, 3.0)})
    """Speed in turns."""
    lbo_m: float = dataclasses.field(default=0.1, metadata={"range": (0.01, 2.0)})
    """Limit of boundary offset of every waypoint."""
    levee_clearance_m: float = dataclasses.field(default=0.10, metadata={"range": (0.05, 1.0)})
    """Gap between the outermost headland pass's implement edge and the levee
    (`TillageConfig.levee_clearance_m`): what the path tracker needs on that pass (closed loop,
    wet and dry soil, RTK noise: 0.10 m keeps the outline inside, 0.05 m does not)."""
    levee_margin_m: float = dataclasses.field(default=0.05, metadata={"range": (0.0, 0.1)})
    """Gap kept between the levee and any corner of tractor or implement in the manoeuvres
    (`TillageConfig.levee_margin_m`); at most `levee_clearance_m`."""
    shift_out: bool = False
    """Shift the outermost passes out to work `levee_margin_m` from the levee once reversed
    onto (`TillageConfig.shift_out`): more coverage by the levee for ideal following, but the
    closed loop's tracking error on wet soil then grazes the levee, so it is off here."""
    corner_clean_ups: bool = True
    """Work the corner notches forward work leaves in the outermost round, at the cost of
    extra turns: headland-rounds-only tillage (`TillageConfig.corner_clean_ups`) and the
    puddling planner's leveling target (`PuddlingConfig.leveling_target_pct`; False: none)."""
    entry_exit: bool = False
    """Add the entry path from and the exit path back to the field's entrance."""
    seed: int = dataclasses.field(default=0, metadata={"range": (0, 2147483647)})
    """Seed of the genetic algorithm."""
    start_weight: float = dataclasses.field(default=1.0, metadata={"range": (0.0, 100.0)})
    """w1 of eq. 4.6: weight of the entrance -> first track distance (puddling order)."""
    end_weight: float = dataclasses.field(default=1.0, metadata={"range": (0.0, 100.0)})
    """w2 of eq. 4.6: weight of the last track -> entrance distance (puddling order)."""

    FIELD_OF_SERVICE: ClassVar[dict[str, str]] = {
        "overlap_init": "overlap_init_m",
        "overlap_min": "overlap_min_m", "work_speed": "work_speed_mps",
        "turn_speed": "turn_speed_mps", "lbo": "lbo_m", "start_weight": "start_weight",
        "end_weight": "end_weight",
    }
    """`paddy_msgs/PlanCoverage` request field -> request attribute."""

    def __post_init__(self) -> None:
        if not isinstance(self.operation, Operation):
            try:
                object.__setattr__(self, "operation", Operation(self.operation))
            except ValueError:
                raise ConfigError(
                    f"unknown operation {self.operation!r}; use tillage or puddling"
                ) from None
        if self.pattern not in ("X", "C"):
            raise ConfigError(f"unknown headland-turn pattern {self.pattern!r}; use X or C")
        if self.sequence not in ("", "one_way", "gathering", "ga", "exact"):
            raise ConfigError(
                f"unknown sequence {self.sequence!r}; use one_way, gathering, ga or exact"
            )
        require_numbers(self, "", positive=(
            "work_speed_mps", "turn_speed_mps", "lbo_m",
        ))
        if not 0.0 <= self.overlap_min_m <= self.overlap_init_m:
            raise ConfigError(
                f"overlaps must satisfy 0 <= overlap_min_m ({self.overlap_min_m}) <= "
                f"overlap_init_m ({self.overlap_init_m}) (< the implement's width)"
            )
        if not (self.start_weight >= 0.0 and self.end_weight >= 0.0):
            raise ConfigError(
                f"entrance weights must be >= 0, got w1 {self.start_weight} and w2 "
                f"{self.end_weight}"
            )
        if self.headland_passes is not None and self.headland_passes < 1:
            raise ConfigError(f"headland_passes must be >= 1, got {self.headland_passes}")
        if self.driving_angle_rad is not None and not math.isfinite(self.driving_angle_rad):
            raise ConfigError(f"driving_angle_rad must be finite, got {self.driving_angle_rad}")

    def replace(self, **changes: object) -> PlanRequest:
        return dataclasses.replace(self, **changes)

    def tillage_config(self, machine: Machine) -> TillageConfig:
        """The chapter 3 planner's settings for this request on `machine`."""
        return TillageConfig(
            implement=machine.implement(self.implement or ROTARY),
            tractor=machine.tractor, pattern=TurnPattern(self.pattern),
            headland_passes=self.headland_passes, overlap_init_m=self.overlap_init_m,
            overlap_min_m=self.overlap_min_m, driving_angle_rad=self.driving_angle_rad,
            search_driving_angle=self.search_driving_angle, work_speed_mps=self.work_speed_mps,
            turn_speed_mps=self.turn_speed_mps, lbo_m=self.lbo_m,
            levee_clearance_m=self.levee_clearance_m, levee_margin_m=self.levee_margin_m,
            corner_clean_ups=self.corner_clean_ups, shift_out=self.shift_out,
            orderer=self._tillage_orderer(),
        )

    def _tillage_orderer(self) -> TrackOrderer | None:
        """The C pattern's track order when one is asked for; X drives them one way."""
        if not self.sequence or (self.pattern == "X" and self.sequence == "one_way"):
            return None
        return orderer_named(self.sequence, seed=self.seed)

    def puddling_config(self, machine: Machine) -> PuddlingConfig:
        """The chapter 4 planner's settings for this request on `machine` (always C turns):
        the route follows the rotary's centre, the harrow named by `implement` behind it."""
        geometry = dataclasses.replace(
            self.replace(implement=ROTARY).tillage_config(machine), pattern=TurnPattern.C
        )
        return PuddlingConfig(
            geometry=geometry, harrow=machine.implement(self.implement or HARROW),
            orderer=orderer_named(self.sequence or "ga", seed=self.seed),
            start_weight=self.start_weight, end_weight=self.end_weight,
            **({} if self.corner_clean_ups else {"leveling_target_pct": None}),
        )

    def route_implement(self, machine: Machine) -> Implement:
        """The implement whose centre the coverage route follows: the tillage implement, or
        for puddling the rotary (the harrow drives behind it)."""
        if self.operation is Operation.PUDDLING:
            return self.puddling_config(machine).geometry.implement
        return self.tillage_config(machine).implement

    def entry_exit_config(self, machine: Machine) -> EntryExitConfig:
        """The chapter 5 planner's settings: the machine's tractor, the implement whose
        centre the coverage route follows (`route_implement`) and, when puddling, the
        harrow behind it (wings folded), transit at the work speed and arcs at the turn
        speed."""
        towed = (self.puddling_config(machine).harrow
                 if self.operation is Operation.PUDDLING else None)
        return EntryExitConfig(
            tractor=machine.tractor, implement=self.route_implement(machine), towed=towed,
            speed_mps=self.work_speed_mps,
            turn_speed_mps=min(self.turn_speed_mps, self.work_speed_mps), lbo_m=self.lbo_m,
        )


def plan(
    field: Field, request: PlanRequest, *, machine: Machine | None = None,
    time_budget_s: float | None = None,
) -> Route:
    """The route for `request` on `field` with `machine` (None: the default machine):
    coverage, then entry and exit when asked.

    With `time_budget_s`, the plan stops with `PlanningTimeoutError` ("planning exceeded its time
    budget of ... s") once that many seconds have passed (`paddy.planning.budget`); inside a
    caller's `PlanBudget` the caller's deadline holds as well. Progress reports: the
    coverage route from 0 to 0.9 (to 1 without entry and exit), the entry and exit paths
    after it.
    """
    if time_budget_s is not None:
        with PlanBudget(time_budget_s):
            return plan(field, request, machine=machine)
    machine = machine or default_machine()
    budget.check()
    coverage_share = 0.9 if request.entry_exit else 1.0
    with budget.span(request.operation.value, 0.0, coverage_share):
        if request.operation is Operation.TILLAGE:
            route = plan_tillage(field, request.tillage_config(machine))
        else:
            route = plan_puddling(field, request.puddling_config(machine))
    if request.entry_exit:
        with budget.span("entry and exit paths", coverage_share, 1.0):
            route = complete_route(
                field, route, request.entry_exit_config(machine), without_u_if_too_narrow=True
            )
    budget.progress("planned", 1.0)
    return route
