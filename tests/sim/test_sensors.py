"""The GNSS/INS model: noise statistics, correlation, faults, latency settings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paddy.errors import ConfigError
from paddy.sim.sensors import GnssIns, GnssInsConfig, gauss_markov


def samples(config: GnssInsConfig, n: int = 4000, seed: int = 7) -> list:
    sensor = GnssIns(config, rng=np.random.default_rng(seed))
    return [sensor.measure(k * config.period_s, 10.0, 20.0, 0.5, 1.0) for k in range(n)]


def test_white_noise_has_the_configured_standard_deviations():
    config = GnssInsConfig(position_noise_tau_s=0.0, heading_noise_tau_s=0.0)
    out = samples(config)
    x = np.array([s.x for s in out]) - 10.0
    yaw = np.array([s.yaw for s in out]) - 0.5
    speed = np.array([s.speed for s in out]) - 1.0
    assert x.std() == pytest.approx(0.015, rel=0.08)
    assert abs(x.mean()) < 0.002
    assert yaw.std() == pytest.approx(math.radians(0.1), rel=0.08)
    assert speed.std() == pytest.approx(0.01, rel=0.08)


def test_gauss_markov_noise_is_stationary_and_correlated():
    rng = np.random.default_rng(3)
    series = gauss_markov(rng, 200_000, sigma=0.02, tau_s=2.0, step_s=0.05)
    assert series.std() == pytest.approx(0.02, rel=0.1)
    lag1 = np.corrcoef(series[:-1], series[1:])[0, 1]
    assert lag1 == pytest.approx(math.exp(-0.05 / 2.0), abs=0.01)


def test_dropouts_give_no_sample_and_outages_lose_rtk_with_larger_noise():
    config = GnssInsConfig(dropouts=((1.0, 2.0),), rtk_outages=((3.0, 50.0),),
                           position_noise_tau_s=0.0)
    out = samples(config, n=1000)
    times = np.arange(1000) * 0.05
    assert all(s is None for s, t in zip(out, times, strict=True) if 1.0 <= t < 2.0)
    kept = [(s, t) for s, t in zip(out, times, strict=True) if s is not None]
    assert all(s.rtk_fixed == (not 3.0 <= t < 50.0) for s, t in kept)
    lost = np.array([s.x for s, t in kept if 3.0 <= t < 50.0]) - 10.0
    assert lost.std() == pytest.approx(0.3, rel=0.15)
    assert all(s.stamp_s == pytest.approx(t) for s, t in kept)


def test_the_same_seed_gives_the_same_samples_and_noiseless_gives_the_truth():
    assert samples(GnssInsConfig(), 50, seed=1) == samples(GnssInsConfig(), 50, seed=1)
    truth = samples(GnssInsConfig().noiseless(), 5)
    assert all((s.x, s.y, s.yaw, s.speed) == (10.0, 20.0, 0.5, 1.0) for s in truth)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"rate_hz": 0.0}, "rate_hz must lie in"),
        ({"position_noise_m": -0.01}, "position_noise_m must be >= 0"),
        ({"dropouts": ((2.0, 1.0),)}, r"fault interval \(2.0, 1.0\)"),
    ],
)
def test_impossible_sensor_configs_are_refused(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        GnssInsConfig(**kwargs)
