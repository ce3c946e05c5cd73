"""Clearance to a convex levee (`paddy.geometry.clearance`), against shapely's containment."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPoint, Polygon
from shapely.geometry.polygon import orient

from paddy.geometry.clearance import ConvexField, point_clearance, pose_clearance
from paddy.geometry.frames import place

untimed = settings(deadline=None)
"""Property tests without a per-example time limit: no wall-clock assertion."""
coordinate = st.floats(-500.0, 500.0, allow_nan=False)
point = st.tuples(coordinate, coordinate)
pose = st.tuples(coordinate, coordinate, st.floats(-math.pi, math.pi))


@st.composite
def convex_levees(draw) -> Polygon:
    corners = draw(st.lists(point, min_size=3, max_size=10))
    hull = MultiPoint(corners).convex_hull
    assume(isinstance(hull, Polygon) and hull.area > 100.0)
    return orient(hull, sign=1.0)


@untimed
@given(convex_levees(), st.lists(point, min_size=1, max_size=20))
def test_clearance_is_positive_inside_negative_outside_and_the_distance_inside(levee, probes):
    cf = ConvexField(np.asarray(levee.exterior.coords)[:-1])
    probes = np.array(probes)
    clearance = cf.clearance(probes)
    clear = np.abs(clearance) > 1e-6
    inside = shapely.contains_xy(levee, probes[:, 0], probes[:, 1])
    assert np.array_equal((clearance > 0)[clear], inside[clear])
    distance = shapely.distance(levee.exterior, shapely.points(probes))
    np.testing.assert_allclose(clearance[inside], distance[inside], rtol=1e-9, atol=1e-6)


@untimed
@given(convex_levees(), st.lists(point, min_size=1, max_size=12).map(np.array),
       st.lists(pose, min_size=1, max_size=5))
def test_the_clearance_of_a_body_is_that_of_its_placed_points(levee, body, poses):
    cf = ConvexField(np.asarray(levee.exterior.coords)[:-1])
    per_point = point_clearance(cf, poses, body)
    np.testing.assert_array_equal(per_point, cf.clearance(place(body, poses)))
    np.testing.assert_array_equal(pose_clearance(cf, poses, body), per_point.min(axis=1))


def test_a_shared_convex_field_cannot_be_changed():
    cf = ConvexField([(0, 0), (60, 0), (60, 40), (0, 40)])
    assert cf.clearance(np.array([[10.0, 3.0], [30.0, 20.0], [-1.0, 5.0]])) == pytest.approx(
        [3.0, 20.0, -1.0]
    )
    with pytest.raises(ValueError, match="read-only"):
        cf.normals[0, 0] = 1.0
