"""What the recorder and the player share: message classes by type name, and the `topics`
parameter (a string list, which `paddy_bridge.node.ConfigParameters` does not carry)."""

from __future__ import annotations

import importlib
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from paddy.errors import ConfigError


def message_class(type_name: str) -> type:
    """The Python class of message type `pkg/msg/Type`, as rosidl_runtime_py's `get_message`
    finds it (that package is not among the wheels installed here); ImportError naming the
    type when this machine does not have it."""
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "msg" or not all(parts):
        raise ImportError(f"{type_name!r} is not a message type name (pkg/msg/Type)")
    try:
        cls = getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError):
        raise ImportError(f"message type {type_name} is not installed here") from None
    return cls


def topic_list(node: Node, description: str) -> tuple[str, ...]:
    """The read-only string-list parameter `topics` (default empty); ConfigError when it is
    not a list of names."""
    descriptor = ParameterDescriptor(description=description, read_only=True,
                                     dynamic_typing=True)
    value: Any = node.declare_parameter("topics", [], descriptor).value
    if value is None:  # `topics:=[]`
        return ()
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list | tuple) or not all(isinstance(t, str) for t in value):
        raise ConfigError(f"topics must be a list of topic names, got {value!r}")
    return tuple(value)
