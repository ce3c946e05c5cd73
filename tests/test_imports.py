"""The core's import graph (ARCHITECTURE, issue 11): its layers hold and it has no cycle.

Every module under src/paddy is parsed, not imported, and every `import` in it counts:
at the top, inside a function, or under `TYPE_CHECKING`. A unit is a subpackage of
`paddy` (`paddy.planning`) or a top-level module (`paddy.route`); a cycle between units is
a cycle even when no two modules import each other.
"""

from __future__ import annotations

import ast
from collections.abc import Mapping
from pathlib import Path

import pytest

import paddy

SRC = Path(paddy.__file__).parent

FORBIDDEN = {
    "paddy.planning": {"paddy.sim", "paddy.tracking"},
    "paddy.sim": {"paddy.planning"},
}
"""Unit -> units it must not import: the planners plan without the simulator or the
tracker, and the simulator runs a route without the planners."""
NEUTRAL = ("paddy.geometry",)
"""Units that import no other `paddy` unit (plain arrays in, plain arrays out)."""
ROS = ("rclpy", "rosidl_runtime_py", "ament_index_python", "builtin_interfaces")
"""No core module imports ROS: the nodes are thin wrappers around the core."""


def module_names() -> dict[str, Path]:
    """Dotted name -> file of every module of the `paddy` package."""
    names = {}
    for path in SRC.rglob("*.py"):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        names[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return names


def imports_of(name: str, path: Path, modules: Mapping[str, Path]) -> set[str]:
    """Every module `name` (at `path`) imports, resolved: `from pkg import sub` names
    `pkg.sub` when that is a module, `pkg` otherwise."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.add(sub if sub in modules else base)
    return found


def unit(module: str) -> str | None:
    """The `paddy` unit a module belongs to; None outside `paddy` and for `paddy` itself."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "paddy" and len(parts) > 1 else None


def find_cycle(graph: Mapping[str, set[str]]) -> list[str] | None:
    """One cycle (its nodes, the first repeated at the end) of a directed graph, or None."""
    state: dict[str, str] = {}
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = "open"
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                return [*path[path.index(nxt):], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        state[node] = "done"
        path.pop()
        return None

    for start in sorted(graph):
        if start not in state and (cycle := visit(start)):
            return cycle
    return None


MODULES = module_names()
IMPORTS = {name: imports_of(name, path, MODULES) for name, path in MODULES.items()}
UNITS: dict[str, set[str]] = {}
for _module, _targets in IMPORTS.items():
    if (_unit := unit(_module)) is not None:
        UNITS.setdefault(_unit, set()).update(
            u for t in _targets if (u := unit(t)) is not None and u != _unit
        )


def _offenders(source: str, targets: set[str]) -> list[str]:
    return sorted(
        f"{module} imports {target}"
        for module, imported in IMPORTS.items()
        if unit(module) == source
        for target in imported
        if unit(target) in targets
    )


def test_the_parser_sees_the_whole_package():
    assert {"paddy.geometry", "paddy.planning", "paddy.sim", "paddy.tracking"} <= set(UNITS)
    assert "paddy.route" in IMPORTS["paddy.planning.diagnostics"]
    # `from paddy.planning import budget` is the module, not the package
    assert "paddy.planning.budget" in IMPORTS["paddy.planning.tillage"]


@pytest.mark.parametrize("source", sorted(FORBIDDEN))
def test_layers_import_only_downwards(source):
    assert _offenders(source, FORBIDDEN[source]) == []


@pytest.mark.parametrize("source", NEUTRAL)
def test_the_geometry_kernel_imports_no_other_paddy_unit(source):
    assert _offenders(source, set(UNITS) - {source}) == []


def test_the_core_imports_no_ros():
    assert sorted(
        f"{module} imports {target}"
        for module, imported in IMPORTS.items()
        for target in imported
        if target.split(".")[0] in ROS
    ) == []


def test_the_units_import_graph_has_no_cycle():
    assert find_cycle(UNITS) is None


def test_the_modules_import_graph_has_no_cycle():
    inside = {m: {t for t in ts if t in MODULES and t != m} for m, ts in IMPORTS.items()}
    assert find_cycle(inside) is None


def test_a_cycle_is_found_and_named():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set()}
    assert find_cycle(graph) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
