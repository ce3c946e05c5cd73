"""The steering law of eq. 5.2 on the extended kinematic bicycle model (eq. 5.1).

Reading of the chapter (lines 1697-1716) and of Lenain et al. (2007), whose law eq. 5.2 is:
eq. 5.1 describes the rear-axle centre with lateral deviation y positive to the *left* of the
path and heading error theta~ = body yaw - path yaw (counter-clockwise positive), since
dy/dt = v sin(theta~ + beta_r). Eq. 5.2 is Lenain's chained-form law with the path curvature
set to zero (the route is made of straight segments), which imposes
d2y/ds2 = -K_D dy/ds - K_P y in the travelled distance s. Its y and theta~ are measured at the
look-ahead point, "the tractor virtually located" D ahead of the implement (Fig. 64): that
lead supplies most of the damping (with K_P = 0.8, K_D = 0.3 the law alone has a damping ratio
of 0.17; the look-ahead adds roughly K_P * D to K_D).

The errors this module takes are the project's (eqs. 3.9-3.10, positive to the right of
travel), i.e. the negatives of eq. 5.1's; the sign change is made here and only here.
"""

from __future__ import annotations

import math

MAX_ERROR_ANGLE_RAD = math.radians(60.0)
"""Beyond this |theta~ + beta_r| eq. 5.2 loses its authority (its cos^3 factor takes the
steering back to zero at 90 deg), so the tractor turns at full lock towards the path
heading instead."""


def steering_angle(
    lateral_m: float,
    heading_rad: float,
    *,
    wheelbase_m: float,
    max_steer_rad: float,
    gain_p: float = 0.8,
    gain_d: float = 0.3,
    sideslip_front_rad: float = 0.0,
    sideslip_rear_rad: float = 0.0,
    curvature_per_m: float = 0.0,
) -> float:
    """Front-wheel angle (rad, positive left) of eq. 5.2, clamped to +-`max_steer_rad`.

    `lateral_m` and `heading_rad` are the errors at the look-ahead point, right of travel
    positive (eqs. 3.9-3.10); the sideslip angles are eq. 5.1's beta_f, beta_r (rad).
    `curvature_per_m` (1/m, positive left) is the curvature c of the path the rear axle must
    drive, in the direction of travel; 0 gives eq. 5.2 exactly, otherwise Lenain et al.'s
    law before the chapter's c = 0 simplification (without its dc/ds term):
    delta = atan{L/cos(b_r) [cos^3(t)/a^2 (-K_P y - K_D a tan t + c a tan^2 t) + c cos(t)/a]
    + tan(b_r)} - b_f, with t = theta~ + b_r and a = 1 - c y.
    """
    y = -lateral_m
    angle = -heading_rad + sideslip_rear_rad
    if abs(angle) > MAX_ERROR_ANGLE_RAD:
        return -math.copysign(max_steer_rad, angle)
    c = curvature_per_m
    alpha = max(1.0 - c * y, 0.1)
    tan_angle, cos_angle = math.tan(angle), math.cos(angle)
    curvature_term = (
        cos_angle**3
        / alpha**2
        * (-gain_p * y - gain_d * alpha * tan_angle + c * alpha * tan_angle**2)
        + c * cos_angle / alpha
    )
    delta = (
        math.atan(
            wheelbase_m * curvature_term / math.cos(sideslip_rear_rad) + math.tan(sideslip_rear_rad)
        )
        - sideslip_front_rad
    )
    return min(max(delta, -max_steer_rad), max_steer_rad)
