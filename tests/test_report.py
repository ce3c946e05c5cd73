"""Plan and traffic figures: PNG files written for routes with every kind of segment."""

import math

import numpy as np
import pytest
from matplotlib.image import imread

from paddy.coverage import CoverageRaster
from paddy.field import reference_field
from paddy.machine import ROTARY, default_machine
from paddy.report import plot_plan, plot_traffic
from paddy.route import Route, SegmentKind, Waypoint

ROTARY_CULTIVATOR = default_machine().implement(ROTARY)


@pytest.fixture
def route() -> Route:
    """Two tracks joined by a turn, then a reversing stretch into a corner (field_test frame)."""
    def wp(x, y, heading, kind, *, hitch=True, reverse=False):
        return Waypoint(x=x, y=y, heading=heading, kind=kind, hitch=hitch, reverse=reverse)

    turn = [wp(50.0 + 4.0 * math.sin(a), 14.0 - 4.0 * math.cos(a), a, SegmentKind.HEADLAND_TURN,
               hitch=False) for a in np.linspace(0.0, math.pi, 12)[1:]]
    return Route((
        wp(8.0, 10.0, 0.0, SegmentKind.ENTRY, hitch=False),
        wp(50.0, 10.0, 0.0, SegmentKind.INNER_TRACK),
        *turn,
        wp(8.0, 18.0, math.pi, SegmentKind.INNER_TRACK),
        wp(4.0, 18.0, math.pi, SegmentKind.CORNER_TURN),
        wp(8.0, 18.0, math.pi, SegmentKind.CORNER_TURN, reverse=True),
    ), {"operation": "tillage", "pattern": "X"})


def test_plot_plan_writes_a_png(tmp_path, route):
    field = reference_field("field_test")
    path = tmp_path / "plan.png"
    raster = CoverageRaster(field)
    raster.sweep_route(route, ROTARY_CULTIVATOR)
    plot_plan(field, route, path, coverage=raster, operating_limit_m=1.15)
    image = imread(path)
    assert image.shape[0] > 400 and image.shape[1] > 400
    assert image[..., :3].std() > 0.05  # not blank


def test_plot_traffic_writes_a_heat_map(tmp_path, route):
    field = reference_field("field_test")
    raster = CoverageRaster(field)
    raster.sweep_route(route, ROTARY_CULTIVATOR)
    path = tmp_path / "traffic.png"
    plot_traffic(raster, path, title="field test, puddling")
    assert imread(path).shape[0] > 400
