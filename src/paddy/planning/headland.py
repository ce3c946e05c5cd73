"""Outer work: headland passes, boundary corner turns with reversing, the connection path.

Dissertation sec. 3.2, Figs. 13-14, eqs. 3.3-3.8. Frames: `map` (ENU, metres); paths are
rear-axle poses (see `paddy.planning.turns`). A pass is parametrised by t, the rear axle at
`origin + t * direction`; the implement centre is `offset_m` behind it on the same line.

**Passes (eq. 3.4).** Pass c of n_h runs parallel to every edge at
L_c = (n_h - c)(w - w_o-init) + 0.5 w from the levee, outermost (L = 0.5 w) first. We add a
small `clearance_m` (default 0.05 m) to every offset: with the implement edge exactly on the
levee the implement would have to arrive on the outermost line with zero heading error,
which no path of bounded curvature does (a reversing approach of radius rho needs a
clearance of about a^2 / (2 (rho + w/2)), a the distance from the rear axle to the
implement's rear corner).

**Corner turn, canonical frame.** Put the origin at the rear-axle pose where the next pass
starts, x along that pass, y toward the field (the next edge's levee is y = -L). The
tractor ends the previous pass heading h0, so it must turn through delta = pi - theta_k
(theta_k the corner's interior angle). The manoeuvre is
1. optionally a reversing easing arc of radius rho_e > R turning the heading away from the
   turn (beside an outer pass any radius-R turn swings the body over the levee), then a
   forward arc of radius R through delta (plus the easing angle).
   A forward arc of radius R through delta lowers the rear axle's distance to the next
   edge by R (1 - cos delta): ending the previous pass at distance y0 leaves the tractor
   at y1 = y0 - R (1 - cos delta) (this is what eqs. 3.5-3.6 express with R_req and H);
2. an alignment straight along +x of at least the look-ahead distance (eq. 3.7, case
   R_req >= R: l = l_look-ahead), longer where the reversing needs room;
3. reversing towards the corner with an S of two arcs (R, then rho_a >= R for the approach)
   that shifts the path sideways by H = y1: for |H| <= R + rho_a both arcs turn through
   beta = acos(1 - |H| / (R + rho_a)) over an along-track length
   sqrt(2 (R + rho_a) |H| - H^2) (`s_curve_length_m`; with rho_a = R this is
   sqrt(4 R H - H^2), the dimensionally consistent form of eq. 3.7's second case, whose
   printed root adds a length to a squared length);
4. a reverse straight into the corner until the implement reaches the reversing gap p_k,
   or until its centre is 0.5 w from the previous edge where that is farther (diagnostic
   1 of sec. 3.2 holds for every waypoint), then the next pass starts forward with the
   implement down.
Eq. 3.5, R_req = tan(theta/2) L_c csc(theta) sqrt(2 - 2 cos theta) = L_c sin(theta/2) /
cos^2(theta/2), is the radius of a single arc joining the two passes; the search below
replaces it, because it must also keep the tractor's outline inside the levee.

**Reversing gap (eq. 3.8).** Reversing along a pass at angle theta_k to the previous
edge, the implement's rear corner on the acute side touches that edge first. In the
canonical frame the edge's crossing with the pass line is at x = L cot(theta_k); the
implement centre can get to
p_k = 0.5 w |cot theta_k| + 0.5 depth + margin / sin theta_k beyond it
(`reversing_gap_m`). Eq. 3.8 prints 0.5 (w - w_o-init) |cot theta_k|: the same corner term
with the swath's net width and the implement as a line; ours uses the implement's real
half-width and depth because the outline, not the swath, hits the levee. The planner gets
the same number, for any polygon, from the half-planes (`line_extent`).

The previous pass ends as far into the corner as the manoeuvre allows: the search steps
its end back from where the tractor's front meets the levee until steps 1-4 keep the
tractor and implement outlines `margin_m` inside the levee, trying easing and approach
radii in increasing order. It must end with the implement within `cover_band_m` of the
next edge (the band the next edge's passes till), or the headland is too narrow and the
tillage planner adds a pass.

**Corner clean-up (beyond the dissertation).** Forward work ends an outermost pass with the
tractor's front at the levee ahead, its implement some 4.8 m short of it, and only a pass
along the same edge reaches the strip that leaves (any other implement line near the levee
lies across it with its centre 0.5 w away). In a plan of headland rounds only
(`headland_passes(clean_ups=True)`) each outermost pass is followed by its clean-up: a
half turn into the field and a reversing S into that corner along the same line, then
work back out of the corner until the implement meets where the pass's ended, and the
corner turn into the next pass. Where no turn leads on from a clean-up it waits for the
next round's pass along the same edge and is tried once more from there.

**Shift out (beyond the dissertation).** The clearance is needed only where the implement
arrives on a line in reverse. Driving forward, a trailing implement joins a line from the
field side without crossing it, and the tractor's front, 0.1 m narrower each side, swings
out by at most b^2 / (2 rho) (b the front's distance ahead of the rear axle, rho the arc
radius). So each outermost pass (`headland_passes(outermost_work_offset_m=...)`), once
reversed onto its line, shifts out to work `margin_m` from the levee with a forward S of two
arcs (`ShiftOut`, the tightest of `SHIFT_RADII` that keeps the outlines inside), and before
its end reverses the same S back onto its line, from where the corner turn leaves as
before (a reversing implement leads away from the levee). That tills the clearance strip
along the levee; the S back makes the corner turn start one S length earlier (some 13 m
more turn at a right-angle corner). Where no turn fits from there the pass stays on its line.

**Search.** A pass end is looked for every `COARSE_STEP_M` from the latest, then bisected
to `SEARCH_STEP_M` (ending earlier leaves more room); the least extra offset is bisected
over `EXTRA_CLEARANCE_M` once the largest fits. Failing searches are the slow ones.

**Curved levees (beyond the dissertation).** The dissertation's corner turns assume every
vertex is a real corner; a surveyed or curved levee has many vertices that turn by a few
degrees. At a vertex turning by at most `CURVE_MAX_TURN_DEG` a round goes on with one
forward arc (`CurveJoin`, radius >= R) from pass to pass (`follow_curves`), moving the
passes of a tight bend in where the arc would swing an outline over the levee. Where the
rounds change on such a stretch, the next round starts a few edges on, reached by one
forward arc, and works those edges at its end (`_spiral_in`).

**Connection path (Fig. 14).** From the last inner track the tractor turns (arc R) to run
parallel to the edge its track ran into, drives along it with the implement up, and makes a
corner turn into the first headland pass on the next edge. Going round counter-clockwise
the turn is a left one; the tillage planner plans the clockwise round as the mirror image
and keeps the quicker, so the direction follows from where the last track ends.
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Callable, Collection
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from paddy.errors import PlanningError
from paddy.geometry.clearance import ConvexField, point_clearance
from paddy.geometry.frames import to_frame, transform
from paddy.planning import budget
from paddy.planning.turns import Leg, arc, join, mirror, straight
from paddy.route import SegmentKind

SEARCH_STEP_M = 0.25
"""Step by which a pass end is moved back while searching a feasible corner turn."""
COARSE_STEP_M = 2.0
"""Step of the first, coarse sweep of that search (a multiple of `SEARCH_STEP_M`)."""
SHORTEST_WINDOW_M = 8.0
"""How far before the latest feasible end the shortest corner turn is looked for (inner
rounds, `corner_turn(shortest=True)`)."""
SHORTEST_STEP_M = 2.0
"""Step of that search."""
EASING_RADII = (1.0, 2.0, 4.0, 8.0, 16.0)
"""Reversing easing-arc radii tried before a corner turn, in units of R (1 = no easing)."""
APPROACH_RADII = (1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
"""Approach-arc radii of the reversing S tried, in units of R."""
EASING_SHIFT_M = 0.5
"""An easing arc turns until the rear axle has moved this far sideways."""
EXTRA_CLEARANCE_M = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3)
"""Extra offsets for a pass that cannot be reached at its eq. 3.4 offset; the least that
fits is taken (`_reach`)."""
MIN_PASS_M = 1.0
"""Passes shorter than this (in narrow corners of small fields) are left out."""
SHIFT_RADII = (8.0, 16.0, 32.0, 64.0)
"""Arc radii of the forward S out to a pass's work line, in units of R (the tightest that
keeps the tractor's front inside is taken, `ShiftOut.fitting`)."""
CURVE_MAX_TURN_DEG = 30.0
"""Largest heading change at a levee vertex that a headland round follows with one forward
arc (`CurveJoin`) instead of a corner turn with reversing. The arc leaves the swath's outer
edge short of the corner by about r^2 (tan(delta/2) - delta/2), r ~ R + w/2 its radius:
0.16 m2 at 30 deg and 5.6 m2 at 90 deg for R 4 m, w 2.2 m, where a corner turn costs some
25 m of manoeuvre (about a minute). Up to 30 deg the arc loses less than a corner turn's
time would till; surveyed, curved and kinked levees turn by a few degrees a vertex."""
_GENTLE_MAX_RAD = math.radians(CURVE_MAX_TURN_DEG) + 1e-9
"""`CURVE_MAX_TURN_DEG` in radians, with room for rounding."""


