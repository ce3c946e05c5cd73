"""The GNSS/INS as the SBG Ellipse-D gives it: 20 Hz pose of the tractor reference point.

The Ellipse-D is a dual-antenna RTK GNSS fused with an IMU: it reports position and attitude
of a configured reference point (here the rear-axle centre, lever arms applied inside the
unit). Its errors are those of a Kalman-filtered solution, time-correlated rather than white,
so position and heading errors are modelled as first-order Gauss-Markov processes with the
given standard deviation and correlation time (a correlation time of 0 gives white noise).
Without RTK fix (an outage given on demand) the position error grows to the float/SBAS
level and the sample says `rtk_fixed=False`; in a dropout no sample is produced at all.
Each sample is stamped with its time of measurement and delivered `latency_s` later.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from paddy.errors import ConfigError, require_numbers
from paddy.signals import PoseSample

Interval = tuple[float, float]
"""[start, end) in seconds of simulated time."""


@dataclass(frozen=True, kw_only=True)
class GnssInsConfig:
    """Output rate, noise (1 sigma), latency and on-demand faults of the GNSS/INS."""

    rate_hz: float = field(default=20.0, metadata={"range": (1.0, 200.0)})
    position_noise_m: float = field(default=0.015, metadata={"range": (0.0, 1.0)})
    """Per-axis position error with RTK fixed (1-2 cm)."""
    position_noise_tau_s: float = field(default=2.0, metadata={"range": (0.0, 60.0)})
    """Correlation time of the position error (0: white)."""
    heading_noise_rad: float = field(default=math.radians(0.1), metadata={"range": (0.0, 0.1)})
    heading_noise_tau_s: float = field(default=1.0, metadata={"range": (0.0, 60.0)})
    speed_noise_mps: float = field(default=0.01, metadata={"range": (0.0, 1.0)})
    """White noise on the reported speed."""
    float_noise_m: float = field(default=0.3, metadata={"range": (0.0, 5.0)})
    """Per-axis position error while RTK is lost (float / SBAS solution)."""
    latency_s: float = field(default=0.02, metadata={"range": (0.0, 0.5)})
    """From measurement to delivery."""
    dropouts: tuple[Interval, ...] = ()
    """Intervals without any output."""
    rtk_outages: tuple[Interval, ...] = ()
    """Intervals without RTK fix."""

    def __post_init__(self) -> None:
        if not 0.0 < self.rate_hz <= 200.0:
            raise ConfigError(f"GNSS/INS rate_hz must lie in (0, 200], got {self.rate_hz!r}")
        require_numbers(self, "GNSS/INS", non_negative=(
            "position_noise_m",
            "position_noise_tau_s",
            "heading_noise_rad",
            "heading_noise_tau_s",
            "speed_noise_mps",
            "float_noise_m",
            "latency_s",
        ))
        for start, end in (*self.dropouts, *self.rtk_outages):
            if not end > start:
                raise ConfigError(f"fault interval ({start}, {end}) must end after it starts")

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz

    def noiseless(self) -> GnssInsConfig:
        """The same sensor without noise (faults and latency kept)."""
        return GnssInsConfig(
            rate_hz=self.rate_hz,
            position_noise_m=0.0,
            heading_noise_rad=0.0,
            speed_noise_mps=0.0,
            float_noise_m=0.0,
            latency_s=self.latency_s,
            dropouts=self.dropouts,
            rtk_outages=self.rtk_outages,
        )


def gauss_markov(
    rng: np.random.Generator,
    n: int,
    *,
    sigma: float,
    tau_s: float,
    step_s: float,
    start: np.ndarray | float = 0.0,
) -> np.ndarray:
    """n samples (n, ...) of a stationary first-order Gauss-Markov process (std `sigma`).

    x_k = a x_{k-1} + sqrt(1 - a^2) sigma w_k with a = exp(-step/tau); tau = 0 is white
    noise. `start` is the state before the first sample (its shape sets the trailing shape).
    """
    start = np.asarray(start, dtype=float)
    shocks = rng.standard_normal((n, *start.shape)) * sigma
    if tau_s <= 0.0:
        return shocks
    a = math.exp(-step_s / tau_s)
    shocks *= math.sqrt(1.0 - a * a)
    state = start
    for k in range(n):
        state = shocks[k] = a * state + shocks[k]
    return shocks


def in_any(t: float, intervals: tuple[Interval, ...]) -> bool:
    return any(start <= t < end for start, end in intervals)


class GnssIns:
    """Samples the true pose at its rate and delivers noisy `PoseSample`s after the latency."""

    BLOCK = 256
    """Noise is drawn this many samples at a time."""

    def __init__(self, config: GnssInsConfig, *, rng: np.random.Generator):
        self.config = config
        self._rng = rng
        self._position = self._heading = None
        self._cursor = self.BLOCK
        self._last_position = np.zeros(2)
        self._last_heading = 0.0

    def _refill(self) -> None:
        c, n, step = self.config, self.BLOCK, self.config.period_s
        self._position = gauss_markov(
            self._rng,
            n,
            sigma=1.0,
            tau_s=c.position_noise_tau_s,
            step_s=step,
            start=self._last_position,
        )
        self._heading = gauss_markov(
            self._rng,
            n,
            sigma=1.0,
            tau_s=c.heading_noise_tau_s,
            step_s=step,
            start=self._last_heading,
        )
        self._speed = self._rng.standard_normal(n)
        self._last_position = self._position[-1]
        self._last_heading = float(self._heading[-1])
        self._cursor = 0

    def measure(
        self, t: float, x: float, y: float, heading: float, speed: float
    ) -> PoseSample | None:
        """The sample measured at time t of the true pose (None during a dropout)."""
        if self._cursor >= self.BLOCK:
            self._refill()
        k = self._cursor
        self._cursor += 1
        c = self.config
        if in_any(t, c.dropouts):
            return None
        fixed = not in_any(t, c.rtk_outages)
        sigma = c.position_noise_m if fixed else c.float_noise_m
        ex, ey = self._position[k] * sigma
        return PoseSample(
            x=x + float(ex),
            y=y + float(ey),
            yaw=math.remainder(
                heading + float(self._heading[k]) * c.heading_noise_rad, 2 * math.pi
            ),
            speed=speed + float(self._speed[k]) * c.speed_noise_mps,
            stamp_s=t,
            rtk_fixed=fixed,
        )
