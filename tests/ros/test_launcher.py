"""The launcher reads the same YAML launch files `ros2 launch` reads, and refuses what it can't."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix
from paddy_bringup.launcher import LaunchError, load, parse_arguments, resolve

pytestmark = pytest.mark.ros

EXECUTABLES = [
    ("paddy_planner", "planner"),
    ("paddy_tracker", "tracker"),
    ("paddy_sim", "simulator"),
    ("paddy_drivers", "cmd_watchdog"),
    ("paddy_drivers", "ellipse"),
    ("paddy_drivers", "eps"),
    ("paddy_drivers", "throttle"),
    ("paddy_bringup", "launch"),
    ("paddy_bringup", "container"),
    ("paddy_bringup", "demo"),
]


@pytest.mark.parametrize(("pkg", "exe"), EXECUTABLES)
def test_every_executable_is_where_ros2_run_looks(pkg, exe):
    path = Path(get_package_prefix(pkg)) / "lib" / pkg / exe
    assert path.is_file() and os.access(path, os.X_OK)


def test_the_sim_launch_file_starts_the_four_nodes_with_their_parameter_files():
    description = load(resolve("paddy_bringup", "sim.launch.yaml"), {"rate_factor": "7.5"})
    by_name = {node.name: node for node in description.nodes}
    assert set(by_name) == {"planner", "simulator", "cmd_watchdog", "tracker"}
    sim = by_name["simulator"]
    assert "rate_factor:=7.5" in sim.ros_args
    assert "cmd:=cmd_safe" in sim.ros_args
    params_file = sim.ros_args[sim.ros_args.index("--params-file") + 1]
    assert Path(params_file).name == "simulator.yaml" and Path(params_file).is_file()
    for node in description.nodes:
        assert Path(node.command()[0]).is_file()


@pytest.mark.parametrize(("launch_file", "nodes"), [
    ("tractor.launch.yaml", {"planner", "ellipse", "eps", "throttle", "cmd_watchdog", "tracker"}),
    ("hil.launch.yaml", {"planner", "simulator", "ellipse", "eps", "throttle", "cmd_watchdog",
                         "tracker"}),
])
def test_the_driver_launch_files_start_their_nodes_with_their_parameter_files(launch_file,
                                                                              nodes):
    description = load(resolve("paddy_bringup", launch_file))
    assert {node.name for node in description.nodes} == nodes
    for node in description.nodes:
        params_file = node.ros_args[node.ros_args.index("--params-file") + 1]
        assert Path(params_file).name == f"{node.executable}.yaml" and Path(params_file).is_file()
        assert Path(node.command()[0]).is_file()


def test_the_tractor_graph_without_its_devices_starts_reports_them_down_and_stops_cleanly(
        start_graph, tmp_path):
    description = load(resolve("paddy_bringup", "tractor.launch.yaml"), {
        "ellipse_port": str(tmp_path / "ttyUSB0"), "throttle_port": str(tmp_path / "ttyUSB1"),
        "can_interface": "udp_multicast", "can_channel": "239.74.163.9",
    })
    graph = start_graph(*description.nodes)
    ready = {"ellipse": "Ellipse-D on", "eps": "EPS on", "throttle": "throttle servo 1 on",
             "tracker": "tracker ready", "planner": "planner ready", "cmd_watchdog": "watching"}
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and not all(
            text in graph.logs[name].read_text() for name, text in ready.items()):
        time.sleep(0.2)
    time.sleep(1.5)  # the drivers try their devices
    logs = {name: path.read_text() for name, path in graph.logs.items()}
    for name, text in ready.items():
        assert text in logs[name], logs[name]
    assert "servo down" in logs["throttle"]  # no servo on that port, and it says so
    assert not any("refused" in log or "Traceback" in log for log in logs.values()), logs
    codes = graph.stop()
    assert codes == dict.fromkeys(codes, 0), {name: graph.logs[name].read_text()[-2000:]
                                              for name, code in codes.items() if code}


def test_unknown_launch_arguments_are_refused_by_name():
    with pytest.raises(LaunchError, match="unknown launch arguments: \\['speed'\\]"):
        load(resolve("paddy_bringup", "sim.launch.yaml"), {"speed": "3"})


def test_unsupported_substitutions_are_refused_rather_than_run_differently(tmp_path):
    launch = tmp_path / "x.launch.yaml"
    launch.write_text(
        "launch:\n- node: {pkg: paddy_sim, exec: simulator, name: \"$(command ls)\"}\n"
    )
    with pytest.raises(LaunchError, match=r"\$\(command"):
        load(launch)


CONDITIONAL = """
launch:
- arg: {name: record, default: "false"}
- node: {pkg: paddy_sim, exec: simulator, name: simulator}
- node: {pkg: paddy_bag, exec: recorder, name: recorder, if: "$(var record)"}
- node: {pkg: paddy_tracker, exec: tracker, name: tracker, unless: "$(var record)"}
"""


@pytest.mark.parametrize(("record", "started", "skipped"), [
    ("false", ["simulator", "tracker"], ["recorder"]),
    ("True", ["simulator", "recorder"], ["tracker"]),
    ("1", ["simulator", "recorder"], ["tracker"]),
    ("0", ["simulator", "tracker"], ["recorder"]),
])
def test_if_and_unless_start_a_node_or_leave_it_out_as_ros2_launch_does(tmp_path, record,
                                                                        started, skipped):
    launch = tmp_path / "x.launch.yaml"
    launch.write_text(CONDITIONAL)
    description = load(launch, {"record": record})
    assert [node.name for node in description.nodes] == started
    assert description.skipped == skipped


def test_a_condition_that_is_no_boolean_is_refused(tmp_path):
    launch = tmp_path / "x.launch.yaml"
    launch.write_text(CONDITIONAL)
    with pytest.raises(LaunchError, match=r"recorder.*if: 'yes please' is not true, false"):
        load(launch, {"record": "yes please"})


@pytest.mark.parametrize("item", ["rate_factor=3", "rate_factor"])
def test_arguments_must_be_name_colon_equals_value(item):
    with pytest.raises(LaunchError, match="name:=value"):
        parse_arguments([item])


def test_the_demo_gives_up_only_on_a_stall_by_default_and_refuses_non_positive_limits(capsys):
    from paddy_bringup.demo import parse_args

    args = parse_args([])
    assert (args.stall_s, args.timeout_s) == (120.0, None)
    for flags in (["--stall-s", "0"], ["--timeout-s", "-5"]):
        with pytest.raises(SystemExit) as exit_info:
            parse_args(flags)
        assert exit_info.value.code == 2
        assert "must be > 0" in capsys.readouterr().err