def gentle(turn_rad):
    """Whether a levee vertex turning by `turn_rad` (>= 0; a float or an array) is gentle:
    a headland round follows it with one forward arc (`CURVE_MAX_TURN_DEG`)."""
    return (turn_rad > 0.0) & (turn_rad <= _GENTLE_MAX_RAD)
CURVE_OFFSET_STEP_M = 0.025
"""Step by which the passes at a bend of a curved stretch move in where their arc swings an
outline corner over the levee at their eq. 3.4 offsets (`follow_curves`); neighbours differ
by one step at most, so that the crossings of their lines stay in order at bends of a few
degrees (a step moves a crossing by step / sin(turn): 0.3 m at 5 deg)."""
CURVE_RUN_EXTRA_M = (0.0, 0.025, 0.05)
"""Extra offsets tried first for a whole curved stretch (`follow_curves`)."""
CURVE_MAX_EXTRA_M = 0.5
"""Farthest a pass of a curved stretch moves in (a strip that wide stays untilled)."""


def operating_limit_m(width_m: float, overlap_init_m: float) -> float:
    """d_OL (eq. 3.3), metres from the levee: 0.5 (w - w_o-init) + w_o-init."""
    return 0.5 * (width_m - overlap_init_m) + overlap_init_m


def headland_offsets(
    n_h: int, width_m: float, overlap_init_m: float, clearance_m: float = 0.0
) -> np.ndarray:
    """L_c (eq. 3.4), c = n_h .. 1 (outermost first): clearance + 0.5 w + j (w - w_o-init)."""
    return clearance_m + 0.5 * width_m + np.arange(n_h) * (width_m - overlap_init_m)


def reversing_gap_m(
    width_m: float, corner_angle_rad: float, *, depth_m: float = 0.0, margin_m: float = 0.0
) -> float:
    """p_k (eq. 3.8, see module docstring): implement centre beyond the edge's crossing (m)."""
    s = math.sin(corner_angle_rad)
    return 0.5 * width_m * abs(math.cos(corner_angle_rad) / s) + 0.5 * depth_m + margin_m / s


def s_curve_length_m(shift_m: float, first_radius_m: float, second_radius_m: float) -> float:
    """Along-track length of an S of two arcs shifting the path sideways by `shift_m` (eq. 3.7)."""
    r, h = first_radius_m + second_radius_m, abs(shift_m)
    if h > r:
        return r
    return math.sqrt(2.0 * r * h - h * h)


@dataclass(frozen=True, kw_only=True)
class ManoeuvreLimits:
    """What the corner-turn search may use and must keep."""

    radius_m: float
    """R, smallest rear-axle turning radius."""
    lookahead_m: float
    """Shortest alignment straight before reversing (eq. 3.7, first case)."""
    margin_m: float
    """Distance every outline corner keeps from the levee."""
    body: np.ndarray
    """Tractor and implement corners (8, 2), rear-axle body frame (`body_points`)."""
    offset_m: float
    """Implement centre behind the rear axle."""
    centre_margin_m: float
    """Distance the implement centre keeps from the levee: 0.5 w (diagnostic 1, sec. 3.2)."""

    @cached_property
    def key(self) -> tuple:
        """A hashable identity of these limits (cache keys)."""
        return (self.radius_m, self.lookahead_m, self.margin_m, self.body.tobytes(),
                self.offset_m, self.centre_margin_m)

    @cached_property
    def points(self) -> np.ndarray:
        """Body corners plus the implement centre (9, 2), rear-axle body frame."""
        return np.vstack([self.body, [[-self.offset_m, 0.0]]])

    @cached_property
    def point_margins(self) -> np.ndarray:
        """Required clearance of each of `points`."""
        return np.r_[np.full(len(self.body), self.margin_m), self.centre_margin_m]


@dataclass(frozen=True)
class HeadlandPass:
    """One headland pass: rear axle on `origin + t * direction`, t from `t_start` to `t_max`."""

    loop: int
    """0 for the outermost round."""
    edge: int
    offset_m: float
    """L_c (eq. 3.4, plus clearance), implement centre from the levee."""
    origin: np.ndarray
    direction: np.ndarray
    t_start: float
    """Where reversing into the corner brings the rear axle (implement at the gap p_k)."""
    t_max: float
    """Farthest the rear axle may go forward with the outlines inside."""
    clean_up: bool = False
    """A corner clean-up: the previous pass's line driven the other way, from the corner it
    ran into, just far enough to till the notch its forward end left (`headland_legs`)."""
    work_offset_m: float | None = None
    """Where the pass works once aligned (implement centre from the levee): nearer the levee
    than `offset_m`, reached by a forward S after the reversing (`ShiftOut`); None: at
    `offset_m`."""
    shift: ShiftOut | None = None
    """The S to `work_offset_m` where one fits (`with_shift_out`)."""
    curve_in: CurveJoin | None = None
    """The forward arc from the previous pass at a gentle vertex (`follow_curves`); the
    pass then starts at its end (`t_start`), without reversing and without a shift out."""

    def moved(
        self, cf: ConvexField, extra_m: float, limits: ManoeuvreLimits
    ) -> HeadlandPass | None:
        """This pass reached `extra_m` farther from its edge (None when no longer than
        `MIN_PASS_M`); it still shifts out to `work_offset_m` where it can."""
        origin = self.origin + extra_m * cf.normals[self.edge]
        t0, t1 = line_extent(cf, origin, self.direction, limits)
        if t1 - t0 < MIN_PASS_M:
            return None
        moved = replace(
            self, offset_m=self.offset_m + extra_m, origin=origin, t_start=t0, t_max=t1, shift=None
        )
        return moved.with_shift_out(cf, limits)

    def unjoined(self, cf: ConvexField, limits: ManoeuvreLimits) -> HeadlandPass:
        """This pass without its arc in, starting where its line lets a turn reach it."""
        t0, _ = line_extent(cf, self.origin, self.direction, limits)
        return replace(self, t_start=t0, curve_in=None)

    def reversed(self, cf: ConvexField, limits: ManoeuvreLimits) -> HeadlandPass:
        """The clean-up of this pass's forward end: its line driven the other way."""
        t0, t1 = line_extent(cf, self.origin, -self.direction, limits)
        return replace(
            self, direction=-self.direction, t_start=t0, t_max=t1, clean_up=True,
            work_offset_m=None, shift=None,
        )

    def with_shift_out(self, cf: ConvexField, limits: ManoeuvreLimits) -> HeadlandPass:
        """This pass with the S out to `work_offset_m` (`ShiftOut.fitting`), where one fits."""
        if self.work_offset_m is None or self.offset_m - self.work_offset_m < 1e-6:
            return self
        return replace(self, shift=ShiftOut.fitting(cf, limits, self))

    def pose(self, t: float) -> np.ndarray:
        """Rear-axle pose at t on the line the pass is reversed onto."""
        return _pose_on(self.origin, self.direction, t)

    @property
    def end_t_max(self) -> float:
        """Latest rear-axle t on the reach line where the pass's work may end."""
        return self.t_max if self.shift is None else self.shift.turn_t_max

    @property
    def work_origin(self) -> np.ndarray:
        """Origin of the line the pass works on once aligned (t as for `origin`)."""
        return self.origin if self.shift is None else self.shift.origin

    def work_legs(self, end: float) -> list[Leg]:
        """The pass worked from its start until a corner turn leaves its reach line at
        rear-axle t = `end`: implement down to there, or with a shift out to `end` plus the
        S's length on the work line and back by the reversing S (a corner-turn leg)."""
        if self.shift is None:
            poses = np.vstack([self.pose(self.t_start), self.pose(end)])
            return [Leg(SegmentKind.HEADLAND_PASS, poses, hitch=True)]
        ended = _pose_on(self.work_origin, self.direction, end + self.shift.length_m)
        work = np.vstack([self.shift.poses, ended])
        return [
            Leg(SegmentKind.HEADLAND_PASS, work, hitch=True),
            Leg(SegmentKind.CORNER_TURN, self.shift.back(self, end), reverse=True),
        ]

    def implement_end(self, end: float, limits: ManoeuvreLimits) -> np.ndarray:
        """Implement centre (x, y) where `work_legs(end)` stops working."""
        t = end if self.shift is None else end + self.shift.length_m
        return self.work_origin + (t - limits.offset_m) * self.direction


