"""Message definitions a bag carries for each topic: the `ros2msg` text (the type's .msg
followed by each type it uses, as rosbag2 writes them into an MCAP schema) and its REP 2011
type hash (RIHS01), from `rosbags`' Jazzy store or, for types it lacks (paddy_msgs), from the
`.msg` files a ROS install keeps in `<share>/<package>/msg/`."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

from paddy.bag.reader import BagError

PRIMITIVES = frozenset((
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
))
"""Field types of the .msg language that name no message."""
_FIELD = re.compile(r"^\s*([A-Za-z][\w/]*)")


class MessageTypes:
    """Definitions and hashes of message types `pkg/msg/Type`; `share_dirs` are searched
    for `.msg` files of the types rosbags' Jazzy store does not have."""

    def __init__(self, share_dirs: Sequence[str | Path] = ()) -> None:
        from rosbags.typesys import Stores, get_typestore

        self._store = get_typestore(Stores.ROS2_JAZZY)
        self._share_dirs = tuple(Path(d) for d in share_dirs)
        self._definitions: dict[str, str] = {}

    def definition(self, type_name: str) -> str:
        """The concatenated `ros2msg` definition of `type_name` (BagError when unknown)."""
        if type_name not in self._definitions:
            self._ensure(type_name)
            self._definitions[type_name] = self._store.generate_msgdef(
                type_name, ros_version=2)[0]
        return self._definitions[type_name]

    def type_hash(self, type_name: str) -> str:
        """REP 2011 hash of `type_name`, `RIHS01_<sha256 hex>`."""
        self._ensure(type_name)
        return self._store.hash_rihs01(type_name)

    def _ensure(self, type_name: str) -> None:
        """Register `type_name` and the types it uses from their .msg files, where the store
        lacks them."""
        from rosbags.typesys import get_types_from_msg

        if type_name in self._store.fielddefs:
            return
        text = self._msg_text(type_name)
        package = type_name.split("/", 1)[0]
        for used in _used_types(text, package):
            self._ensure(used)
        self._store.register(get_types_from_msg(text, type_name))

    def _msg_text(self, type_name: str) -> str:
        parts = type_name.split("/")
        if len(parts) != 3 or parts[1] != "msg":
            raise BagError(f"message type {type_name!r} is not of the form pkg/msg/Type")
        package, _, name = parts
        for share in self._share_dirs:
            path = share / package / "msg" / f"{name}.msg"
            if path.is_file():
                return path.read_text()
        where = ", ".join(map(str, self._share_dirs)) or "no share folder"
        raise BagError(f"no definition of {type_name}: not a Jazzy type, and no "
                       f"{package}/msg/{name}.msg in {where}")


def _used_types(text: str, package: str) -> list[str]:
    """The message types the fields of a .msg text name, as `pkg/msg/Type` (a bare name is
    of `package`); constants and primitives left out."""
    used = []
    for line in text.splitlines():
        line = line.split("#", 1)[0]
        match = _FIELD.match(line)
        if not match or "=" in line:
            continue
        base = re.sub(r"<=\d+$", "", match.group(1))
        if base in PRIMITIVES:
            continue
        pkg, _, name = base.rpartition("/")
        pkg = pkg.removesuffix("/msg") or package
        used.append(f"{pkg}/msg/{name}")
    return used
