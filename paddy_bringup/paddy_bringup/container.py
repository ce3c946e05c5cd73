"""container: some nodes of a YAML launch file in one process, spun by one executor.

    container FILE [name:=value ...] --nodes NAME [NAME ...]

Composition for Paddy's Python nodes (rclcpp's component containers load C++ nodes only):
each named node of the launch file (read as `paddy_bringup.launcher.load` reads it, with the
launch arguments given) is constructed with its own ROS arguments (name, namespace, parameter
files and values, remaps) as node-local arguments, and one `paddy_bridge.node.executor_for`
executor spins them all (`paddy_bridge.node.run_nodes`). Their messages still go through the
rmw, delivered within the process's one DDS participant instead of from process to process.
An executable maps to its node class through its console-script entry point, a
`paddy_bridge.node.NodeMain`; a node with an executor of its own (the planner) is refused.
`sim_composed.launch.yaml` runs the lockstep loop (simulator, cmd_watchdog, tracker) so.
"""

from __future__ import annotations

import argparse
import functools
import sys
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path

from paddy_bridge.node import NodeMain, run_nodes
from paddy_bringup.launcher import (
    LaunchDescription,
    LaunchError,
    NodeAction,
    load,
    parse_arguments,
)
from rclpy.node import Node


def node_class_of(pkg: str, executable: str) -> Callable[..., Node]:
    """The node class `ros2 run PKG EXECUTABLE` runs (its console script's `NodeMain`)."""
    try:
        entry_points = metadata.distribution(pkg).entry_points
    except metadata.PackageNotFoundError as exc:
        raise LaunchError(f"package {pkg!r} is not installed (run colcon build)") from exc
    for entry_point in entry_points.select(group="console_scripts", name=executable):
        main = entry_point.load()
        if not isinstance(main, NodeMain):
            raise LaunchError(f"{pkg}/{executable} is not a node (its main is no NodeMain)")
        if main.executor is not None:
            raise LaunchError(f"{pkg}/{executable} spins an executor of its own: run it as a "
                              f"process of its own")
        return main.node_class
    raise LaunchError(f"no executable {executable!r} in package {pkg!r}")


def composed(action: NodeAction) -> Callable[[], Node]:
    """A constructor of the node of `action` with its ROS arguments as its own."""
    if action.extra_args:
        raise LaunchError(f"node {action.name!r} takes command-line arguments "
                          f"{list(action.extra_args)}, which a container cannot give it")
    return functools.partial(
        node_class_of(action.pkg, action.executable),
        cli_args=["--ros-args", *action.ros_args], use_global_arguments=False,
    )


def selected(description: LaunchDescription, names: Sequence[str]) -> list[NodeAction]:
    """The nodes called `names`, in that order, less those their launch condition leaves out
    (`if:` / `unless:`); LaunchError naming any the file lacks."""
    by_name = {node.name: node for node in description.nodes}
    missing = [name for name in names if name not in by_name and name not in description.skipped]
    if missing:
        raise LaunchError(f"no nodes {missing} in the launch file (it has {sorted(by_name)})")
    return [by_name[name] for name in names if name in by_name]


def split_arguments(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """`argv[1:]` as (the container's own arguments, its `--ros-args ... [--]` sections:
    its name, log level). The launch arguments are `name:=value` items outside those
    sections, which rcl's `remove_ros_args` would take for remaps of the old syntax and drop
    where both sides look like names (`soil:=wet`, `record:=true`)."""
    own: list[str] = []
    ros: list[str] = []
    inside = False
    for item in argv[1:]:
        if item == "--ros-args":
            inside = True
        elif inside and item == "--":
            inside = False
            continue
        (ros if inside else own).append(item)
    return own, ros


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    parser = argparse.ArgumentParser(
        prog="container", description="Run nodes of a Paddy YAML launch file in one process."
    )
    parser.add_argument("launch_file", type=Path)
    parser.add_argument("arguments", nargs="*", help="name:=value launch arguments")
    parser.add_argument("--nodes", nargs="+", required=True, metavar="NAME",
                        help="the launch file's nodes to run")
    own, ros = split_arguments(argv)
    args = parser.parse_args(own)
    try:
        description = load(args.launch_file, parse_arguments(args.arguments))
        nodes = [composed(node) for node in selected(description, args.nodes)]
    except LaunchError as exc:
        parser.error(str(exc))  # one line, exit status 2
    return run_nodes(nodes, [argv[0], *ros])


if __name__ == "__main__":
    sys.exit(main())
