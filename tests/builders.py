"""Readable builders of what tests plan and drive on: fields and routes."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

from paddy.field import Field
from paddy.machine import ROTARY, default_machine
from paddy.planning.request import Operation
from paddy.planning.sequence.ends import TrackEnds
from paddy.planning.sequence.problem import SequenceProblem
from paddy.route import Route, SegmentKind, Waypoint
from paddy.sim.scenario import c_turn_route


def rectangle(width_m: float, depth_m: float, *, x0: float = 0.0, y0: float = 0.0,
              **options) -> Field:
    """A `width_m` (east) x `depth_m` (north) paddy with its south-west corner at (x0, y0),
    local frame; `options` go to `Field.from_vertices` (entrance, name, ...)."""
    return Field.from_vertices([(x0, y0), (x0 + width_m, y0), (x0 + width_m, y0 + depth_m),
                                (x0, y0 + depth_m)], **options)


def planned_c_turn(operation: Operation = Operation.TILLAGE) -> Route:
    """`c_turn_route` (two 25 m inner tracks joined by a C turn) as the planner publishes it
    for `operation`: the rotary's centre."""
    return Route(c_turn_route().waypoints, {"operation": operation.value, "pattern": "C"})


def route_through(points: Iterable[tuple[float, float]], *, heading: float = 0.0,
                  kind: SegmentKind = SegmentKind.INNER_TRACK, **flags) -> Route:
    """Waypoints at `points` (implement centre, m), all of one heading, kind and `flags`
    (hitch, wings, reverse, speed_mps, lbo_m)."""
    return Route(tuple(Waypoint(x=x, y=y, heading=heading, kind=kind, **flags)
                       for x, y in points))


def moved(route: Route, *, dx: float = 0.0, dy: float = 0.0, **changes) -> Route:
    """`route` shifted by (dx, dy) metres, every waypoint also given `changes` (kind, hitch,
    ...); the info is kept."""
    return Route(tuple(dataclasses.replace(w, x=w.x + dx, y=w.y + dy, **changes)
                       for w in route.waypoints), dict(route.info))


def notched(**options) -> Field:
    """A concave paddy: 60 x 50 m with a V notch from its north edge down to (30, 20)."""
    return Field.from_vertices([(0, 0), (60, 0), (60, 50), (30, 20), (0, 50)], **options)


def sequence_problem(layout: TrackEnds, **options) -> SequenceProblem:
    """`SequenceProblem.build` for `layout` with the default machine's R and rotary width w
    unless `options` (any of `build`'s keywords) say otherwise."""
    machine = default_machine()
    sizes = {"implement_width_m": machine.implement(ROTARY).width_m,
             "turn_radius_m": machine.tractor.min_turn_radius_m}
    return SequenceProblem.build(layout, **{**sizes, **options})
