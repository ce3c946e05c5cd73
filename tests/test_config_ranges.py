"""The `range` a config field's metadata gives its ROS parameter descriptor lies inside what
the config itself accepts: its default is in it, and either end builds, the other fields at
their defaults (`paddy_bridge.node.ConfigParameters` refuses what lies outside)."""

from __future__ import annotations

import dataclasses

import pytest

from paddy.bag.playback import PlayerConfig
from paddy.bag.recording import RecorderConfig
from paddy.devices.can_bus import CanBusConfig
from paddy.devices.dynamixel.client import BusConfig
from paddy.devices.emulators.eps_board import EpsBoardConfig
from paddy.devices.eps.steering import EpsConfig
from paddy.devices.throttle import ThrottleConfig
from paddy.devices.watchdog import WatchdogConfig
from paddy.planning.request import PlanRequest
from paddy.sim.scenario import SimConfig
from paddy.sim.sensors import GnssInsConfig
from paddy.sim.vehicle import SOILS, SoilCondition
from paddy.tracking.tracker import TrackerConfig

CONFIGS = [TrackerConfig(), WatchdogConfig(), GnssInsConfig(), SimConfig(), PlanRequest(),
           EpsConfig(), CanBusConfig(), EpsBoardConfig(), BusConfig(), ThrottleConfig(),
           PlayerConfig(), RecorderConfig(), *SOILS.values()]
RANGED = [
    pytest.param(config, f, id=f"{type(config).__name__}.{f.name}"
                 + (f"[{config.name}]" if isinstance(config, SoilCondition) else ""))
    for config in CONFIGS for f in dataclasses.fields(config) if "range" in f.metadata
]


@pytest.mark.parametrize(("config", "field"), RANGED)
def test_a_fields_range_holds_its_default_and_both_ends_build(config, field):
    low, high = field.metadata["range"]
    default = getattr(config, field.name)
    assert low < high and low <= default <= high
    assert all(type(bound) is type(default) for bound in (low, high))  # int or float, as ROS
    for end in (low, high):
        dataclasses.replace(config, **{field.name: end})


@pytest.mark.parametrize(
    "config", [TrackerConfig, WatchdogConfig, GnssInsConfig, SimConfig, PlanRequest,
               EpsConfig, CanBusConfig, EpsBoardConfig, BusConfig, ThrottleConfig,
               SoilCondition, PlayerConfig, RecorderConfig])
def test_every_numeric_field_has_a_range(config):
    # left without: the optional fields (None = automatic, NaN over ROS, which no range
    # holds) and tuples of fault intervals; the machine's geometry is no config's field
    numeric = {f.name for f in dataclasses.fields(config) if f.type in ("float", "int")}
    ranged = {f.name for f in dataclasses.fields(config) if "range" in f.metadata}
    assert numeric == ranged, numeric - ranged
