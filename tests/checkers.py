"""What the tests mean by a drivable route, a manoeuvre inside the levee, a covered field:
one assertion each, shared by every test file, failing with the places that break it.

The route checks are the sec. 3.2 diagnostics (`check_route`: implement centre 0.5 w inside,
no turn sharper than R, outlines inside the levee, no gaps) and the rear-axle radius; the
manoeuvre checks work on the rear-axle poses (N, 3) of legs and path pieces.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np
import pytest

from paddy.coverage import CoverageRaster, CoverageReport
from paddy.field import Field
from paddy.geometry.arcs import arc_radii
from paddy.geometry.clearance import ConvexField, pose_clearance
from paddy.machine import Implement, Tractor
from paddy.planning.diagnostics import check_route
from paddy.planning.headland import ManoeuvreLimits
from paddy.rig import rear_axle_xy
from paddy.route import Route

TOLERANCE_M = 1e-6
"""Float slack of the geometric checks, metres."""


def assert_route_drivable(field: Field, route: Route, tractor: Tractor,
                          implement: Implement) -> None:
    """Every sec. 3.2 diagnostic passes (`check_route` finds nothing)."""
    problems = check_route(field, route, tractor, implement)
    assert not problems, f"{len(problems)} problems, the first: " + "; ".join(
        f"{p.check} at waypoint {p.index}: {p.message}" for p in problems[:5])


def assert_rear_axle_arcs_at_least(route: Route, implement: Implement, radius_m: float) -> None:
    """Every circle through three consecutive rear-axle points of one travel direction (a
    cusp is no arc) has a radius >= R."""
    reverse = route.column("reverse").astype(bool)
    same = reverse[1:-1] == reverse[2:]
    radii = arc_radii(rear_axle_xy(route, implement))[same]
    worst = int(np.argmin(radii))
    assert radii[worst] >= radius_m * (1.0 - TOLERANCE_M), (
        f"radius {radii[worst]:.3f} m < R = {radius_m} m at waypoint {worst + 1}")


def ideal_coverage(field: Field, route: Route, implement: Implement) -> CoverageReport:
    """Coverage of `route` followed ideally (the 5 cm raster of `CoverageRaster`)."""
    raster = CoverageRaster(field)
    raster.sweep_route(route, implement)
    return raster.report()


def assert_covers(field: Field, route: Route, implement: Implement, *,
                  at_least_pct: float) -> CoverageReport:
    """Ideal following covers at least `at_least_pct` of the field and nothing outside it."""
    report = ideal_coverage(field, route, implement)
    assert report.outside_m2 == 0.0, f"{report.outside_m2:.3f} m2 worked outside the levee"
    assert report.covered_pct >= at_least_pct, f"covered {report.covered_pct:.2f} %"
    return report


def assert_inside_levee(field: ConvexField, poses: np.ndarray, limits: ManoeuvreLimits) -> None:
    """At every rear-axle pose (N, 3) the tractor and implement corners keep the levee margin
    and the implement centre keeps 0.5 w (diagnostic 1) from the levee."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    body = pose_clearance(field, poses, limits.body)
    centre = pose_clearance(field, poses, limits.points[-1:])
    for name, clearance, needed in (("outline", body, limits.margin_m),
                                    ("implement centre", centre, limits.centre_margin_m)):
        k = int(np.argmin(clearance))
        assert clearance[k] >= needed - TOLERANCE_M, (
            f"{name} {clearance[k]:.4f} m from the levee (< {needed} m) at pose {poses[k]}")


def assert_joined(paths: Sequence[np.ndarray]) -> None:
    """Each pose path (N, 3) starts where the one before it ends, with the same heading."""
    for k in range(1, len(paths)):
        end, start = np.asarray(paths[k - 1])[-1], np.asarray(paths[k])[0]
        assert start[:2] == pytest.approx(end[:2]), f"path {k} starts away from path {k - 1}"
        assert np.cos(start[2] - end[2]) == pytest.approx(1.0), f"heading jumps into path {k}"


def assert_arcs_at_least(paths: Sequence[np.ndarray], radius_m: float) -> None:
    """Every circle through three consecutive points of each pose path has a radius >= R."""
    for k, path in enumerate(paths):
        if len(path) > 2:
            radius = float(arc_radii(np.asarray(path)[:, :2]).min())
            assert radius >= radius_m - TOLERANCE_M, f"path {k}: radius {radius:.3f} m < R"


def eventually(condition: Callable[[], bool], timeout_s: float = 10.0) -> bool:
    """Poll `condition` every 10 ms until it holds or `timeout_s` of wall time passes (a
    device emulator or a node in another thread or process changes what it looks at);
    returns the condition."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.01)
    return condition()
