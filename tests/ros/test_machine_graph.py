"""One machine for the whole graph: every node of sim.launch.yaml is given the bringup's
machine.yaml and says so in /diagnostics with the digest the core computes for that file;
a node given a machine file it cannot use ends with the one-line reason."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from paddy_bridge.node import LATCHED
from paddy_bringup.launcher import load, resolve
from std_msgs.msg import String

from paddy.machine import default_machine, load_machine, machine_from_mapping

from .graph import node_action, process_gone, spin_until

pytestmark = pytest.mark.ros
NODES = {"planner", "simulator", "cmd_watchdog", "tracker"}


def _shipped() -> Path:
    """The machine file the bringup package installs (its config/machine.yaml)."""
    return Path(get_package_share_directory("paddy_bringup")) / "config" / "machine.yaml"


def _machine_reports(client) -> dict[str, dict[str, str]]:
    """Node name -> the key/values of its latest machine status on /diagnostics."""
    reports: dict[str, dict[str, str]] = {}

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            node, _, what = status.name.partition(": ")
            if what == "machine":
                assert status.level == DiagnosticStatus.OK
                reports[node] = {kv.key: kv.value for kv in status.values}

    client.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 50)
    return reports


def test_every_node_of_the_sim_graph_reports_the_machine_of_the_bringup_file(
    client, start_graph
):
    shipped = _shipped()
    expected = load_machine(shipped)
    assert expected.digest == default_machine().digest  # the bringup file is the core's
    reports = _machine_reports(client)
    descriptions: list[str] = []
    client.create_subscription(String, "/machine_description",
                               lambda msg: descriptions.append(msg.data), LATCHED)
    description = load(resolve("paddy_bringup", "sim.launch.yaml"), {"rate_factor": "5.0"})
    graph = start_graph(*description.nodes)
    assert spin_until(client, lambda: set(reports) >= NODES and descriptions, timeout_s=40.0), (
        sorted(reports), graph.failed()
    )
    for node in NODES:
        assert reports[node]["machine_digest"] == expected.digest, node
        assert reports[node]["machine"] == expected.name, node
        assert Path(reports[node]["machine_file"]) == shipped, node
    # the machine's text, for a bag to carry: the same machine once parsed
    assert descriptions == [shipped.read_text()]
    assert machine_from_mapping(yaml.safe_load(descriptions[0])).digest == expected.digest


def test_a_node_given_an_unusable_machine_file_ends_with_the_reason(client, start_graph,
                                                                    tmp_path):
    bad = tmp_path / "machine.yaml"
    bad.write_text(_shipped().read_text().replace("wheelbase_m:", "wheel_base_m:"))
    graph = start_graph(node_action("paddy_drivers", "cmd_watchdog",
                                    params={"machine_file": str(bad)}))
    process = graph.processes["cmd_watchdog"]
    assert spin_until(client, lambda: process_gone(process.pid), timeout_s=20.0)
    assert process.wait() == 1
    log = graph.logs["cmd_watchdog"].read_text()
    assert f"machine file {bad}: missing tractor.wheelbase_m" in log
    assert "Traceback" not in log