@dataclass(frozen=True)
class ShiftOut:
    """A forward S of two arcs that takes a pass from the line it is reversed onto to its
    work line nearer the levee, and the same S driven backwards at the pass's end, back to
    that line for the corner turn (beyond the dissertation, see the module docstring)."""

    origin: np.ndarray
    """Origin of the work line."""
    poses: np.ndarray
    """The S, rear axle, from the pass's start pose to the work line."""
    length_m: float
    """Along-track length of the S."""
    turn_t_max: float
    """Latest rear-axle t on the reach line where the S back ends (a corner turn starts)."""

    @classmethod
    def fitting(cls, cf: ConvexField, limits: ManoeuvreLimits, p: HeadlandPass) -> ShiftOut | None:
        """The tightest S of `SHIFT_RADII` from the pass's start out to its work offset that
        keeps the outlines inside, at the start and, driven back, before the end (as late as
        the work line allows, or up to `COARSE_STEP_M` earlier where the front swings over
        the levee ahead) with `MIN_PASS_M` of work line between; else None."""
        assert p.work_offset_m is not None
        shift = p.offset_m - p.work_offset_m
        origin = p.origin - shift * cf.normals[p.edge]
        _, t_max = line_extent(cf, origin, p.direction, limits)
        for ratio in SHIFT_RADII:
            rho = ratio * limits.radius_m
            length = s_curve_length_m(shift, rho, rho)
            beta = math.acos(1.0 - 0.5 * shift / rho)  # the levee is on the pass's right
            first = arc(p.pose(p.t_start), rho, -beta)
            poses = join(first, arc(first[-1], rho, beta))
            if not fits(cf, poses, limits):
                continue
            latest = min(p.t_max, t_max - length)
            for back in latest - SEARCH_STEP_M * np.arange(round(COARSE_STEP_M / SEARCH_STEP_M)):
                if back - p.t_start < 2.0 * length + MIN_PASS_M:
                    return None
                if fits(cf, _along(poses, p.direction, back - p.t_start), limits):
                    return cls(origin, poses, length, float(back))
        return None

    def back(self, p: HeadlandPass, t: float) -> np.ndarray:
        """The S back from the work line onto pass `p`'s reach line at t (driven reversing)."""
        return _along(self.poses, p.direction, t - p.t_start)[::-1]


@dataclass(frozen=True)
class CurveJoin:
    """A forward arc (rear axle, radius >= R) from one headland pass to the next at a gentle
    levee vertex: the round follows a curved levee as one continuous pass (beyond the
    dissertation, whose corner turns assume every vertex is a real corner)."""

    poses: np.ndarray
    """The arc, rear-axle poses from the pass it leaves to the pass it joins."""
    leave_t: float
    """Rear-axle t on the pass it leaves where the arc starts."""
    join_t: float
    """Rear-axle t on the pass it joins where the arc ends."""

    @classmethod
    def fitting(
        cls,
        cf: ConvexField,
        limits: ManoeuvreLimits,
        a: HeadlandPass,
        b: HeadlandPass,
        room: tuple[float, float],
        *,
        max_turn_deg: float = CURVE_MAX_TURN_DEG,
    ) -> CurveJoin | None:
        """The arc from pass `a` onto pass `b`, tangent to both lines, of the largest radius
        whose tangent points lie within `room` = (how far back along `a`, how far on along
        `b` from the lines' crossing, metres) and at least R; None where the lines turn by
        more than `max_turn_deg` (or not left), that radius is below R or the outlines leave
        the levee on it."""
        turn = _turn(a, b)
        if not 0.0 < turn <= math.radians(max_turn_deg) + 1e-9:
            return None
        t_cross, s_cross = _crossing(a, b)
        tangent = min(room)
        radius = min(tangent / math.tan(0.5 * turn), MAX_CURVE_RADIUS_M)
        if radius < limits.radius_m - 1e-9:
            return None
        tangent = radius * math.tan(0.5 * turn)
        leave_t, join_t = t_cross - tangent, s_cross + tangent
        poses = arc(a.pose(leave_t), radius, turn)
        poses[-1] = b.pose(join_t)  # the same pose up to rounding
        if not fits(cf, poses, limits):
            return None
        return cls(poses, float(leave_t), float(join_t))


MAX_CURVE_RADIUS_M = 1.0e4
"""Largest arc radius a `CurveJoin` uses: at nearly collinear vertices it is a straight."""


def vertex_turns(cf: ConvexField) -> np.ndarray:
    """Heading change (rad, left > 0) of the levee at each vertex k, from edge k - 1 to
    edge k."""
    edges = np.roll(cf.vertices, -1, axis=0) - cf.vertices
    headings = np.arctan2(edges[:, 1], edges[:, 0])
    return np.angle(np.exp(1j * (headings - np.roll(headings, 1))))


def _turn(a: HeadlandPass, b: HeadlandPass) -> float:
    """Heading change (rad, left > 0) from pass `a`'s direction to pass `b`'s."""
    cross = a.direction[0] * b.direction[1] - a.direction[1] * b.direction[0]
    return math.atan2(cross, float(a.direction @ b.direction))


def _crossing(a: HeadlandPass, b: HeadlandPass) -> tuple[float, float]:
    """Rear-axle t on `a` and on `b` where their (non-parallel) lines cross."""
    (ux, uy), (vx, vy) = a.direction, b.direction
    dx, dy = b.origin - a.origin
    cross = ux * vy - uy * vx  # Cramer's rule on t u - s v = d
    return float((dx * vy - dy * vx) / cross), float((dx * uy - dy * ux) / cross)


