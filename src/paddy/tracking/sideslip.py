"""Observer of the front and rear sideslip angles (eqs. 5.3-5.5; Lenain et al. 2007).

Everything here uses eq. 5.1's convention: X = (y, theta~) of the rear-axle centre, y positive
to the left of the path, theta~ = body yaw - path yaw (CCW positive), v the forward speed, L
the wheelbase. Reading of the chapter:

- The observer runs on the rear-axle errors against the current straight segment: that is
  the point and path eq. 5.1 describes (zero curvature). The sideslip is a property of the
  vehicle, so the estimate is then used at the look-ahead point by eq. 5.2.
- Eq. 5.5 as printed contains H(X_dot - X^_dot); with the error dynamics the text describes
  ("the estimated output converges to the measured values" through a Hurwitz H) the observer
  error eps = X^ - X obeys d eps/dt = H eps, which gives
  u = B^-1 (X_dot + H (X^ - X) - f(X^, delta, 0, 0)) and dX^/dt = X_dot + H (X^ - X).
  That is what `sideslip_estimate` computes; H = diag(-1, -1) by default.
- X_dot is the finite difference of consecutive measurements; u is then low-pass filtered
  and clamped (the linearisation of eq. 5.3 holds for "a few degrees" only). The observer is
  frozen while reversing or below a minimum speed, where B is near singular: it holds its
  last estimate there (`restart`), and only `reset` zeroes it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def model_rates(
    y: float,
    theta: float,
    *,
    steer: float,
    speed: float,
    wheelbase_m: float,
    sideslip_front: float = 0.0,
    sideslip_rear: float = 0.0,
) -> np.ndarray:
    """f(y, theta~, delta, beta_f, beta_r) of eq. 5.1: (dy/dt m/s, dtheta~/dt rad/s)."""
    return np.array(
        [
            speed * math.sin(theta + sideslip_rear),
            speed
            * math.cos(sideslip_rear)
            * (math.tan(steer + sideslip_front) - math.tan(sideslip_rear))
            / wheelbase_m,
        ]
    )


def sideslip_jacobian(
    theta: float, *, steer: float, speed: float, wheelbase_m: float
) -> np.ndarray:
    """B of eq. 5.4: the derivative of f(X, delta, 0, 0) with respect to u = (beta_f, beta_r)."""
    return np.array(
        [
            [0.0, speed * math.cos(theta)],
            [speed / wheelbase_m * (1.0 + math.tan(steer) ** 2), -speed / wheelbase_m],
        ]
    )


def sideslip_estimate(
    estimate: np.ndarray,
    measured: np.ndarray,
    measured_rate: np.ndarray,
    *,
    steer: float,
    speed: float,
    wheelbase_m: float,
    hurwitz: np.ndarray,
) -> np.ndarray:
    """u = (beta_f, beta_r) of eq. 5.5 (rad) for estimate X^, measurement X and its rate."""
    b = sideslip_jacobian(estimate[1], steer=steer, speed=speed, wheelbase_m=wheelbase_m)
    f = model_rates(estimate[0], estimate[1], steer=steer, speed=speed, wheelbase_m=wheelbase_m)
    return np.linalg.solve(b, measured_rate + hurwitz @ (estimate - measured) - f)


@dataclass
class SideslipObserver:
    """Eqs. 5.3-5.5 run on successive measurements; `update` returns (beta_f, beta_r), rad."""

    wheelbase_m: float
    hurwitz: np.ndarray
    filter_s: float
    """Time constant (s) of the first-order filter on u."""
    max_sideslip_rad: float
    min_speed_mps: float

    def __post_init__(self) -> None:
        self._estimate: np.ndarray | None = None
        self._last: tuple[np.ndarray, float, float, float] | None = None
        self.sideslip = np.zeros(2)

    def reset(self) -> None:
        """Forget the measurement history (segment change, reverse, stop); keep nothing."""
        self._estimate = None
        self._last = None
        self.sideslip = np.zeros(2)

    def restart(self) -> None:
        """Forget the measurement history but keep the sideslip estimate (new segment)."""
        self._estimate = None
        self._last = None

    def update(
        self, y: float, theta: float, stamp_s: float, *, steer: float, speed: float
    ) -> np.ndarray:
        """Take the measurement X = (y, theta~) at `stamp_s` with the steering angle and speed
        then; returns the filtered (beta_f, beta_r).

        Discretisation: X^ is propagated over the step with dX^/dt = X_dot + H (X^ - X), and
        eq. 5.5 is evaluated at the middle of the step (mean of both ends for X, X^, delta and
        v), where the finite-difference X_dot is second-order accurate.
        """
        measured = np.array([y, theta])
        if speed < self.min_speed_mps:
            # B is near singular: hold the last estimate (slowing into a cusp the sideslip
            # is still there; zeroing it let the implement drift 5 cm on the approach)
            self.restart()
            return self.sideslip
        last, self._last = self._last, (measured, stamp_s, steer, speed)
        if last is None or self._estimate is None:
            self._estimate = measured
            return self.sideslip
        last_measured, last_stamp, last_steer, last_speed = last
        dt = stamp_s - last_stamp
        if dt <= 0.0:
            return self.sideslip
        rate = (measured - last_measured) / dt
        estimate = self._estimate + dt * (rate + self.hurwitz @ (self._estimate - last_measured))
        u = sideslip_estimate(
            0.5 * (self._estimate + estimate),
            0.5 * (last_measured + measured),
            rate,
            steer=0.5 * (last_steer + steer),
            speed=0.5 * (last_speed + speed),
            wheelbase_m=self.wheelbase_m,
            hurwitz=self.hurwitz,
        )
        self._estimate = estimate
        blend = min(dt / self.filter_s, 1.0)
        self.sideslip = np.clip(
            self.sideslip + blend * (u - self.sideslip),
            -self.max_sideslip_rad,
            self.max_sideslip_rad,
        )
        return self.sideslip
