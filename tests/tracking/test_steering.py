"""The steering law of eq. 5.2 (and Lenain's curvature term)."""

from __future__ import annotations

import functools
import math

import pytest

from paddy.tracking.steering import steering_angle

L = 2.2
steer = functools.partial(steering_angle, wheelbase_m=L, max_steer_rad=math.radians(35.0))
"""eq. 5.2 for the TX853's wheelbase and steering lock."""


@pytest.mark.parametrize(
    ("lateral", "heading", "expected"),
    [
        # on the line, aligned: straight ahead
        (0.0, 0.0, 0.0),
        # 0.1 m right of the line: y = -0.1, delta = atan(L * K_P * 0.1) = atan(0.176), left
        (0.1, 0.0, math.atan(2.2 * 0.8 * 0.1)),
        (-0.1, 0.0, -math.atan(2.2 * 0.8 * 0.1)),
        # pointing 0.1 rad right: theta~ = -0.1, delta = atan(L K_D tan(0.1) cos^3(0.1)), left
        (0.0, 0.1, math.atan(2.2 * 0.3 * math.tan(0.1) * math.cos(0.1) ** 3)),
    ],
)
def test_eq_5_2_steers_back_towards_the_line(lateral, heading, expected):
    assert steer(lateral, heading) == pytest.approx(expected)


def test_the_steering_angle_is_clamped_to_the_lock():
    assert steer(5.0, 0.0) == pytest.approx(math.radians(35.0))
    assert steer(-5.0, 0.0) == pytest.approx(-math.radians(35.0))


def test_a_huge_heading_error_stays_finite():
    assert steer(0.0, math.radians(120.0)) == pytest.approx(
        math.radians(35.0)
    )


def test_sideslip_is_compensated_on_the_line():
    # y = theta~ = 0 with tan(theta~ + beta_r) taken at theta~ = 0: eq. 5.2 gives
    # atan(L K_D (-tan b_r) cos^3(b_r) / cos b_r + tan b_r) - b_f
    bf, br = -0.01, 0.02
    expected = math.atan(
        2.2 * (-0.3 * math.tan(br)) * math.cos(br) ** 3 / math.cos(br) + math.tan(br)
    ) - bf
    got = steer(0.0, 0.0, sideslip_front_rad=bf, sideslip_rear_rad=br)
    assert got == pytest.approx(expected)


def test_with_curvature_and_no_error_the_law_is_the_kinematic_feedforward():
    assert steer(0.0, 0.0, curvature_per_m=0.25) == pytest.approx(
        math.atan(2.2 * 0.25)
    )