def _joinable(cf: ConvexField, a: HeadlandPass, b: HeadlandPass) -> bool:
    """Whether `b` follows `a` along the levee at a gentle vertex (`CURVE_MAX_TURN_DEG`)."""
    n = len(cf.vertices)
    if a.loop != b.loop or a.clean_up or b.clean_up or b.edge != (a.edge + 1) % n:
        return False
    return bool(gentle(_turn(a, b)))


def _curve_pass(
    cf: ConvexField, p: HeadlandPass, extra_m: float, limits: ManoeuvreLimits
) -> HeadlandPass:
    """Pass `p` on a curved stretch: `extra_m` farther from its edge, no shift out (its
    straight may be short or empty at a tight bend: the arcs into and out of it drive it)."""
    origin = p.origin + extra_m * cf.normals[p.edge]
    t0, t1 = line_extent(cf, origin, p.direction, limits)
    return replace(
        p, offset_m=p.offset_m + extra_m, origin=origin, t_start=t0, t_max=t1,
        work_offset_m=None, shift=None,
    )


def follow_curves(
    cf: ConvexField, passes: list[HeadlandPass], limits: ManoeuvreLimits
) -> list[HeadlandPass]:
    """`passes` (no clean-ups) with every run of passes that meet at gentle vertices joined
    by forward arcs (`CurveJoin`), each pass then starting where the arc into it ends.

    The passes at a bend whose arc swings an outline corner over the levee (the implement's
    rear and the tractor's front swing out by about c^2 / (2 (rho + w/2)), c their distance
    from the rear axle) move in step by step (`_joined_run`); where that does not help,
    corner turns join what the arcs cannot. Each arc may use half of each line it joins,
    between the crossings with its neighbours' lines.
    """
    joined = [False] + [_joinable(cf, a, b) for a, b in itertools.pairwise(passes)]
    result = list(passes)
    k = 0
    while k < len(passes):
        end = k + 1
        while end < len(passes) and joined[end]:
            end += 1
        if end - k > 1:
            result[k:end] = _joined_run(cf, passes, k, end, limits)
        k = end
    return result


def _joined_run(
    cf: ConvexField, passes: list[HeadlandPass], k: int, end: int, limits: ManoeuvreLimits
) -> list[HeadlandPass]:
    """Passes k..end-1 (each joinable to the next) joined by arcs (`follow_curves`).

    The whole run moves in by the least of `CURVE_RUN_EXTRA_M` at which every arc fits (a
    round change out of it, a reversing corner turn, needs the same room). Where none
    does, every pass starts at its own offset; both passes of an arc that does not fit move
    one `CURVE_OFFSET_STEP_M` further in, and their neighbours follow to stay within a step,
    until every arc fits or a pass would pass `CURVE_MAX_EXTRA_M`: those moves stay local
    to the tight bends.
    """
    original = passes[k:end]
    tries = []
    for extra in CURVE_RUN_EXTRA_M:
        run = [_curve_pass(cf, p, extra, limits) for p in original]
        joins = _run_joins(cf, run, limits)
        if all(joins):
            return _with_joins(run, joins)
        tries.append((run, joins))
    top = round(CURVE_MAX_EXTRA_M / CURVE_OFFSET_STEP_M)
    level = np.zeros(len(original), dtype=int)
    run, joins = tries[0]  # every pass at its own offset (CURVE_RUN_EXTRA_M starts at 0)
    while not all(joins):
        budget.check()
        wanted = level.copy()
        for i, curve in enumerate(joins):
            if curve is None:
                wanted[i : i + 2] = level[i : i + 2] + 1
        for i in range(1, len(wanted)):  # neighbours within one step
            wanted[i] = max(wanted[i], wanted[i - 1] - 1)
        for i in range(len(wanted) - 2, -1, -1):
            wanted[i] = max(wanted[i], wanted[i + 1] - 1)
        if wanted.max() > top:
            break
        for j in np.flatnonzero(wanted != level):
            run[j] = _curve_pass(cf, original[j], wanted[j] * CURVE_OFFSET_STEP_M, limits)
        level = wanted
        joins = _run_joins(cf, run, limits)
    return _with_joins(run, joins)


def _run_joins(
    cf: ConvexField, run: list[HeadlandPass], limits: ManoeuvreLimits
) -> list[CurveJoin | None]:
    """The arc between each consecutive pair of `run` (None where none fits)."""
    crossings = [_crossing(a, b) for a, b in itertools.pairwise(run)]
    joins: list[CurveJoin | None] = []
    for i, (t_cross, s_cross) in enumerate(crossings):
        a, b = run[i], run[i + 1]
        back = t_cross - (crossings[i - 1][1] if i > 0 else a.t_start)
        on = (crossings[i + 1][0] if i + 1 < len(crossings) else b.t_max) - s_cross
        joins.append(CurveJoin.fitting(cf, limits, a, b, (0.5 * back, 0.5 * on)))
    return joins


def _without_short_ends(
    cf: ConvexField, passes: list[HeadlandPass], limits: ManoeuvreLimits
) -> list[HeadlandPass]:
    """`passes` without those shorter than `MIN_PASS_M` that a turn must reach or leave
    from their straight: a short pass stays where an arc (or the start of its round, before
    the arc out of it) leads into it and an arc (or the end of the work) leads on from it.
    A pass after a dropped one starts unjoined, where it was reached."""

    def driven(i: int, p: HeadlandPass) -> bool:
        onward = passes[i + 1].curve_in if i + 1 < len(passes) else None
        entered = p.curve_in is not None or (
            onward is not None and onward.leave_t >= p.t_start - 1e-9
        )
        return entered and (onward is not None or i + 1 == len(passes))

    passes = list(passes)
    per_round = Counter(p.loop for p in passes)
    while True:
        short = [
            i for i, p in enumerate(passes)
            if p.t_max - p.t_start < MIN_PASS_M and not driven(i, p)
        ]
        if not short:
            return passes
        loop = passes[short[0]].loop
        if sum(p.loop == loop for p in passes) <= 0.5 * per_round[loop]:
            raise PlanningError(
                f"headland round {loop + 1} bends too tightly for its passes to be joined "
                f"or reached (R {limits.radius_m} m)"
            )
        i = short[0]
        if i + 1 < len(passes) and passes[i + 1].curve_in is not None:
            passes[i + 1] = passes[i + 1].unjoined(cf, limits)
        del passes[i]


def _with_joins(run: list[HeadlandPass], joins: list[CurveJoin | None]) -> list[HeadlandPass]:
    """`run` with each pass after an arc starting at its end."""
    out = [run[0]]
    for p, curve in zip(run[1:], joins, strict=True):
        out.append(p if curve is None else replace(p, t_start=curve.join_t, curve_in=curve))
    return out


def _pose_on(origin: np.ndarray, direction: np.ndarray, t: float) -> np.ndarray:
    """Rear-axle pose (x, y, heading) at t on the line `origin + t * direction`."""
    x, y = origin + t * direction
    return np.array([x, y, math.atan2(direction[1], direction[0])])


def _along(poses: np.ndarray, direction: np.ndarray, distance_m: float) -> np.ndarray:
    """`poses` moved `distance_m` along unit `direction`."""
    return np.column_stack([poses[:, :2] + distance_m * direction, poses[:, 2]])


def fits(cf: ConvexField, poses: np.ndarray, limits: ManoeuvreLimits) -> bool:
    """Whether tractor and implement keep `margin_m` from the levee at all rear-axle poses."""
    spare = point_clearance(cf, poses, limits.points) - limits.point_margins
    return bool(spare.min() >= -1e-6)


