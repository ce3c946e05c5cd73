"""The coverage bound: what any route could till with the implement and outlines inside."""

import pytest
import shapely
from builders import rectangle

from paddy.field import Field, reference_field
from paddy.planning.reach import coverage_bound_pct, reachable_swath
from paddy.planning.tillage import TillageConfig, plan_tillage
from paddy.sim.coverage import CoverageRaster
from paddy.vehicle import Implement, Tractor

TRACTOR, IMPLEMENT = Tractor(), Implement(width_m=2.2)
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
