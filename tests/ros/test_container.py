"""The container runs nodes of a launch file in one process, each as the launch file
describes it, and finds a node's class through the executable `ros2 run` would start."""

from __future__ import annotations

import time

import pytest
from paddy_bag.recorder_node import RecorderNode
from paddy_bringup.container import composed, main, node_class_of, selected, split_arguments
from paddy_bringup.launcher import LaunchError, NodeAction, load, resolve
from paddy_drivers.cmd_watchdog_node import CommandWatchdogNode
from paddy_sim.simulator_node import SimulatorNode
from paddy_tracker.tracker_node import TrackerNode

from .graph import node_action

pytestmark = pytest.mark.ros

LOCKSTEP = ["simulator", "cmd_watchdog", "tracker"]
ARGUMENTS = {"rate_factor": "7.5", "seed": "3"}


@pytest.mark.parametrize(("pkg", "exe", "node_class"), [
    ("paddy_sim", "simulator", SimulatorNode),
    ("paddy_drivers", "cmd_watchdog", CommandWatchdogNode),
    ("paddy_tracker", "tracker", TrackerNode),
])
def test_an_executable_maps_to_the_node_class_its_entry_point_runs(pkg, exe, node_class):
    assert node_class_of(pkg, exe) is node_class


def test_a_node_with_an_executor_of_its_own_is_refused():
    with pytest.raises(LaunchError, match="planner spins an executor of its own"):
        node_class_of("paddy_planner", "planner")


@pytest.mark.parametrize(("pkg", "exe", "reason"), [
    ("paddy_bringup", "launch", "is not a node"),
    ("paddy_sim", "nothing", "no executable 'nothing'"),
    ("paddy_nothing", "simulator", "not installed"),
])
def test_what_is_no_node_is_refused_with_the_reason(pkg, exe, reason):
    with pytest.raises(LaunchError, match=reason):
        node_class_of(pkg, exe)


def test_a_composed_node_gets_the_arguments_of_its_launch_entry_as_its_own():
    (tracker,) = selected(load(resolve("paddy_bringup", "sim.launch.yaml")), ["tracker"])
    node = composed(tracker)
    assert node.func is TrackerNode
    assert node.keywords == {"cli_args": ["--ros-args", *tracker.ros_args],
                             "use_global_arguments": False}


def test_a_node_taking_command_line_arguments_cannot_be_composed():
    with pytest.raises(LaunchError, match="command-line arguments \\['--fast'\\]"):
        composed(NodeAction("paddy_sim", "simulator", "simulator", (), ("--fast",)))


def test_nodes_the_launch_file_lacks_are_named():
    description = load(resolve("paddy_bringup", "sim.launch.yaml"))
    with pytest.raises(LaunchError, match="no nodes \\['weather_station'\\]"):
        selected(description, ["tracker", "weather_station"])
    assert [n.name for n in selected(description, LOCKSTEP)] == LOCKSTEP


def test_the_composed_launch_file_runs_the_lockstep_loop_as_sim_launch_describes_it():
    composed_file = load(resolve("paddy_bringup", "sim_composed.launch.yaml"), ARGUMENTS)
    planner, container = composed_file.nodes
    assert (planner.pkg, planner.executable) == ("paddy_planner", "planner")
    assert (container.pkg, container.executable) == ("paddy_bringup", "container")
    path, *arguments = container.extra_args[:container.extra_args.index("--nodes")]
    assert list(container.extra_args[container.extra_args.index("--nodes") + 1:]) == LOCKSTEP
    given = dict(item.split(":=", 1) for item in arguments)
    assert {k: given[k] for k in ARGUMENTS} == ARGUMENTS
    separate = load(resolve("paddy_bringup", "sim.launch.yaml"), ARGUMENTS)
    assert selected(load(path, given), LOCKSTEP) == selected(separate, LOCKSTEP)
    assert planner == separate.nodes[0]


def test_asked_to_record_the_composed_loop_starts_the_recorder_beside_it_writing_the_bag_given():
    arguments = {**ARGUMENTS, "record": "true", "bag": "/tmp/field_run"}
    nodes = load(resolve("paddy_bringup", "sim_composed.launch.yaml"), arguments).nodes
    assert [node.name for node in nodes] == ["planner", "lockstep", "recorder"]
    assert "bag:=/tmp/field_run" in nodes[-1].ros_args
    assert node_class_of(nodes[-1].pkg, nodes[-1].executable) is RecorderNode


def test_the_containers_own_ros_arguments_go_to_rcl_and_its_launch_arguments_do_not():
    # soil:=dry and record:=true look like remaps of rcl's old syntax; they stay launch arguments
    argv = ["container", "sim.launch.yaml", "seed:=3", "soil:=dry", "--nodes", "tracker",
            "--ros-args", "-r", "__node:=lockstep", "--", "record:=true"]
    own, ros = split_arguments(argv)
    assert own == ["sim.launch.yaml", "seed:=3", "soil:=dry", "--nodes", "tracker",
                   "record:=true"]
    assert ros == ["--ros-args", "-r", "__node:=lockstep"]


def test_a_bad_launch_argument_ends_the_container_with_one_line(capsys):
    path = str(resolve("paddy_bringup", "sim.launch.yaml"))
    with pytest.raises(SystemExit) as ended:
        main(["container", path, "speed:=3", "--nodes", "tracker"])
    assert ended.value.code == 2
    assert "container: error: unknown launch arguments: ['speed']" in capsys.readouterr().err


def test_the_container_runs_the_lockstep_loop_and_exits_0_on_sigint_while_it_runs(start_graph):
    """The loop keeps the one executor busy (each answer starts the next period at once);
    the container still stops at once."""
    path = str(resolve("paddy_bringup", "sim.launch.yaml"))
    container = node_action("paddy_bringup", "container", name="lockstep")
    container = NodeAction(container.pkg, container.executable, container.name,
                           container.ros_args, (path, "rate_factor:=1000", "--nodes", *LOCKSTEP))
    graph = start_graph(container)
    log = graph.logs["lockstep"]
    deadline = time.monotonic() + 30.0
    while "commands fresh" not in log.read_text() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert "commands fresh" in log.read_text()  # tracker -> cmd_watchdog -> simulator
    time.sleep(1.0)  # the loop running
    assert graph.stop(timeout_s=5.0) == {"lockstep": 0}
    text = log.read_text()
    for name in LOCKSTEP:
        assert f"[{name}]: shutting down" in text