def line_extent(
    cf: ConvexField, origin: np.ndarray, direction: np.ndarray, limits: ManoeuvreLimits
) -> tuple[float, float]:
    """(t_min, t_max) of the rear axle on a line, heading `direction`, outlines inside.

    Every body corner b at rear axle origin + t u lies at origin + (t + b_x) u + b_y u_perp;
    each edge's half-plane bounds t from one side (or not at all when parallel).
    """
    u = np.asarray(direction, dtype=float)
    perp = np.array([-u[1], u[0]])
    base = cf.distances(origin)  # (E,)
    along = cf.normals @ u
    across = cf.normals @ perp
    pts = limits.points
    need = (
        limits.point_margins[:, None]
        - base[None, :]
        - pts[:, :1] * along[None, :]
        - pts[:, 1:] * across[None, :]
    )
    t_min, t_max = -math.inf, math.inf
    parallel = np.abs(along) < 1e-9
    if np.any(need[:, parallel] > 1e-9):
        return math.inf, -math.inf
    ahead, behind = along < -1e-9, along > 1e-9
    if ahead.any():
        t_max = float((need[:, ahead] / along[ahead]).min())
    if behind.any():
        t_min = float((need[:, behind] / along[behind]).max())
    return t_min, t_max


def headland_passes(
    cf: ConvexField,
    offsets: np.ndarray,
    first_edge: int,
    limits: ManoeuvreLimits,
    *,
    clean_ups: bool | Collection[int] = False,
    outermost_work_offset_m: float | None = None,
    overrun: int = 0,
) -> list[HeadlandPass]:
    """Passes of every round (outermost first), edges counter-clockwise from `first_edge`;
    passes that meet at gentle vertices are joined by forward arcs (`follow_curves`).

    With `overrun` k the first round drives on over its first k passes again and the
    others start k edges later: the rounds then change at another vertex
    (`round_change_overruns`). Where a round change falls on a gentle vertex, the next round
    starts up to `SPIRAL_MAX_SKIP` edges on, reached by a forward arc (`_spiral_in`), where
    one fits; else a corner turn changes rounds there.

    With `clean_ups` (True: every edge; else the edges named) the outermost passes but the
    last of all are followed by their clean-ups (`HeadlandPass.reversed`), tried by
    `headland_legs` where a turn allows it. With `outermost_work_offset_m` the first round's
    passes shift out to that offset once aligned, where an S fits (`ShiftOut`).
    """
    n = len(cf.vertices)
    edges = np.roll(cf.vertices, -1, axis=0) - cf.vertices
    turns = vertex_turns(cf)
    at_gentle = gentle(turns)
    closed = not np.any(~at_gentle)  # every vertex gentle (a circle): one run round the ring

    def round_of(loop: int, start: int, count: int) -> list[HeadlandPass]:
        """The `count` passes of round `loop` from edge `start` on (wrapping round)."""
        if closed:  # its arcs depend on where the round starts
            return list(joined(loop, start % n, count))
        ring = joined(loop, int(np.flatnonzero(~at_gentle)[0]), n)
        ring = sorted(ring, key=lambda p: p.edge)
        passes = [ring[(start + k) % n] for k in range(count)]
        if passes[0].curve_in is not None:  # the round starts here: reached otherwise
            passes[0] = passes[0].unjoined(cf, limits)
            onward = passes[1].curve_in if count > 1 else None
            if onward is not None and onward.leave_t < passes[0].t_start:
                _rejoin_after(cf, limits, passes, 0)
        return passes

    def joined(loop: int, start: int, count: int) -> tuple[HeadlandPass, ...]:
        """Round `loop`'s passes along `count` edges from `start`, each joined to the one
        before it where their vertex is gentle (`follow_curves`), kept in `_ROUNDS`."""
        key = (cf.vertices.tobytes(), loop, float(offsets[loop]),
               outermost_work_offset_m if loop == 0 else None, limits.key, start, count)
        if key in _ROUNDS:
            return _ROUNDS[key]
        plain = []
        for k in range(count):
            e = (start + k) % n
            u = edges[e] / np.hypot(*edges[e])
            origin = cf.vertices[e] + offsets[loop] * cf.normals[e]
            t0, t1 = line_extent(cf, origin, u, limits)
            work = outermost_work_offset_m if loop == 0 else None
            p = HeadlandPass(loop, e, float(offsets[loop]), origin, u, t0, t1, work_offset_m=work)
            plain.append(p.with_shift_out(cf, limits) if t1 - t0 >= MIN_PASS_M else p)
        if len(_ROUNDS) >= ROUND_CACHE_SIZE:
            _ROUNDS.pop(next(iter(_ROUNDS)))
        _ROUNDS[key] = tuple(follow_curves(cf, plain, limits))
        return _ROUNDS[key]

    passes = round_of(0, first_edge, n + overrun)
    start = first_edge + overrun
    for loop in range(1, len(offsets)):
        for skip in range(1, SPIRAL_MAX_SKIP + 1) if at_gentle[start % n] else ():
            if closed:  # a quick look at the round joined from edge 0 first
                ring = joined(loop, 0, n)
                first, second = ring[(start + skip) % n], ring[(start + skip + 1) % n]
                if _spiral_in(cf, limits, passes[-1], [first, second]) is None:
                    continue
            inner = round_of(loop, start + skip, n)
            curve = _spiral_in(cf, limits, passes[-1], inner)
            if curve is not None:
                inner[0] = replace(inner[0], t_start=curve.join_t, curve_in=curve)
                start += skip
                break
        else:
            inner = round_of(loop, start, n)
        passes += inner
    passes = _without_short_ends(cf, passes, limits)
    if clean_ups is False:
        return passes
    edges_cleaned = range(n) if clean_ups is True else frozenset(clean_ups)
    with_clean_ups = []
    for i, p in enumerate(passes):
        with_clean_ups.append(p)
        if (
            p.loop == 0
            and p.edge in edges_cleaned
            and i + 1 < len(passes)
            and passes[i + 1].curve_in is None
        ):
            with_clean_ups.append(p.reversed(cf, limits))
    return with_clean_ups


ROUND_CHANGE_WINDOW_M = 15.0
"""Levee length either side of a vertex over which a round change's reversing corner turn
needs the levee straight (about its alignment plus reversing approach)."""
ROUND_CHANGE_TRIES = 3
"""Vertices tried for the change from round to round (`round_change_overruns`)."""


def round_change_overruns(cf: ConvexField, first_edge: int) -> list[int]:
    """`headland_passes(overrun=...)` values to try, best first: 0 (the rounds change
    where they start), then the edges to the vertices a reversing corner turn suits best
    on a curved levee: real corners (turn > `CURVE_MAX_TURN_DEG`) first, then those with
    the least heading change within `ROUND_CHANGE_WINDOW_M` along the levee.
    At most `ROUND_CHANGE_TRIES`; only 0 where the start is a real corner.
    """
    v = cf.vertices
    n = len(v)
    edges = np.roll(v, -1, axis=0) - v
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    turns = np.abs(vertex_turns(cf))
    smooth = turns <= _GENTLE_MAX_RAD
    if not smooth[first_edge]:
        return [0]
    # heading change within the window either side of each vertex (the levee's bend there)
    at = np.r_[0.0, np.cumsum(lengths)[:-1]]  # distance along the levee to vertex k
    apart = np.abs(at[:, None] - at[None, :])
    apart = np.minimum(apart, lengths.sum() - apart)
    bend = (turns[None, :] * (apart <= ROUND_CHANGE_WINDOW_M)).sum(axis=1)
    score = np.where(smooth, bend, -1.0)
    order = [int((k - first_edge) % n) for k in np.argsort(score, kind="stable")]
    return [0, *[k for k in order if k != 0][: ROUND_CHANGE_TRIES - 1]]


