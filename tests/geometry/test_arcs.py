"""Curvature of sampled paths (`paddy.geometry.arcs`): circumradii and the turn excess."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from paddy.geometry.arcs import arc_radii, turn_excess
from paddy.planning.diagnostics import TURN_TOL_RAD

untimed = settings(deadline=None)
"""Property tests without a per-example time limit: no wall-clock assertion."""
coordinate = st.floats(-500.0, 500.0, allow_nan=False)


@untimed
@given(
    st.floats(0.5, 200.0), st.tuples(coordinate, coordinate), st.floats(-10.0, 10.0),
    st.floats(0.01, 1.0), st.integers(3, 40),
)
def test_points_on_a_circle_have_its_radius_and_the_turn_excess_of_their_chords(
    radius_m, centre, start, step_rad, count
):
    angles = start + step_rad * np.arange(count)
    assume(step_rad * (count - 1) < 2.0 * math.pi - 0.01)
    xy = np.asarray(centre) + radius_m * np.column_stack([np.cos(angles), np.sin(angles)])
    np.testing.assert_allclose(arc_radii(xy), radius_m, rtol=1e-6)
    # three chords of 2 r sin(step / 2) turn 2 steps over 2 chords, midpoint to midpoint
    chord = 2.0 * radius_m * math.sin(0.5 * step_rad)
    for turn_radius_m in (0.5 * radius_m, radius_m, 2.0 * radius_m):
        np.testing.assert_allclose(
            turn_excess(xy, turn_radius_m), 2.0 * step_rad - 2.0 * chord / turn_radius_m,
            atol=1e-9,
        )


def test_an_arc_of_r_is_no_sharp_turn_and_a_corner_is():
    radius = 4.0
    h = np.linspace(0.0, math.pi / 2, 16)
    on_arc = np.column_stack([radius * np.sin(h), radius * (1 - np.cos(h))])
    assert turn_excess(on_arc, radius).max() <= TURN_TOL_RAD
    corner = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 2.0]])
    # 90 deg over 2 m of path (midpoint to midpoint) needs radius 2 / (pi / 2) = 1.27 m
    assert turn_excess(corner, radius).max() == pytest.approx(math.pi / 2 - 2.0 / radius)


@untimed
@given(st.lists(st.integers(-1000, 1000), min_size=3, max_size=20))
def test_points_on_a_line_have_no_radius(xs):
    line = np.column_stack([xs, np.multiply(xs, 2) + 3]).astype(float)  # exact: y = 2x + 3
    assert np.all(np.isinf(arc_radii(line)))
