"""Plumbing every Paddy node shares: parameters from core configs and the standard main().

A core config is a frozen dataclass whose `__post_init__` judges its values
(`paddy.errors.ConfigError`). `ConfigParameters` declares one ROS parameter per field
(nested dataclasses flattened as `implement.width_m`), with the field's docstring as the
parameter description, builds the config from them, and refuses (never corrects) a value the
config would refuse, at start-up and on `ros2 param set`. A field's `metadata` may add to its
descriptor: `range` (from, to) and `read_only` (`ros2 param describe` shows them; rclpy itself
then refuses what they exclude). `NodeMachine` gives every node the one machine description,
from its `machine_file`.
"""

from __future__ import annotations

import ast
import copy
import dataclasses
import enum
import faulthandler
import inspect
import itertools
import math
import os
import pathlib
import signal
import sys
import threading
import types
import typing
from collections.abc import Callable, Sequence
from functools import cache
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from paddy_bridge.convert import machine_status
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from std_msgs.msg import Header, String

from paddy.errors import ConfigError, PaddyError
from paddy.machine import DEFAULT_MACHINE_FILE, Implement, Machine, load_machine

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""QoS of what is published once and kept for late subscribers (a route, a field, a machine
description, a solution status): reliable, transient local, the last one kept."""
RECORDED = QoSProfile(depth=1000)
"""QoS of what a recorder takes from the lockstep loop (ground truth, joint states, tracking
status; reliable, the last 1000 kept on both sides): a recorder may fall 50 s of simulated
time behind (at 20 Hz) without losing a message, and never holds the loop up."""


@cache
def field_docs(cls: type) -> dict[str, str]:
    """Attribute docstrings (the string literal under each field) of a dataclass."""
    try:
        tree = ast.parse(inspect.getsource(cls))
    except (OSError, TypeError):
        return {}
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    docs = {}
    for node, following in itertools.pairwise(body):
        if (
            isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
            and isinstance(following, ast.Expr) and isinstance(following.value, ast.Constant)
            and isinstance(following.value.value, str)
        ):
            docs[node.target.id] = " ".join(following.value.value.split())
    return docs


def _leaf_type(hint: Any) -> tuple[type, bool]:
    """(scalar type, optional) of a field's type hint."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return args[0], True
    return hint, False


def _settable(leaf: Any) -> bool:
    """A type a ROS parameter can carry (others, e.g. tuples of intervals, keep defaults)."""
    is_enum = isinstance(leaf, type) and issubclass(leaf, enum.Enum)
    return is_enum or leaf in (float, int, bool, str)


ParameterSpec = dict[str, tuple[Any, str, type, bool]]
"""Parameter name -> (ROS value, description, scalar type, optional)."""


def parameter_spec(cls: type, config: Any, prefix: str = "") -> ParameterSpec:
    """name -> (ROS value, description, scalar type, optional), nested dataclasses flattened."""
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    out: dict[str, tuple[Any, str, type, bool]] = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        value = getattr(config, f.name)
        leaf, optional = _leaf_type(hints[f.name])
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(leaf):
            out.update(parameter_spec(leaf, value, f"{name}."))
        elif _settable(leaf):
                out[name] = (_to_ros(value, leaf), docs.get(f.name, ""), leaf, optional)
    return out


def field_metadata(cls: type, prefix: str = "") -> dict[str, Any]:
    """Flattened parameter name -> the field's `metadata` (only fields that have some)."""
    hints = typing.get_type_hints(cls)
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        leaf, _ = _leaf_type(hints[f.name])
        if dataclasses.is_dataclass(leaf):
            out.update(field_metadata(leaf, f"{prefix}{f.name}."))
        elif f.metadata:
            out[f"{prefix}{f.name}"] = f.metadata
    return out


def descriptor_of(doc: str, leaf: type, optional: bool, metadata: Any) -> ParameterDescriptor:
    """The parameter's descriptor: the docstring, and a range and read-only flag from the
    field's metadata."""
    # Dynamic typing: a YAML `1` for a float must not kill the node at start-up; the
    # config build converts, and refuses what does not fit, with a message.
    descriptor = ParameterDescriptor(
        description=doc + (" (NaN/empty = automatic)" if optional else ""),
        dynamic_typing=True, read_only=bool(metadata.get("read_only", False)),
    )
    if "range" in metadata:
        low, high = metadata["range"]
        if leaf is int:
            descriptor.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
        else:
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)
            ]
    return descriptor