def corner_turn(
    cf: ConvexField,
    limits: ManoeuvreLimits,
    line: tuple[np.ndarray, np.ndarray, float, float],
    target: np.ndarray,
    kind: SegmentKind = SegmentKind.CORNER_TURN,
    *,
    shortest: bool = False,
) -> tuple[float, list[Leg]]:
    """Search where to leave a line and the turn that reverses into `target` (rear-axle pose).

    `line` = (origin, direction, t_lo, t_hi): the tractor drives forward on it and may end
    anywhere in [t_lo, t_hi]; the latest feasible end is taken, or with `shortest` the end
    within `SHORTEST_WINDOW_M` of it that makes line plus turn shortest (ending a little
    earlier often saves the easing arc or a long alignment; tried every `SHORTEST_STEP_M`).
    Returns that t and the legs (forward
    turn with alignment, then the reversing S and straight).
    Raises PlanningError when no end in the range allows a turn inside the levee.
    """
    origin, u, t_lo, t_hi = line
    heading = math.atan2(u[1], u[0])

    def turn_at(t: float) -> list[Leg] | None:
        budget.check()
        return _turn_from(cf, limits, np.array([*(origin + t * u), heading]), target, kind)

    found = _latest_turn(turn_at, t_lo, t_hi)
    if found is None:
        raise PlanningError(
            f"no corner turn into the pass at ({target[0]:.1f}, {target[1]:.1f}) keeps the "
            f"tractor inside the levee (R {limits.radius_m} m); the headland is too narrow"
        )
    latest, legs = found
    best = (latest + sum(leg.length_m for leg in legs), latest, legs)  # line + turn length
    t = latest - SHORTEST_STEP_M
    while shortest and t >= t_lo - 1e-9 and latest - t <= SHORTEST_WINDOW_M:
        start = np.array([*(origin + t * u), heading])
        if t + _turn_length_bound(limits, start, target) < best[0]:
            legs = turn_at(t)
            length = math.inf if legs is None else t + sum(leg.length_m for leg in legs)
            if length < best[0] - 1e-9:
                best = (length, t, legs)
        t -= SHORTEST_STEP_M
    return best[1], best[2]


def _latest_turn(
    turn_at: Callable[[float], list[Leg] | None], t_lo: float, t_hi: float
) -> tuple[float, list[Leg]] | None:
    """The latest t of t_hi, t_hi - `SEARCH_STEP_M`, ... >= t_lo with a turn, and that turn.

    Coarse to fine: every `COARSE_STEP_M` first, then bisecting between the last miss and
    the first hit (ending earlier leaves more room, so a turn that fits at one end fits at
    most ends before it; a failing search, the slow case, tries an eighth of the steps).
    """
    n = math.floor((t_hi - t_lo) / SEARCH_STEP_M + 1e-9)
    if n < 0:
        return None
    stride = round(COARSE_STEP_M / SEARCH_STEP_M)
    miss = -1
    for k in [*range(0, n + 1, stride), *([n] if n % stride else [])]:
        legs = turn_at(t_hi - k * SEARCH_STEP_M)
        if legs is None:
            miss = k
            continue
        while k - miss > 1:
            mid = (k + miss) // 2
            closer = turn_at(t_hi - mid * SEARCH_STEP_M)
            if closer is None:
                miss = mid
            else:
                k, legs = mid, closer
        return t_hi - k * SEARCH_STEP_M, legs
    return None


def _turn_length_bound(limits: ManoeuvreLimits, start: np.ndarray, target: np.ndarray) -> float:
    """Lower bound (m) of any `_turn_from` length: arc R through delta, the look-ahead
    alignment, and the straight distance from there back to `target`."""
    p0 = to_frame(start[None, :], target)[0]
    delta = math.remainder(-p0[2], 2.0 * math.pi)
    x, y, h = p0 if delta >= 0.0 else mirror(p0[None, :])[0]
    r = limits.radius_m
    x1, y1 = x - r * math.sin(h), y + r * math.cos(h) - r  # the arc's end, heading 0
    return r * abs(delta) + limits.lookahead_m + math.hypot(max(0.0, x1 + limits.lookahead_m), y1)


def _turn_from(
    cf: ConvexField,
    limits: ManoeuvreLimits,
    start: np.ndarray,
    target: np.ndarray,
    kind: SegmentKind,
) -> list[Leg] | None:
    canonical = to_frame(start[None, :], target)[0]
    delta = math.remainder(-canonical[2], 2.0 * math.pi)
    sides = (delta < 0.0,)
    if abs(delta) > math.pi - 1e-6:
        # a half turn (into a clean-up) may go either way: first where a half circle of R
        # ends with more room (a left one's centre is on the start's left)
        left = np.array([-math.sin(start[2]), math.cos(start[2])])
        room = cf.clearance(start[:2] + 2.0 * limits.radius_m * np.array([left, -left]))
        sides = (room[0] < room[1], room[0] >= room[1])
    for flip in sides:
        legs = _turn_to_side(cf, limits, canonical, target, kind, flip=flip)
        if legs is not None:
            return legs
    return None


def _turn_to_side(
    cf: ConvexField,
    limits: ManoeuvreLimits,
    canonical: np.ndarray,
    target: np.ndarray,
    kind: SegmentKind,
    *,
    flip: bool,
) -> list[Leg] | None:
    """`_turn_from` from `canonical` (the start in the target's frame), turning left in that
    frame or, with `flip`, right (planned as the mirror image)."""
    p0 = mirror(canonical[None, :])[0] if flip else canonical
    delta = abs(math.remainder(-p0[2], 2.0 * math.pi))

    def place(poses: np.ndarray) -> np.ndarray:
        return transform(mirror(poses) if flip else poses, target)

    local = _field_in_frame(cf, target, mirrored=flip)  # candidates are checked unplaced
    r = limits.radius_m
    for ease in EASING_RADII:
        forward = _forward_turn(p0, delta, r, ease * r)
        if not fits(local, np.vstack([p for p in forward if p is not None]), limits):
            continue
        for approach in APPROACH_RADII:
            align, back = _reverse_approach(forward[1][-1], r, approach * r, limits.lookahead_m)
            if not fits(local, np.vstack([align[1:], back]), limits):
                if not fits(local, align[-1:], limits):
                    break  # a wider approach arc needs a longer alignment: no better
                continue
            legs = [] if forward[0] is None else [Leg(kind, place(forward[0]), reverse=True)]
            return [
                *legs,
                Leg(kind, place(join(forward[1], align))),
                Leg(kind, place(back), reverse=True),
            ]
        return None
    return None


def _field_in_frame(cf: ConvexField, origin: np.ndarray, *, mirrored: bool) -> ConvexField:
    """The levee in the frame of pose `origin` (reflected in its x axis when `mirrored`)."""
    v = to_frame(np.column_stack([cf.vertices, np.zeros(len(cf.vertices))]), origin)[:, :2]
    return ConvexField((v * [1.0, -1.0])[::-1] if mirrored else v)


def _forward_turn(
    p0: np.ndarray, delta: float, radius: float, easing_radius: float
) -> tuple[np.ndarray | None, np.ndarray]:
    """Left turn through delta, after an optional reversing easing arc (see module docstring).

    With `easing_radius` > R the tractor first reverses on an arc of that radius turning
    its heading right (its rear axle moves away from the levee beside it without the body
    swinging over it), until the rear axle has moved `EASING_SHIFT_M` sideways; then it turns
    left forward through delta plus that angle with radius R. Returns (easing or None, turn).
    """
    if easing_radius <= radius:
        return None, arc(p0, radius, delta)
    gamma = math.acos(1.0 - EASING_SHIFT_M / easing_radius)
    easing = arc(p0, easing_radius, -gamma, reverse=True)
    return easing, arc(easing[-1], radius, delta + gamma)


