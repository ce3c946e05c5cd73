"""The shipped parameter files document the core's defaults: every value they set is the
default of the core config the node builds (so a YAML file cannot drift from the code)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from paddy_bridge.node import parameter_spec

from paddy.devices.watchdog import WatchdogConfig
from paddy.planning.request import PlanRequest
from paddy.sim.sensors import GnssInsConfig
from paddy.tracking.tracker import TrackerConfig

ROOT = Path(__file__).resolve().parents[2]
FILES = [
    # (parameter file, node name, prefix of the config's parameters, config class)
    ("paddy_tracker/config/tracker.yaml", "tracker", "", TrackerConfig),
    ("paddy_drivers/config/cmd_watchdog.yaml", "cmd_watchdog", "", WatchdogConfig),
    ("paddy_planner/config/planner.yaml", "planner", "", PlanRequest),
    ("paddy_sim/config/simulator.yaml", "simulator", "gnss.", GnssInsConfig),
]


def _flat(tree: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


@pytest.mark.parametrize(("path", "node", "prefix", "config"), FILES, ids=[f[1] for f in FILES])
def test_parameter_file_values_are_the_core_defaults(path, node, prefix, config):
    values = _flat(yaml.safe_load((ROOT / path).read_text())[node]["ros__parameters"])
    defaults = {prefix + name: spec[0] for name, spec in parameter_spec(config, config()).items()}
    mine = {name: value for name, value in values.items() if name.startswith(prefix)}
    assert mine, f"{path} sets none of {config.__name__}'s parameters"
    for name, value in mine.items():
        assert name in defaults, f"{path}: {name} is not a {config.__name__} parameter"
        default = defaults[name]
        if isinstance(default, float):
            assert math.isclose(value, default, rel_tol=1e-3), f"{path}: {name}"
        else:
            assert value == default, f"{path}: {name}"
