"""The shipped parameter files document the core's defaults: every value they set is the
default of the core config the node builds (so a YAML file cannot drift from the code)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from paddy_bridge.node import parameter_spec
from paddy_drivers.ellipse_node import EllipseNodeConfig
from paddy_planner.planner_node import PlannerLimits

from paddy.bag.playback import PlayerConfig
from paddy.bag.recording import RecorderConfig
from paddy.devices.can_bus import CanBusConfig
from paddy.devices.dynamixel.client import BusConfig
from paddy.devices.eps.steering import EpsConfig
from paddy.devices.watchdog import WatchdogConfig
from paddy.planning.request import PlanRequest
from paddy.sim.sensors import GnssInsConfig
from paddy.tracking.tracker import TrackerConfig

ROOT = Path(__file__).resolve().parents[2]
FILES = [
    # (parameter file, node name, prefix of the configs' parameters, config classes)
    ("paddy_tracker/config/tracker.yaml", "tracker", "", (TrackerConfig,)),
    ("paddy_drivers/config/cmd_watchdog.yaml", "cmd_watchdog", "", (WatchdogConfig,)),
    ("paddy_drivers/config/ellipse.yaml", "ellipse", "", (EllipseNodeConfig,)),
    ("paddy_drivers/config/throttle.yaml", "throttle", "bus.", (BusConfig,)),
    ("paddy_drivers/config/throttle.yaml", "throttle", "watchdog.", (WatchdogConfig,)),
    ("paddy_drivers/config/eps.yaml", "eps", "can.", (CanBusConfig,)),
    ("paddy_drivers/config/eps.yaml", "eps", "eps.", (EpsConfig,)),
    ("paddy_drivers/config/eps.yaml", "eps", "watchdog.", (WatchdogConfig,)),
    ("paddy_planner/config/planner.yaml", "planner", "", (PlanRequest, PlannerLimits)),
    ("paddy_sim/config/simulator.yaml", "simulator", "gnss.", (GnssInsConfig,)),
    ("paddy_bag/config/recorder.yaml", "recorder", "", (RecorderConfig,)),
    ("paddy_bag/config/player.yaml", "player", "", (PlayerConfig,)),
]


def _flat(tree: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


@pytest.mark.parametrize(("path", "node", "prefix", "configs"), FILES,
                         ids=[f"{f[1]}-{f[2] or 'all'}" for f in FILES])
def test_parameter_file_values_are_the_core_defaults(path, node, prefix, configs):
    values = _flat(yaml.safe_load((ROOT / path).read_text())[node]["ros__parameters"])
    defaults = {
        prefix + name: spec[0]
        for config in configs for name, spec in parameter_spec(config, config()).items()
    }
    mine = {name: value for name, value in values.items() if name.startswith(prefix)}
    names = " or ".join(config.__name__ for config in configs)
    assert mine, f"{path} sets none of {names}'s parameters"
    for name, value in mine.items():
        assert name in defaults, f"{path}: {name} is not a {names} parameter"
        default = defaults[name]
        if isinstance(default, float):
            assert math.isclose(value, default, rel_tol=1e-3), f"{path}: {name}"
        else:
            assert value == default, f"{path}: {name}"
