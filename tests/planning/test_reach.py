"""The coverage bound: what any route could till with the implement and outlines inside."""

import math

import numpy as np
import pytest
import shapely
from builders import rectangle

from paddy.coverage import CoverageRaster
from paddy.field import Field, reference_field
from paddy.machine import ROTARY, default_machine
from paddy.planning.reach import (
    PAIRWISE_MAX_EDGES,
    coverage_bound_pct,
    reachable_area_m2,
    reachable_swath,
)
from paddy.planning.tillage import TillageConfig, plan_tillage

TRACTOR, IMPLEMENT = default_machine().tractor, default_machine().implement(ROTARY)
SQUARE = rectangle(60.0, 60.0)


def test_every_reachable_swath_lies_inside_the_levee_and_misses_only_its_margin_strip():
    swath = reachable_swath(SQUARE, TRACTOR, IMPLEMENT, margin_m=0.01)
    assert SQUARE.boundary.buffer(1e-9).contains(swath)
    # along the middle of an edge the swath reaches the margin and no nearer
    middle = shapely.box(20.0, 0.0, 40.0, 0.5)
    assert swath.intersection(middle).area == pytest.approx(20.0 * 0.49, rel=1e-6)
    # the centre of the field is reached everywhere
    assert swath.contains(shapely.box(5.0, 5.0, 55.0, 55.0))


def test_a_wider_margin_loses_a_strip_that_wide_along_the_levee():
    tight = reachable_swath(SQUARE, TRACTOR, IMPLEMENT, margin_m=0.01).area
    wide = reachable_swath(SQUARE, TRACTOR, IMPLEMENT, margin_m=0.05).area
    perimeter = 4 * 60.0
    assert tight - wide == pytest.approx(perimeter * 0.04, rel=0.1)


def test_acute_corners_lose_more_than_right_angles():
    unreached = {}
    for name, vertices in (
        ("square", [(0, 0), (40, 0), (40, 40), (0, 40)]),
        ("sharp", [(0, 0), (40, 0), (80, 40), (40, 40)]),  # 45 deg at vertex 0
    ):
        field = Field.from_vertices(vertices)
        swath = reachable_swath(field, TRACTOR, IMPLEMENT, margin_m=0.01)
        corner = shapely.Point(field.vertices[0]).buffer(4.0)
        unreached[name] = field.boundary.intersection(corner).area - swath.intersection(
            corner
        ).area
    assert unreached["sharp"] > 1.5 * unreached["square"] > 0.0


@pytest.mark.parametrize("name", ["trapezoid", "triangle", "rectangle"])
def test_no_plan_covers_more_than_the_bound(name):
    field = reference_field(name)
    config = TillageConfig(implement=IMPLEMENT, tractor=TRACTOR)
    raster = CoverageRaster(field)
    raster.sweep_route(plan_tillage(field, config), IMPLEMENT)
    bound = coverage_bound_pct(field, TRACTOR, IMPLEMENT, margin_m=config.levee_margin_m)
    assert raster.report().covered_pct < bound < 100.0


def _polygon(n: int, radius_m: float = 40.0) -> Field:
    angles = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    return Field.from_vertices(radius_m * np.column_stack([np.cos(angles), np.sin(angles)]),
                               tolerance_m=0.0)


@pytest.mark.parametrize(
    "field", [SQUARE, _polygon(PAIRWISE_MAX_EDGES + 6)], ids=["square", "30-gon"]
)
def test_the_dual_reachable_area_is_the_area_of_the_reachable_swath(field):
    area = reachable_area_m2(field, TRACTOR, IMPLEMENT, margin_m=0.05)
    swath = reachable_swath(field, TRACTOR, IMPLEMENT, margin_m=0.05)
    assert area == pytest.approx(swath.area, abs=1e-6)
    bound = coverage_bound_pct(field, TRACTOR, IMPLEMENT, margin_m=0.05)
    assert bound == pytest.approx(100.0 * swath.area / field.area_m2, abs=1e-9)