def _reverse_approach(
    p1: np.ndarray, radius: float, approach_radius: float, lookahead: float
) -> tuple[np.ndarray, np.ndarray]:
    """Alignment straight from p1 (heading 0), then the reversing S and straight to the origin."""
    x1, shift = float(p1[0]), float(p1[1])
    r = radius + approach_radius
    h = abs(shift)
    beta = 0.0 if h < 1e-6 else (math.acos(1.0 - h / r) if h <= r else math.pi / 2)
    middle = max(0.0, h - r)
    extent = r * math.sin(beta)
    align = straight(np.array([x1, shift, p1[2]]), max(lookahead, extent - x1))
    sign = 1.0 if shift > 0 else -1.0
    parts = [align[-1:]]
    if beta > 0.0:
        parts.append(arc(parts[-1][-1], radius, sign * beta, reverse=True))
        if middle > 1e-9:
            parts.append(straight(parts[-1][-1], middle, reverse=True))
        parts.append(arc(parts[-1][-1], approach_radius, -sign * beta, reverse=True))
    tail = parts[-1][-1]
    parts.append(np.array([tail, [0.0, 0.0, tail[2]]]))
    return align, join(*parts)


def headland_legs(
    cf: ConvexField,
    passes: list[HeadlandPass],
    limits: ManoeuvreLimits,
    *,
    cover_band_m: float,
    approach: tuple[np.ndarray, np.ndarray, float, float] | None = None,
    clean_up_overlap_m: float = 0.0,
) -> list[Leg]:
    """Work legs of `passes` in order, joined by corner turns with reversing.

    `approach` is the line (origin, direction, t_lo, t_hi) the tractor drives on before the
    first pass (the connection path's straight); None starts at the first pass.
    Each pass but the last ends with its implement within `cover_band_m` of the edge ahead.
    A clean-up pass (`HeadlandPass.clean_up`) is worked where turns into it and on from it
    fit (module docstring), else once more from the next round's pass along its edge, else
    left out; its implement works `clean_up_overlap_m` past where the pass's implement
    stopped (twice the trail of a tool behind the implement centre, e.g. a leveler).
    """
    if not passes:
        return []
    passes = list(passes)
    legs: list[Leg] = []
    if approach is not None:
        passes[0], (t, turn) = _reach(cf, limits, approach, passes[0], SegmentKind.CONNECTION)
        _rejoin_after(cf, limits, passes, 0)
        o, u, t_lo, _ = approach
        heading = math.atan2(u[1], u[0])
        if t - t_lo > 1e-9:
            legs.append(
                Leg(
                    SegmentKind.CONNECTION,
                    np.array([[*(o + t_lo * u), heading], [*(o + t * u), heading]]),
                )
            )
        legs += turn
    # clean-ups whose onward turn did not fit, by edge, with where their notch ends: each
    # is tried once more at its corner, from the next round's pass along the same edge
    waiting: dict[int, tuple[HeadlandPass, np.ndarray]] = {}
    i = 0
    while i < len(passes):
        p = passes[i]
        if i + 1 == len(passes):
            legs += p.work_legs(p.end_t_max)
            break
        curve = passes[i + 1].curve_in
        if curve is not None:
            arc_leg = Leg(SegmentKind.HEADLAND_PASS, curve.poses, hitch=True)
            legs += [*replace(p, shift=None).work_legs(curve.leave_t), arc_leg]
            i += 1
            continue
        own = passes.pop(i + 1) if passes[i + 1].clean_up else None
        clean_up, notch_end = (own, None) if own is not None else waiting.pop(p.edge, (None, None))
        # a pass that shifts out ends earlier (the S back); where no turn fits from there it
        # stays on the line it was reversed onto; a clean-up, where one fits, comes first
        options = [p] if p.shift is None else [p, replace(p, shift=None)]
        cleaned = (
            None
            if clean_up is None
            else _with_clean_up(
                cf, limits, options, cover_band_m, clean_up, passes[i + 1], notch_end,
                clean_up_overlap_m,
            )
        )
        if cleaned is not None:
            work, passes[i + 1] = cleaned
            _rejoin_after(cf, limits, passes, i + 1)
            legs += work
        else:
            p, passes[i + 1], (end, turn) = _reach_from_any(
                cf, limits, options, passes[i + 1], cover_band_m
            )
            _rejoin_after(cf, limits, passes, i + 1)
            legs += [*p.work_legs(end), *turn]
            if own is not None:
                waiting[p.edge] = (own, p.implement_end(end, limits))
        i += 1
    return legs


ROUND_CACHE_SIZE = 256
"""Rounds `headland_passes` keeps joined (`follow_curves` is most of a curved field's plan
time, and the n_h, rounding and round-change searches ask for the same rounds again)."""
_ROUNDS: dict[tuple, tuple[HeadlandPass, ...]] = {}

SPIRAL_MAX_SKIP = 6
"""Most edges a round change on a curved levee spans (`_spiral_in`)."""
SPIRAL_MAX_TURN_DEG = 90.0
"""Largest heading change of a round change's arc (it spans several gentle vertices)."""


def _spiral_in(
    cf: ConvexField, limits: ManoeuvreLimits, last: HeadlandPass, inner: list[HeadlandPass]
) -> CurveJoin | None:
    """A forward arc from a round's last pass onto the first pass of the next round, which
    starts some edges on (the spiral of a round change on a curved levee: the edges it
    spans are worked at the end of that round); None where no arc of radius >= R fits
    within the two passes' straights."""
    b = inner[0]
    if not 0.0 < _turn(last, b) <= math.radians(SPIRAL_MAX_TURN_DEG):
        return None
    t_cross, s_cross = _crossing(last, b)
    after = inner[1].curve_in if len(inner) > 1 else None
    on = (b.t_max if after is None else after.leave_t) - s_cross
    return CurveJoin.fitting(
        cf, limits, last, b, (t_cross - last.t_start, on), max_turn_deg=SPIRAL_MAX_TURN_DEG
    )


def _rejoin_after(
    cf: ConvexField, limits: ManoeuvreLimits, passes: list[HeadlandPass], k: int
) -> None:
    """After pass k was reached (and maybe moved in, `_reach`), the arc out of it into pass
    k + 1 again leaves from its line (`CurveJoin.fitting` within half of each, as
    `follow_curves` joins, up to where the arc after it starts); where none fits pass k + 1
    starts unjoined and a corner turn reaches it."""
    if k + 1 >= len(passes) or passes[k + 1].curve_in is None:
        return
    a, b = passes[k], passes[k + 1]
    curve = None
    if gentle(_turn(a, b)):  # as `fitting` takes
        t_cross, s_cross = _crossing(a, b)
        after = passes[k + 2].curve_in if k + 2 < len(passes) else None
        on = 0.5 * (b.t_max - s_cross) if after is None else after.leave_t - s_cross
        curve = CurveJoin.fitting(cf, limits, a, b, (0.5 * (t_cross - a.t_start), on))
    if curve is None:
        passes[k + 1] = b.unjoined(cf, limits)
    else:
        passes[k + 1] = replace(b, t_start=curve.join_t, curve_in=curve)


def _reach_from_any(
    cf: ConvexField,
    limits: ManoeuvreLimits,
    options: list[HeadlandPass],
    target: HeadlandPass,
    cover_band_m: float,
) -> tuple[HeadlandPass, HeadlandPass, tuple[float, list[Leg]]]:
    """The corner turn into `target` (`_reach`) from the first of `options` (one pass, with
    and without its shift out) it fits from: (that option, target moved, (end, legs))."""
    for p in options[:-1]:
        try:
            return p, *_reach_from(cf, limits, p, target, cover_band_m)
        except PlanningError:
            continue
    return options[-1], *_reach_from(cf, limits, options[-1], target, cover_band_m)


