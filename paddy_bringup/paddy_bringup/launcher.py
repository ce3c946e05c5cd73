"""Run a ROS 2 YAML launch file where `ros2 launch` is not installed.

Reads the subset of the launch_yaml frontend that Paddy's launch files use, so one file
describes the graph for both this launcher and `ros2 launch` on a full Jazzy install:

    launch:
    - arg: {name: rate_factor, default: "10.0"}
    - node:
        pkg: paddy_sim
        exec: simulator
        name: simulator
        namespace: ""
        param:
        - {from: "$(find-pkg-share paddy_sim)/config/simulator.yaml"}
        - {name: rate_factor, value: "$(var rate_factor)"}
        remap:
        - {from: cmd, to: cmd_safe}

Substitutions: `$(var NAME)`, `$(find-pkg-share PKG)`, `$(env NAME [DEFAULT])`; a node's
`if:` / `unless:` condition (true/false or 1/0 once substituted, as `ros2 launch` reads it).
Anything else is refused with a message, rather than silently run differently from
`ros2 launch`.
Each node runs as the executable `ros2 run` would find (`<prefix>/lib/<pkg>/<exec>`).
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from ament_index_python.packages import (
    PackageNotFoundError,
    get_package_prefix,
    get_package_share_directory,
)

_SUBST = re.compile(r"\$\((\S+)(?:\s+([^)]*))?\)")


class LaunchError(Exception):
    """The launch file uses something this launcher does not support, or is malformed."""


@dataclass(frozen=True)
class NodeAction:
    """One `node` entry, resolved: what to execute and with which ROS arguments."""

    pkg: str
    executable: str
    name: str
    ros_args: tuple[str, ...]
    extra_args: tuple[str, ...] = ()

    def command(self) -> list[str]:
        try:
            prefix = get_package_prefix(self.pkg)
        except PackageNotFoundError as exc:
            raise LaunchError(f"package {self.pkg!r} is not installed (run colcon build)") from exc
        exe = Path(prefix) / "lib" / self.pkg / self.executable
        if not exe.is_file():
            raise LaunchError(f"no executable {exe} for {self.pkg}/{self.executable}")
        return [str(exe), *self.extra_args, "--ros-args", *self.ros_args]


@dataclass
class LaunchDescription:
    nodes: list[NodeAction] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    """The names of the nodes their `if:` / `unless:` condition leaves out."""


def _substitute(text: object, variables: Mapping[str, str]) -> str:
    def one(match: re.Match[str]) -> str:
        kind, arg = match.group(1), (match.group(2) or "").strip()
        if kind == "var":
            if arg not in variables:
                raise LaunchError(f"launch argument {arg!r} is not declared")
            return variables[arg]
        if kind == "find-pkg-share":
            try:
                return get_package_share_directory(arg)
            except PackageNotFoundError as exc:
                raise LaunchError(f"package {arg!r} is not installed") from exc
        if kind == "env":
            name, _, default = arg.partition(" ")
            return os.environ.get(name, default)
        raise LaunchError(f"substitution $({kind} ...) is not supported by this launcher")

    return _SUBST.sub(one, str(text))


def load(path: Path, arguments: Mapping[str, str] | None = None) -> LaunchDescription:
    """Parse a YAML launch file with `arguments` (NAME -> value) overriding arg defaults."""
    try:
        document = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise LaunchError(f"cannot read launch file {path}: {exc}") from exc
    if not isinstance(document, dict) or not isinstance(document.get("launch"), list):
        raise LaunchError(f"{path}: expected a top-level 'launch:' list")
    given = dict(arguments or {})
    variables: dict[str, str] = {}
    description = LaunchDescription()
    for entry in document["launch"]:
        (kind, body), = entry.items()
        if kind == "arg":
            name = body["name"]
            if name in given:
                variables[name] = given.pop(name)
            elif "default" in body:
                variables[name] = _substitute(body["default"], variables)
            else:
                raise LaunchError(f"launch argument {name!r} has no default and was not given")
        elif kind == "node":
            node = _node(body, variables)
            if _condition(body, variables):
                description.nodes.append(node)
            else:
                description.skipped.append(node.name)
        else:
            raise LaunchError(f"{path}: action {kind!r} is not supported by this launcher")
    if given:
        raise LaunchError(f"unknown launch arguments: {sorted(given)}")
    return description


def _condition(body: Mapping, variables: Mapping[str, str]) -> bool:
    """Whether a node's `if:` / `unless:` lets it start (both absent: it starts)."""
    start = True
    for key, wanted in (("if", True), ("unless", False)):
        if key in body:
            value = _substitute(body[key], variables).strip().lower()
            if value not in ("true", "false", "1", "0"):
                raise LaunchError(f"node {body.get('name', body.get('exec'))!r}: {key}: "
                                  f"{value!r} is not true, false, 1 or 0")
            start &= (value in ("true", "1")) == wanted
    return start


