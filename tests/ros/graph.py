"""Helpers for graph tests: spin a client until something holds; describe a node to start."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from paddy_bringup.launcher import NodeAction
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node


def spin_until(node: Node, condition: Callable[[], bool], timeout_s: float = 15.0) -> bool:
    """Spin `node` until `condition()` holds or the timeout passes; returns the condition."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if condition():
                return True
            executor.spin_once(timeout_sec=0.05)
        return condition()
    finally:
        executor.remove_node(node)


def node_action(
    pkg: str, executable: str, *, name: str | None = None, params: dict | None = None,
    params_file: Path | None = None, remaps: dict | None = None,
) -> NodeAction:
    args: list[str] = ["-r", f"__node:={name or executable}"]
    if params_file is not None:
        args += ["--params-file", str(params_file)]
    for key, value in (params or {}).items():
        args += ["-p", f"{key}:={value}"]
    for src, dst in (remaps or {}).items():
        args += ["-r", f"{src}:={dst}"]
    return NodeAction(pkg, executable, name or executable, tuple(args))


def call(node: Node, client, request, timeout_s: float = 30.0):
    """Call a service and spin until the response arrives; fails the test on timeout."""
    future = client.call_async(request)
    assert spin_until(node, future.done, timeout_s), f"no response from {client.srv_name}"
    return future.result()


def send_goal(node: Node, client, goal, feedback: list | None = None, timeout_s: float = 30.0):
    """Send an action goal and spin until it is accepted; returns its ClientGoalHandle.
    Feedback messages are appended to `feedback`."""
    callback = None if feedback is None else (lambda message: feedback.append(message.feedback))
    future = client.send_goal_async(goal, feedback_callback=callback)
    assert spin_until(node, future.done, timeout_s), f"no answer to a goal of {client._action_name}"
    handle = future.result()
    assert handle.accepted, "goal rejected"
    return handle


def result_of(node: Node, handle, timeout_s: float = 30.0):
    """Spin until the goal's result arrives; returns the GetResult response (status, result)."""
    future = handle.get_result_async()
    assert spin_until(node, future.done, timeout_s), "no result for the goal"
    return future.result()


def process_gone(pid: int) -> bool:
    """Whether process `pid` has exited (no longer listed, or a zombie)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state in ("Z", "X")