def _to_ros(value: Any, leaf: type) -> Any:
    if isinstance(value, enum.Enum):
        return str(value.value)
    if value is None:
        return math.nan if leaf is float else ("" if leaf is str else -1)
    if leaf is float:
        return float(value)
    return value


def _from_ros(value: Any, leaf: type, optional: bool) -> Any:
    """The config value of a ROS parameter value; TypeError/ValueError when it does not fit."""
    if optional and (
        (leaf is float and isinstance(value, float) and math.isnan(value))
        or (leaf is str and value == "") or (leaf is int and value == -1)
    ):
        return None
    if isinstance(leaf, type) and issubclass(leaf, enum.Enum):
        return leaf(value)
    if leaf is bool or leaf is str:
        if not isinstance(value, leaf):
            raise TypeError(f"expected {leaf.__name__}, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(f"expected a number, got {value!r}")
    if leaf is int and not float(value).is_integer():
        raise TypeError(f"expected an integer, got {value!r}")
    return leaf(value)


def _build(cls: type, values: dict[str, Any], default: Any, prefix: str = "") -> Any:
    """A new `cls` from the flattened `values`; fields ROS cannot carry keep `default`'s."""
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        leaf, optional = _leaf_type(hints[f.name])
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(leaf):
            kwargs[f.name] = _build(leaf, values, getattr(default, f.name), f"{name}.")
        elif name in values:
            kwargs[f.name] = _from_ros(values[name], leaf, optional)
        else:
            kwargs[f.name] = getattr(default, f.name)
    return cls(**kwargs)


class ConfigParameters:
    """ROS parameters mirroring one core config dataclass, under `prefix` (e.g. 'tracker.').

    A value the config refuses is refused, never corrected: outside its descriptor's range
    (rclpy refuses it), of the wrong type, or making an impossible combination (the
    dataclass's `__post_init__` raises). At start-up a refused override leaves its parameter
    at the declared default, so `ros2 param get` shows the value in use (the overrides are
    taken together when they fit together, else one by one in declaration order); at run
    time the parameter keeps its previous value. Either way the reason goes to the error
    log and to `/diagnostics` (WARN, one status per config, `StatusPublisher`), and
    the node keeps serving.
    """

    def __init__(self, node: Node, cls: type, *, prefix: str = "", default: Any = None) -> None:
        self._node, self._cls, self._prefix = node, cls, prefix
        self._default = default if default is not None else cls()
        self._spec = parameter_spec(cls, self._default)
        self._refused: dict[str, str] = {}
        """Parameter name (without prefix) -> why its last refused value was refused."""
        self._diagnostics = StatusPublisher(node, self._status)
        metadata = field_metadata(cls)
        self._ranges = {name: meta["range"] for name, meta in metadata.items() if "range" in meta}
        overrides = {}
        read_only: dict[str, ParameterDescriptor] = {}
        for name, (value, doc, leaf, optional) in self._spec.items():
            descriptor = descriptor_of(doc, leaf, optional, metadata.get(name, {}))
            if descriptor.read_only:  # writable until a refused override is set back
                read_only[name] = descriptor
                descriptor = copy.copy(descriptor)
                descriptor.read_only = False
            try:
                declared = node.declare_parameter(prefix + name, value, descriptor).value
            except InvalidParameterValueException as exc:  # outside the descriptor's range
                reason = str(exc.args[0]).split("Reason: ", 1)[-1]
                self._refuse([name], f"refused {prefix + name}: {reason}; keeps its default "
                                     f"{value!r}")
                node.declare_parameter(prefix + name, value, descriptor, ignore_override=True)
                continue
            if not _same(declared, value):
                overrides[name] = declared
        self.config = self._start_up(overrides)
        for name, descriptor in read_only.items():
            node.set_descriptor(prefix + name, descriptor)
        self._listeners: list[Callable[[Any], None]] = []
        node.add_pre_set_parameters_callback(self._out_of_range)
        node.add_on_set_parameters_callback(self._check)

    def on_change(self, listener: Callable[[Any], None]) -> None:
        """Call `listener(config)` after an accepted parameter change."""
        self._listeners.append(listener)

    def _values(self, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
        values = {
            name: self._node.get_parameter(self._prefix + name).value for name in self._spec
        }
        values.update(overrides or {})
        return values

    def _judged(self, changes: dict[str, Any]) -> Any:
        """The config with `changes` (parameter name -> ROS value) on the defaults or, at run
        time, the values in use; ConfigError, TypeError or ValueError with the reason when
        a change lies outside its range or the config refuses it."""
        for name, value in changes.items():
            low, high = self._ranges.get(name, (-math.inf, math.inf))
            number = isinstance(value, int | float) and not isinstance(value, bool)
            if number and not low <= value <= high:
                raise ConfigError(f"{self._prefix + name} {value!r} lies outside its range "
                                  f"[{low}, {high}]")
        return _build(self._cls, self._values(changes), self._default)

    def _start_up(self, overrides: dict[str, Any]) -> Any:
        """The config of the start-up `overrides` that fit (all of them together, else one by
        one); each that does not is refused and its parameter set back to its default."""
        try:
            return self._judged(overrides)
        except (PaddyError, ValueError, TypeError):
            pass
        for name in overrides:  # back to the defaults, then each override in turn
            self._node.set_parameters([Parameter(self._prefix + name, value=self._spec[name][0])])
        for name, value in overrides.items():
            try:
                self._judged({name: value})
            except (PaddyError, ValueError, TypeError) as exc:
                self._refuse([name], f"refused {self._prefix + name} = {value!r}: {exc}; keeps "
                                     f"its default {self._spec[name][0]!r}")
                continue
            self._node.set_parameters([Parameter(self._prefix + name, value=value)])
        return self._judged({})

    def _mine(self, params: list[Parameter]) -> dict[str, Any]:
        n = len(self._prefix)
        return {
            p.name[n:]: p.value
            for p in params
            if p.name.startswith(self._prefix) and p.name[n:] in self._spec
        }

    def _out_of_range(self, params: list[Parameter]) -> list[Parameter]:
        """Before rclpy applies the descriptors: report a value rclpy will refuse as outside
        its range (one of the range's type; `_check` refuses the others); the list goes on
        unchanged."""
        for name, value in self._mine(params).items():
            if name not in self._ranges:
                continue
            low, high = self._ranges[name]
            if type(value) is self._spec[name][2] and not low <= value <= high:
                self._refuse([name], f"refused {self._prefix + name} = {value!r}: outside its "
                                     f"range [{low}, {high}]; keeps {self._current(name)!r}")
        return params

    def _current(self, name: str) -> Any:
        return self._node.get_parameter(self._prefix + name).value

    def _check(self, params: list[Parameter]) -> SetParametersResult:
        mine = self._mine(params)
        if not mine:
            return SetParametersResult(successful=True)
        try:
            config = self._judged(mine)
        except (PaddyError, ValueError, TypeError) as exc:
            kept = ", ".join(f"{n} {self._current(n)!r}" for n in sorted(mine))
            reason = f"rejected {sorted(mine)}: {exc}; keeps {kept}"
            self._refuse(list(mine), reason)
            return SetParametersResult(successful=False, reason=reason)
        self.config = config
        if any(self._refused.pop(name, None) for name in mine):
            self._diagnostics.publish()
        for listener in self._listeners:
            listener(config)
        return SetParametersResult(successful=True)

    def _refuse(self, names: list[str], reason: str) -> None:
        """Log `reason` as an error and report it on `/diagnostics` for `names`."""
        self._node.get_logger().error(reason)
        self._refused.update(dict.fromkeys(names, reason))
        self._diagnostics.publish()

    def _status(self) -> DiagnosticStatus:
        """One status: OK with every value accepted, WARN naming each refused parameter."""
        return DiagnosticStatus(
            name=f"{self._node.get_name()}: {self._cls.__name__} parameters",
            level=DiagnosticStatus.WARN if self._refused else DiagnosticStatus.OK,
            message=f"{len(self._refused)} refused" if self._refused else "all accepted",
            values=[KeyValue(key=self._prefix + name, value=reason)
                    for name, reason in self._refused.items()],
        )


DIAGNOSTICS_PERIOD_S = 1.0
"""Period (wall clock) of each `StatusPublisher`'s status on `/diagnostics`."""


class StatusPublisher:
    """One `/diagnostics` status of a node, `status()`, published at once, then every
    `DIAGNOSTICS_PERIOD_S` of wall time and on each `publish()` (a change)."""

    def __init__(self, node: Node, status: Callable[[], DiagnosticStatus]) -> None:
        self._node, self._status = node, status
        self._publisher = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        node.create_timer(DIAGNOSTICS_PERIOD_S, self.publish,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.publish()

    def publish(self) -> None:
        header = Header(stamp=self._node.get_clock().now().to_msg())
        self._publisher.publish(DiagnosticArray(header=header, status=[self._status()]))


def _same(a: Any, b: Any) -> bool:
    """Whether two ROS parameter values are equal (NaN, the automatic value, equals NaN)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


class NodeMachine:
    """The machine a node is given: the read-only parameter `machine_file` (a machine YAML
    file, `paddy.machine`; empty: the core's default) loaded once at start-up, and reported
    on `/diagnostics` (`paddy_bridge.convert.machine_status`). A file that cannot be used
    ends the node with its one-line reason (exit status 1)."""

    PARAMETER = "machine_file"

    def __init__(self, node: Node) -> None:
        self._node = node
        descriptor = ParameterDescriptor(
            description="machine description (YAML) of the tractor and its implements; empty: "
                        f"the core's default ({DEFAULT_MACHINE_FILE})",
            read_only=True, dynamic_typing=True,
        )
        path = node.declare_parameter(self.PARAMETER, "", descriptor).value
        if not isinstance(path, str):
            self._fail(ConfigError(f"{self.PARAMETER} must be a file name, got {path!r}"))
        try:
            self.machine: Machine = load_machine(path or None)
        except ConfigError as exc:
            self._fail(exc)
        self.source = path or str(DEFAULT_MACHINE_FILE)
        node.get_logger().info(
            f"machine {self.machine.name} ({self.machine.short_digest}) from {self.source}"
        )
        status = machine_status(self.machine, node=node.get_name(), source=self.source)
        StatusPublisher(node, lambda: status)

    def publish_description(self) -> None:
        """Publish the machine file's text on `/machine_description` (std_msgs/String,
        latched), as robot_state_publisher does `/robot_description`: a bag then carries the
        machine its run was driven with, for `paddy report`."""
        source = DEFAULT_MACHINE_FILE if self.source == str(DEFAULT_MACHINE_FILE) else \
            pathlib.Path(self.source)
        publisher = self._node.create_publisher(String, "/machine_description", LATCHED)
        publisher.publish(String(data=source.read_text()))

    def implement(self, name: str) -> Implement:
        """The machine's implement `name`; the node ends with the reason if it has none."""
        try:
            return self.machine.implement(name)
        except ConfigError as exc:
            self._fail(exc)

    def _fail(self, exc: ConfigError) -> typing.NoReturn:
        self._node.get_logger().fatal(str(exc))
        raise SystemExit(1) from None


SPIN_CHECK_S = 0.2
"""At most this long between two checks whether a signal (SIGINT, SIGTERM) or a shutdown of
the context asked the nodes to stop: each turn of `run_nodes`' spin ends on its timeout or,
while callbacks keep coming (the events executor's timeout then never ends it, as in a
composed lockstep loop), on a wall-clock timer of its own."""
SHUTDOWN_WAIT_S = 0.5
"""How long `run` waits for the callbacks of a multi-threaded executor to end at shutdown."""
SHUTDOWN_EXIT_S = 0.9
"""With a multi-threaded executor, the process ends this long after shutdown began even if a
callback thread still blocks (the interpreter would otherwise wait for it at exit): a node
asked to stop never keeps running."""
SHUTDOWN_LIMIT_S = 5.0
"""Any process ends this long after shutdown began, whatever blocks its clean-up (a device
call, the middleware's teardown); it then prints every thread's stack to stderr, to say what
blocked. Within the 10 s a launcher gives a node between SIGINT and SIGKILL."""


def executor_for(context: Context | None = None) -> Executor:
    """The executor a node spins by default: rclpy's events executor, single-threaded like
    `SingleThreadedExecutor` but dispatching each callback from a queue of events instead of
    rebuilding a wait set per callback (the lockstep graph's per-message cost); that one
    where the installed rclpy lacks it."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        return SingleThreadedExecutor(context=context)
    return EventsExecutor(context=context)


def spin_for(spinner: Executor, timeout_s: float) -> None:
    """Run `spinner`'s callbacks for `timeout_s` (or until its context shuts down) in the
    executor's own loop: not one return to Python per callback, as `spin_once` makes (a
    lockstep period has a dozen). A fresh future each call: the executor keeps a callback
    on the one it waits for."""
    spinner.spin_until_future_complete(Future(), timeout_sec=timeout_s)


def run(
    node_class: Callable[[], Node], args: list[str] | None = None, *,
    executor: Callable[[Node], Executor] | None = None,
) -> int:
    """The standard rclpy main() of one node (`run_nodes`); `executor(node)` gives the
    executor to spin (default: `executor_for`)."""
    spinner = None if executor is None else (lambda nodes: executor(nodes[0]))
    return run_nodes([node_class], args, executor=spinner)


def run_nodes(
    node_classes: Sequence[Callable[[], Node]], args: list[str] | None = None, *,
    executor: Callable[[Sequence[Node]], Executor] | None = None,
) -> int:
    """rclpy's main() for the nodes of one process, all spun by one executor: until
    SIGINT/SIGTERM or shutdown, then clean up; exit 0. `executor(nodes)` gives the executor
    (default: `executor_for`); the callbacks of one given here still running get
    `SHUTDOWN_WAIT_S` to end after the nodes are destroyed.

    A signal only asks the loop to stop (`StopRequest`): rclpy's own handlers would raise
    KeyboardInterrupt wherever the main thread is, inside a callback too, before the context
    is shut down, and a node would end with the exception instead of cleanly."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopRequest()
    nodes: list[Node] = []
    spinner: Executor | None = None
    try:
        for node_class in node_classes:
            nodes.append(node_class())
        context = nodes[0].context
        turn = Future()

        def end_turn() -> None:
            turn.set_result(None)

        nodes[0].create_timer(SPIN_CHECK_S, end_turn,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        spinner = executor_for(context) if executor is None else executor(nodes)
        for node in nodes:
            spinner.add_node(node)
        while rclpy.ok(context=context) and not stop.requested:
            turn = Future()  # a fresh one each turn: the executor keeps a callback on it
            spinner.spin_until_future_complete(turn, timeout_sec=SPIN_CHECK_S)
    except ExternalShutdownException:
        pass
    finally:
        if executor is not None:
            _exit_after(SHUTDOWN_EXIT_S)
        _exit_after(SHUTDOWN_LIMIT_S, report=True)
        for node in reversed(nodes):
            node.get_logger().info("shutting down")
            node.destroy_node()
        if spinner is not None:
            spinner.shutdown(timeout_sec=SHUTDOWN_WAIT_S)
        rclpy.try_shutdown()
    return 0


class NodeMain:
    """A node's console-script entry point (`main = NodeMain(TrackerNode)`): calling it runs
    the node in a process of its own (`run`). `node_class` (constructed with rclpy's `Node`
    keyword arguments, e.g. cli_args) lets `paddy_bringup.container` run the node with others
    in one process, which it does only for a node spun by the default executor (`executor`
    None)."""

    def __init__(
        self, node_class: Callable[..., Node], *,
        executor: Callable[[Node], Executor] | None = None,
    ) -> None:
        self.node_class, self.executor = node_class, executor

    def __call__(self, args: list[str] | None = None) -> int:
        return run(self.node_class, args, executor=self.executor)


class StopRequest:
    """SIGINT and SIGTERM noted, not raised: `requested` turns true and `run_nodes` stops
    spinning within `SPIN_CHECK_S`."""

    def __init__(self) -> None:
        self.requested = False
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _on_signal(self, signum: int, frame: object) -> None:
        self.requested = True


def _exit_after(seconds: float, *, report: bool = False) -> None:
    """End the process with status 0 in `seconds` unless it has ended by then; `report`: say
    so on stderr, with the stack of every thread."""

    def leave() -> None:
        if report:
            sys.stderr.write(f"shutdown took over {seconds:g} s; ending the process. Threads:\n")
            sys.stderr.flush()
            faulthandler.dump_traceback(file=sys.stderr, all_threads=True)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0)

    timer = threading.Timer(seconds, leave)
    timer.daemon = True
    timer.start()