def _reach_from(
    cf: ConvexField,
    limits: ManoeuvreLimits,
    p: HeadlandPass,
    target: HeadlandPass,
    cover_band_m: float,
) -> tuple[HeadlandPass, tuple[float, list[Leg]]]:
    """`_reach` into `target` from pass `p`'s end: the outermost round ends deepest (nothing
    else tills its lane by the levee); inner lanes are tilled up to the levee ahead by its
    passes."""
    line = _work_line(cf, p, limits, cover_band_m)
    return _reach(cf, limits, line, target, shortest=p.loop > 0)


def _clean_up_window(
    clean_up: HeadlandPass, notch_end: np.ndarray, limits: ManoeuvreLimits, overlap_m: float
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Where a clean-up may end: from where its implement is `overlap_m` past `notch_end`
    (the implement centre where the pass it cleans up ended), over `SHORTEST_WINDOW_M`."""
    met = float((notch_end - clean_up.origin) @ clean_up.direction) + limits.offset_m + overlap_m
    lo = max(met, clean_up.t_start + MIN_PASS_M)
    return clean_up.origin, clean_up.direction, lo, min(clean_up.t_max, lo + SHORTEST_WINDOW_M)


def _with_clean_up(
    cf: ConvexField,
    limits: ManoeuvreLimits,
    options: list[HeadlandPass],
    cover_band_m: float,
    clean_up: HeadlandPass,
    after: HeadlandPass,
    notch_end: np.ndarray | None,
    overlap_m: float,
) -> tuple[list[Leg], HeadlandPass] | None:
    """A pass, a turn into `clean_up`, the clean-up, a turn into `after`: the legs and
    `after` (both moved in where they must be); None where a turn does not fit.

    `options`: the pass with and without its shift out (the first that fits is taken),
    ending within `cover_band_m` of the edge ahead (`_work_line`). The pass ends as deep
    as a turn into the clean-up allows (the shortest such turn on an inner round); the
    clean-up works from the corner until its implement reaches `notch_end` (None: where
    this pass's implement ended), then takes the shortest turn within `SHORTEST_WINDOW_M`
    of there.
    """
    for p in options:
        line = _work_line(cf, p, limits, cover_band_m)
        try:
            cleaning, (end, turn) = _reach(cf, limits, line, clean_up, shortest=p.loop > 0)
            notch = p.implement_end(end, limits) if notch_end is None else notch_end
            window = _clean_up_window(cleaning, notch, limits, overlap_m)
            moved, (clean_end, onward) = _reach(cf, limits, window, after, shortest=True)
        except PlanningError:
            continue
        return [*p.work_legs(end), *turn, *cleaning.work_legs(clean_end), *onward], moved
    return None


def _work_line(
    cf: ConvexField, p: HeadlandPass, limits: ManoeuvreLimits, cover_band_m: float
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(origin, direction, t_lo, t_hi) on the line pass `p` is reversed onto, where its work
    may end (a corner turn start): with its implement within `cover_band_m` of the edge
    ahead, and after the S out and back of a shift out (`HeadlandPass.work_legs`)."""
    t_cover = _cover_limit(cf, p, limits.offset_m, cover_band_m)
    t_lo = p.t_start + MIN_PASS_M + (0.0 if p.shift is None else 2.0 * p.shift.length_m)
    return p.origin, p.direction, max(t_lo, t_cover), p.end_t_max


def _reach(
    cf: ConvexField,
    limits: ManoeuvreLimits,
    line: tuple[np.ndarray, np.ndarray, float, float],
    target: HeadlandPass,
    kind: SegmentKind = SegmentKind.CORNER_TURN,
    *,
    shortest: bool = False,
) -> tuple[HeadlandPass, tuple[float, list[Leg]]]:
    """Corner turn into `target`, moved inward by the least of `EXTRA_CLEARANCE_M` it must be.

    Reversing onto an outer pass needs an approach of some 20 m (module docstring); along a
    shorter edge the pass is moved a little off the levee, which allows tighter approach
    arcs, at the cost of an untilled strip that wide along that edge. A turn that fits at
    one offset fits farther in, so the least is found by bisection (failing searches are
    the slow ones) once the farthest is known to fit.
    """
    failure: PlanningError | None = None

    def attempt(k: int) -> tuple[HeadlandPass, tuple[float, list[Leg]]] | None:
        nonlocal failure
        extra = EXTRA_CLEARANCE_M[k]
        moved = target if extra == 0.0 else target.moved(cf, extra, limits)
        if moved is None:
            return None
        try:
            return moved, corner_turn(
                cf, limits, line, moved.pose(moved.t_start), kind, shortest=shortest
            )
        except PlanningError as exc:
            failure = exc
            return None

    lo, hi = 0, len(EXTRA_CLEARANCE_M) - 1
    found = attempt(lo)
    if found is not None:
        return found
    found = attempt(hi)
    if found is None:
        if failure is None:
            raise PlanningError(f"the pass along edge {target.edge} is too short to reach")
        raise failure
    while hi - lo > 1:
        mid = (lo + hi) // 2
        closer = attempt(mid)
        if closer is None:
            lo = mid
        else:
            hi, found = mid, closer
    return found


def _cover_limit(cf: ConvexField, p: HeadlandPass, offset_m: float, band_m: float) -> float:
    """Smallest rear-axle t with the implement within `band_m` of the edge the pass runs into."""
    wall = edge_ahead(cf, p.origin, p.direction)
    along = float(cf.normals[wall] @ p.direction)
    return offset_m + (band_m - float(cf.distances(p.origin)[wall])) / along


def edge_ahead(cf: ConvexField, point: np.ndarray, direction: np.ndarray) -> int:
    """The edge a ray from `point` along `direction` (unit, `map`) meets first."""
    along = cf.normals @ direction
    base = cf.distances(point)
    ahead = np.flatnonzero(along < -1e-9)
    return int(ahead[np.argmin(base[ahead] / -along[ahead])])


def connection_start(
    cf: ConvexField, exit_pose: np.ndarray, limits: ManoeuvreLimits
) -> tuple[int, list[Leg], tuple[np.ndarray, np.ndarray, float, float]]:
    """Turn from the last track's exit pose to run along the edge it heads into (Fig. 14).

    Returns the first headland edge (the one after it, counter-clockwise), the arc leg and
    the line the tractor then drives on, for `headland_legs(approach=...)`.
    """
    u = np.array([math.cos(exit_pose[2]), math.sin(exit_pose[2])])
    wall = edge_ahead(cf, exit_pose[:2], u)
    edge = cf.vertices[(wall + 1) % len(cf.vertices)] - cf.vertices[wall]
    edge_heading = math.atan2(edge[1], edge[0])
    delta = math.remainder(edge_heading - exit_pose[2], 2.0 * math.pi)
    turn = arc(exit_pose, limits.radius_m, delta)
    if not fits(cf, turn, limits):
        raise PlanningError(
            f"the connection turn from the last track at ({exit_pose[0]:.1f}, {exit_pose[1]:.1f}) "
            "leaves the levee; the headland is too narrow"
        )
    direction = edge / np.hypot(*edge)
    origin = turn[-1, :2]
    _, t_hi = line_extent(cf, origin, direction, limits)
    line = (origin, direction, 0.0, t_hi)
    return (wall + 1) % len(cf.vertices), [Leg(SegmentKind.CONNECTION, turn)], line
