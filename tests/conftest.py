"""Fixtures shared by the core tests: running the `paddy` command line, route.csv files,
machine files (checks and builders without fixtures: `checkers.py`, `builders.py`)."""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from paddy.cli import main
from paddy.machine import DEFAULT_MACHINE_FILE, ROTARY, default_machine
from paddy.route import Route, write_csv
from paddy.sim.scenario import straight_route

ROTARY_CULTIVATOR = default_machine().implement(ROTARY)

pytest.register_assert_rewrite("checkers")  # the shared checkers' asserts explain themselves


@dataclass(frozen=True)
class CliRun:
    """What one `paddy ...` call returned and printed."""

    code: int
    out: str
    err: str

    def assert_refused(self, command: str, message: str) -> None:
        """Exit 2 with exactly one line on stderr, `paddy COMMAND: error: ...MESSAGE...`."""
        assert self.code == 2, self.err
        assert self.err.startswith(f"paddy {command}: error: "), self.err
        assert message in self.err
        assert self.err.count("\n") == 1 and self.err.endswith("\n"), self.err
        assert "Traceback" not in self.err


@pytest.fixture
def machine_file(tmp_path) -> Callable[..., Path]:
    """`machine_file({"tractor.min_turn_radius_m": 1000.0})`: the default machine file with
    the values at those dotted keys changed (None removes the key), written to tmp_path."""

    def write(changes: dict[str, object]) -> Path:
        data = yaml.safe_load(DEFAULT_MACHINE_FILE.read_text())
        for dotted, value in changes.items():
            *parents, key = dotted.split(".")
            section = data
            for parent in parents:
                section = section[parent]
            if value is None:
                del section[key]
            else:
                section[key] = value
        path = tmp_path / "machine.yaml"
        path.write_text(yaml.safe_dump(data))
        return path

    return write


@pytest.fixture
def paddy(capsys) -> Callable[..., CliRun]:
    """`paddy(*args)`: run the command line in process (arguments str()-ed)."""
    def run(*args: object) -> CliRun:
        code = main([str(a) for a in args])
        captured = capsys.readouterr()
        return CliRun(code, captured.out, captured.err)

    return run


def a_route() -> Route:
    """A 25 m straight work line, waypoints 1 m apart (`straight_route`'s Fig. 69 line)."""
    return straight_route(25.0, speed_kmh=4.0)


@dataclass(frozen=True)
class RouteFile:
    """A route.csv under tmp_path and ways to damage it the way files get damaged."""

    path: Path
    route: Route
    """The route written there."""

    @property
    def lines(self) -> list[str]:
        return self.path.read_text().splitlines(keepends=True)

    def with_lines(self, lines: list[str], name: str) -> Path:
        """A copy named `name` holding `lines`."""
        copy = self.path.with_name(name)
        copy.write_text("".join(lines))
        return copy

    def with_cell(self, index: int, column: str, value: str, name: str = "edited.csv") -> Path:
        """A copy with one cell of waypoint row `index` changed (the end line kept)."""
        header, *rows, end = self.lines
        columns = next(csv.reader([header]))
        cells = next(csv.reader([rows[index]]))
        cells[columns.index(column)] = value
        buffer = io.StringIO()
        csv.writer(buffer).writerow(cells)
        rows[index] = buffer.getvalue()
        return self.with_lines([header, *rows, end], name)


@pytest.fixture
def route_file(tmp_path) -> RouteFile:
    """`a_route()` written by `write_csv` to tmp_path/route_in.csv, local frame."""
    path = tmp_path / "route_in.csv"
    route = a_route()
    write_csv(route, path, implement=ROTARY_CULTIVATOR)
    return RouteFile(path, route)