def _node(body: Mapping, variables: Mapping[str, str]) -> NodeAction:
    def sub(value: object) -> str:
        return _substitute(value, variables)

    ros_args: list[str] = []
    name = sub(body.get("name", body["exec"]))
    ros_args += ["-r", f"__node:={name}"]
    if body.get("namespace"):
        ros_args += ["-r", f"__ns:={sub(body['namespace'])}"]
    for param in body.get("param", []):
        if "from" in param:
            ros_args += ["--params-file", sub(param["from"])]
        else:
            ros_args += ["-p", f"{param['name']}:={sub(param['value'])}"]
    for remap in body.get("remap", []):
        ros_args += ["-r", f"{sub(remap['from'])}:={sub(remap['to'])}"]
    extra = tuple(sub(body.get("args", "")).split())  # substituted, then split
    return NodeAction(body["pkg"], body["exec"], name, tuple(ros_args), extra)


class Graph:
    """The processes of a launched description; stops them all on `stop()` or exit."""

    def __init__(
        self, description: LaunchDescription, *, env: Mapping[str, str] | None = None,
        log_dir: Path | None = None,
    ):
        """Start every node; with `log_dir`, each node's output goes to `<log_dir>/<name>.log`."""
        self.processes: dict[str, subprocess.Popen[bytes]] = {}
        self.logs: dict[str, Path] = {}
        environment = {**os.environ, **(env or {})}
        try:
            for node in description.nodes:
                output = None
                if log_dir is not None:
                    self.logs[node.name] = Path(log_dir) / f"{node.name}.log"
                    output = self.logs[node.name].open("wb")
                self.processes[node.name] = subprocess.Popen(
                    node.command(), env=environment, stdout=output, stderr=subprocess.STDOUT
                    if output else None,
                )
                if output is not None:
                    output.close()
        except BaseException:
            self.stop()
            raise

    def __enter__(self) -> Graph:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def failed(self) -> dict[str, int]:
        """Nodes that have exited, with their exit codes."""
        return {n: p.returncode for n, p in self.processes.items() if p.poll() is not None}

    def stop(self, timeout_s: float = 10.0) -> dict[str, int]:
        """SIGINT every node (as Ctrl-C would), wait, kill stragglers; name -> exit code."""
        for process in self.processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + timeout_s
        codes = {}
        for name, process in self.processes.items():
            try:
                codes[name] = process.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.kill()
                codes[name] = process.wait()
        return codes


def resolve(package: str, launch_file: str) -> Path:
    """`ros2 launch PKG FILE` lookup: FILE in the package's share/launch folder."""
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError as exc:
        raise LaunchError(f"package {package!r} is not installed") from exc
    path = share / "launch" / launch_file
    if not path.is_file():
        raise LaunchError(f"no launch file {launch_file!r} in {share / 'launch'}")
    return path


def parse_arguments(items: Sequence[str]) -> dict[str, str]:
    """`name:=value` pairs, as `ros2 launch` takes them."""
    out = {}
    for item in items:
        name, sep, value = item.partition(":=")
        if not sep:
            raise LaunchError(f"launch argument {item!r} is not of the form name:=value")
        out[name] = value
    return out


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="launch", description="Run a Paddy YAML launch file (like `ros2 launch PKG FILE`)."
    )
    parser.add_argument("package")
    parser.add_argument("launch_file")
    parser.add_argument("arguments", nargs="*", help="name:=value launch arguments")
    args = parser.parse_args(argv)
    try:
        description = load(resolve(args.package, args.launch_file), parse_arguments(args.arguments))
        graph = Graph(description)
    except LaunchError as exc:
        print(f"launch: error: {exc}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        while not graph.failed():
            time.sleep(0.2)
        print(f"launch: nodes exited: {graph.failed()}; stopping the rest", file=sys.stderr)
    except KeyboardInterrupt:
        pass
    codes = graph.stop()
    return 0 if all(code == 0 for code in codes.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
