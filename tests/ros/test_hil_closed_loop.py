"""Hardware in the loop: the graph drives through its real drivers, in the devices' own
bytes, to the emulated Ellipse-D, EPS board and throttle servo, and tracks as the direct
simulation of the same route and seed does."""

from __future__ import annotations

import random

import pytest
from paddy_bringup.demo import Drive, graph_run, in_process_run

from paddy.field import load_field
from paddy.tracking.records import TrackerState

pytestmark = pytest.mark.ros

DRIVE_S = 150.0
"""Simulated seconds: the entry path and the first tracks of the default field."""


@pytest.mark.usefixtures("can_between_processes")
def test_the_loop_through_the_drivers_tracks_as_the_direct_simulation(domain_id, tmp_path):
    drive = Drive(
        field=load_field("default"), logs=tmp_path / "logs", bag=tmp_path / "bag",
        launch="hil.launch.yaml",
        launch_args={"device_dir": str(tmp_path / "devices"),
                     "can_udp_port": str(random.randint(40_000, 49_999))},
        max_time_s=DRIVE_S,
    )
    hil = graph_run(drive).result
    loop, direct = hil.metrics(), in_process_run(drive, hil.route).metrics()
    assert hil.final_state is TrackerState.FOLLOWING, hil.reason  # never a safe stop
    assert loop["time_s"] == pytest.approx(DRIVE_S, abs=0.1)
    assert direct["lateral_rmse_m"] > 0.0  # the drive reached the work
    assert loop["lateral_rmse_m"] == pytest.approx(direct["lateral_rmse_m"], abs=0.02)
    assert loop["lateral_max_m"] < direct["lateral_max_m"] + 0.05
    assert loop["boundary_violations"] == direct["boundary_violations"] == 0
    logs = {p.stem: p.read_text() for p in drive.logs.glob("*.log")}
    # the poses came off the emulated Ellipse's bytes, the commands went out on its bus
    assert "connected to" in logs["ellipse"] and "servo connected" in logs["throttle"]
    assert "Traceback" not in "".join(logs.values())
