"""Routes: the waypoint list a planner hands the tracker (RDDF, dissertation Tables 6 and 13).

A waypoint is the position of the implement centre (the point the tracker controls) in the
local metric `map` frame (ENU, metres), with the body yaw the tractor has there, its LBO
(limit of boundary offset: the tracker moves to the next waypoint once within it), target
speed, hitch and wings commands, the reverse flag and the kind of segment it ends.

Predicted time and distance (Tables 12 and 14) assume ideal following: the distance from
waypoint i-1 to waypoint i belongs to waypoint i's segment kind and is driven at waypoint i's
speed.
"""

from __future__ import annotations

import csv
import enum
import io
import json
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from paddy.errors import RouteError
from paddy.geometry.frames import rear_axle_from_centre
from paddy.outputs import atomic_open, write_text_atomic

if TYPE_CHECKING:
    from paddy.geo import Georeference
    from paddy.machine import Implement


class SegmentKind(enum.Enum):
    """What a stretch of route is for; the value is the name used in files and messages."""

    INNER_TRACK = "inner_track"
    HEADLAND_TURN = "headland_turn"
    HEADLAND_PASS = "headland_pass"
    CORNER_TURN = "corner_turn"
    CONNECTION = "connection"
    ENTRY = "entry"
    EXIT = "exit"

    @property
    def group(self) -> str:
        """Table 12/14 column this kind is counted in."""
        return _GROUP[self]

    @property
    def code(self) -> int:
        """Stable integer code used by `paddy_msgs/RouteWaypoint.segment`."""
        return _CODE[self]

    @classmethod
    def from_code(cls, code: int) -> SegmentKind:
        try:
            return _KIND_OF_CODE[code]
        except KeyError:
            raise RouteError(f"unknown segment code {code!r}") from None


_GROUP = {
    SegmentKind.INNER_TRACK: "inner_work",
    SegmentKind.HEADLAND_TURN: "headland_turning",
    SegmentKind.HEADLAND_PASS: "outer_work",
    SegmentKind.CORNER_TURN: "outer_work",
    SegmentKind.CONNECTION: "outer_work",
    SegmentKind.ENTRY: "entry_exit",
    SegmentKind.EXIT: "entry_exit",
}
_CODE = {kind: i for i, kind in enumerate(SegmentKind)}
_KIND_OF_CODE = {i: kind for kind, i in _CODE.items()}
GROUPS = ("inner_work", "headland_turning", "outer_work", "entry_exit")
"""Groups of predicted time and distance, in Table 12's order, before `total`."""

KMH = 1.0 / 3.6
"""One km/h in m/s."""
MAX_STEP_M = 20.0
"""Longest step between consecutive waypoints of a drivable route, metres. The planners
space waypoints 0.3 m on arcs (`paddy.planning.turns.ARC_STEP_M`) and at most 10 m on
straights (`STRAIGHT_STEP_M` there, `STRAIGHT_WAYPOINT_M` in `entry_exit`); the plan
diagnostics' continuity check allows twice that (`check_route(max_gap_m=20)`). A longer
step is a lost row or a wrong coordinate, which the tracker would drive as a straight line
across whatever lies between."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Waypoint:
    """One RDDF row, in the `map` frame; `x, y` is the implement centre."""

    x: float
    """Implement centre, metres east in `map`."""
    y: float
    """Implement centre, metres north in `map`."""
    heading: float
    """Body yaw of the tractor at this waypoint, radians, ENU (0 = east, CCW positive).
    When reversing the tractor drives opposite to its heading."""
    kind: SegmentKind
    """The kind of the segment that ends at this waypoint."""
    speed_mps: float = 4.0 * KMH
    """Target speed magnitude, m/s (work 4 km/h, turns 2 km/h by default)."""
    lbo_m: float = 0.1
    """Limit of boundary offset: switch to the next waypoint once within this distance."""
    hitch: bool = False
    """Implement down (working) when True, raised when False."""
    wings: bool = False
    """Harrow wings unfolded when True, folded when False."""
    reverse: bool = False
    """The segment that ends here is driven in reverse."""

    def __post_init__(self) -> None:
        values = (self.x, self.y, self.heading, self.speed_mps, self.lbo_m)
        if not all(math.isfinite(v) for v in values):
            raise RouteError(f"waypoint has a non-finite value: {self!r}")
        if self.speed_mps < 0.0 or self.lbo_m <= 0.0:
            raise RouteError(
                f"waypoint speed {self.speed_mps} m/s must be >= 0 and LBO {self.lbo_m} m > 0"
            )


@dataclass(frozen=True)
class Route:
    """An ordered list of waypoints plus what the planner knows about it."""

    waypoints: tuple[Waypoint, ...]
    info: dict[str, Any] = field(default_factory=dict)
    """Planner facts (operation, pattern, n_h, n_i, w_o_m, ...); JSON-serialisable."""

    def __post_init__(self) -> None:
        if len(self.waypoints) < 2:
            raise RouteError(f"a route needs at least 2 waypoints, got {len(self.waypoints)}")

    def __len__(self) -> int:
        return len(self.waypoints)

    def __iter__(self) -> Iterator[Waypoint]:
        return iter(self.waypoints)

    def __getitem__(self, index: int) -> Waypoint:
        return self.waypoints[index]

    @property
    def xy(self) -> np.ndarray:
        """Implement-centre positions, (n, 2) metres in `map`."""
        return np.array([(w.x, w.y) for w in self.waypoints], dtype=float)

    @property
    def headings(self) -> np.ndarray:
        return np.array([w.heading for w in self.waypoints], dtype=float)

    def column(self, name: str) -> np.ndarray:
        """One waypoint attribute as an array (e.g. `column('hitch')`)."""
        return np.array([getattr(w, name) for w in self.waypoints])

    def of_kind(self, *kinds: SegmentKind) -> np.ndarray:
        """Per waypoint, whether its segment kind is one of `kinds` (bool array)."""
        return np.array([w.kind in kinds for w in self.waypoints], dtype=bool)

    def then(self, other: Route | Iterable[Waypoint]) -> Route:
        """This route followed by another; a duplicated joint waypoint is dropped."""
        extra = list(other.waypoints if isinstance(other, Route) else other)
        if extra and _same_place(self.waypoints[-1], extra[0]):
            extra = extra[1:]
        return Route(self.waypoints + tuple(extra), dict(self.info))

    def with_info(self, **info: Any) -> Route:
        return replace(self, info={**self.info, **info})

    def segment_lengths(self) -> np.ndarray:
        """Distance (m) from waypoint i-1 to i; element 0 is 0."""
        steps = np.diff(self.xy, axis=0)
        return np.concatenate([[0.0], np.hypot(steps[:, 0], steps[:, 1])])

    def predicted(self) -> dict[str, dict[str, float]]:
        """Predicted distance (m) and time (s) per segment kind and Table 12 group.

        Returns `{"distance_m": {...}, "time_s": {...}}`, each keyed by every `SegmentKind`
        value, every group of `GROUPS` and `total`.
        """
        lengths = self.segment_lengths()[1:]
        speeds = self.column("speed_mps")[1:].astype(float)
        if np.any((speeds <= 0.0) & (lengths > 1e-9)):
            raise RouteError("a waypoint with speed 0 ends a segment of non-zero length")
        times = np.divide(lengths, speeds, out=np.zeros_like(lengths), where=speeds > 0.0)
        kinds = [w.kind for w in self.waypoints[1:]]
        keys = [k.value for k in SegmentKind] + list(GROUPS) + ["total"]
        distance = dict.fromkeys(keys, 0.0)
        time = dict.fromkeys(keys, 0.0)
        for kind, length, duration in zip(kinds, lengths, times, strict=True):
            for key in (kind.value, kind.group, "total"):
                distance[key] += float(length)
                time[key] += float(duration)
        return {"distance_m": distance, "time_s": time}

    def with_predicted(self) -> Route:
        """This route with `info['predicted_time_s']` and `info['predicted_distance_m']`
        (`predicted`, rounded to ms and mm) worked out from its own waypoints.

        The planners fill them in for the coverage route; the entry and exit paths joined
        to it later (`Route.then`) keep that info, so their time and distance are missing
        until this is called.
        """
        predicted = self.predicted()
        return self.with_info(
            predicted_time_s={k: round(v, 3) for k, v in predicted["time_s"].items()},
            predicted_distance_m={k: round(v, 3) for k, v in predicted["distance_m"].items()},
        )

    def jumps(self, max_step_m: float | None = None) -> np.ndarray:
        """Indices i of the waypoints farther than `max_step_m` (default `MAX_STEP_M`) from
        waypoint i-1: steps no planned route takes (see `MAX_STEP_M`)."""
        limit = MAX_STEP_M if max_step_m is None else max_step_m
        return np.flatnonzero(self.segment_lengths() > limit)


def _same_place(a: Waypoint, b: Waypoint) -> bool:
    return math.hypot(a.x - b.x, a.y - b.y) < 1e-6 and a.reverse == b.reverse


# --- files -------------------------------------------------------------------------------

CSV_COLUMNS = (
    "index", "x", "y", "lat", "lon", "lbo", "speed_kmh", "hitch", "wings", "reverse", "segment",
    "tractor_x", "tractor_y", "heading",
)
"""route.csv header. x/y: implement centre; tractor_x/y: rear-axle centre; heading: rad, ENU.
x/y are in the input's projected coordinates where the field came projected (the georeference's
offset added back), otherwise in the local `map` frame."""


END_LINE = "# end rows="
"""route.csv's last line is `# end rows=N`, N the number of waypoint rows above it: a file
cut short (a copy or a run that stopped part way) has no such line or another count, and
`read_csv` refuses it. Files written before the line existed are refused too (plan again)."""
FLAG_COLUMNS = ("hitch", "wings", "reverse")
"""Columns that hold 0 or 1."""
NUMBER_COLUMNS = ("x", "y", "lbo", "speed_kmh", "heading")
"""Columns that hold a number."""
REQUIRED_COLUMNS = (*NUMBER_COLUMNS, *FLAG_COLUMNS, "segment")
"""Columns `read_csv` needs (the others are for people and GIS tools)."""


def write_csv(
    route: Route, path: Path, *, implement: Implement, georef: Georeference | None = None
) -> None:
    """Write `route.csv` (one row per waypoint, hitch 1 = down, speed in km/h), then the
    `END_LINE`; the file appears whole or not at all (`paddy.outputs.atomic_open`)."""
    xy = route.xy
    tractor = np.column_stack(rear_axle_from_centre(*xy.T, route.headings, implement.offset_m))
    out_xy, out_tractor = xy, tractor
    lat = lon = None
    if georef is not None:
        out_xy, out_tractor = georef.to_projected(xy), georef.to_projected(tractor)
        if georef.has_crs:
            lon, lat = georef.to_lonlat(xy)
    with atomic_open(path, newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_COLUMNS)
        for i, w in enumerate(route.waypoints):
            writer.writerow([
                i,
                f"{out_xy[i, 0]:.4f}", f"{out_xy[i, 1]:.4f}",
                "" if lat is None else f"{lat[i]:.9f}", "" if lon is None else f"{lon[i]:.9f}",
                f"{w.lbo_m:g}", f"{w.speed_mps / KMH:.3f}",
                int(w.hitch), int(w.wings), int(w.reverse), w.kind.value,
                f"{out_tractor[i, 0]:.4f}", f"{out_tractor[i, 1]:.4f}", f"{w.heading:.6f}",
            ])
        writer.writerow([f"{END_LINE}{len(route)}"])


def read_csv(path: Path, *, georef: Georeference | None = None) -> Route:
    """Read a `route.csv` written by `write_csv` back into a local-frame route.

    Refuses, with a `RouteError` naming the file (and the line), anything `write_csv` would
    not have written: not UTF-8 text, missing columns, no `END_LINE` or a wrong count on it,
    a row with too few or too many fields, an `index` out of sequence, a value that is not a
    number, a hitch/wings/reverse other than 0 or 1, an unknown segment kind, fewer than 2
    waypoints.
    """
    path = Path(path)
    parsed = []
    for line, row in _read_rows(path):
        where = f"{path} line {line}"
        numbers = {}
        for name in NUMBER_COLUMNS:
            try:
                numbers[name] = float(row[name])
            except ValueError:
                raise RouteError(f"{where}: {name} {row[name]!r} is not a number") from None
        for name in FLAG_COLUMNS:
            if row[name] not in ("0", "1"):
                raise RouteError(f"{where}: {name} {row[name]!r} must be 0 or 1")
        try:
            kind = SegmentKind(row["segment"])
        except ValueError:
            known = ", ".join(k.value for k in SegmentKind)
            raise RouteError(f"{where}: segment {row['segment']!r} is not one of {known}") from None
        parsed.append((where, numbers, kind, {name: row[name] == "1" for name in FLAG_COLUMNS}))
    if len(parsed) < 2:
        raise RouteError(f"{path}: a route needs at least 2 waypoint rows, got {len(parsed)}")
    xy = np.array([(numbers["x"], numbers["y"]) for _, numbers, _, _ in parsed])
    if georef is not None:
        xy = georef.to_local(xy)
    waypoints = []
    for (x, y), (where, numbers, kind, flags) in zip(xy, parsed, strict=True):
        try:
            waypoints.append(Waypoint(
                x=float(x), y=float(y), heading=numbers["heading"], kind=kind,
                speed_mps=numbers["speed_kmh"] * KMH, lbo_m=numbers["lbo"], **flags,
            ))
        except RouteError as exc:
            raise RouteError(f"{where}: {exc}") from None
    return Route(tuple(waypoints))


def _read_rows(path: Path) -> list[tuple[int, dict[str, str]]]:
    """(line number, row) of each waypoint row, the file checked whole (see `read_csv`)."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise RouteError(f"cannot read route {path}: {exc.strerror or exc}") from exc
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise RouteError(f"{path}: not a route.csv (not UTF-8 text)") from None
    if "\x00" in text:
        raise RouteError(f"{path}: not a route.csv (binary data)")
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        table = [(reader.line_num, row) for row in reader if any(cell.strip() for cell in row)]
    except csv.Error as exc:
        raise RouteError(f"{path} line {reader.line_num}: {exc}") from None
    if not table:
        raise RouteError(f"{path}: empty file, not a route.csv")
    header = [name.strip() for name in table[0][1]]
    missing = [name for name in REQUIRED_COLUMNS if name not in header]
    if missing:
        raise RouteError(f"{path}: missing columns {missing}")
    last_line, last = table[-1]
    end = last[0].strip() if len(last) == 1 else ""
    if not end.startswith(END_LINE):
        raise RouteError(
            f"{path}: no '{END_LINE}N' line at its end: the file is cut short, or older "
            "than that line (plan it again)"
        )
    rows = table[1:-1]
    count = end.removeprefix(END_LINE)
    if count != str(len(rows)):
        raise RouteError(
            f"{path} line {last_line}: says {count} rows, the file has {len(rows)}: "
            "rows were lost or added"
        )
    checked = []
    for position, (line, cells) in enumerate(rows):
        if len(cells) != len(header):
            raise RouteError(
                f"{path} line {line}: {len(cells)} fields where the header has {len(header)}"
            )
        row = {name: cell.strip() for name, cell in zip(header, cells, strict=True)}
        if "index" in row and row["index"] != str(position):
            raise RouteError(
                f"{path} line {line}: index {row['index']!r} where {position} was expected: "
                "rows are missing or out of order"
            )
        checked.append((line, row))
    return checked


def to_geojson(route: Route, georef: Georeference | None = None) -> dict[str, Any]:
    """A FeatureCollection of LineStrings, one per run of segments of equal kind and commands.

    Coordinates are lon/lat (RFC 7946) when the georeference has a CRS, else metres in
    route.csv's frame (`write_csv`): projected (the offset added back) or, without a
    georeference, local.
    """
    xy = route.xy
    if georef is not None and georef.has_crs:
        coords, crs = np.column_stack(georef.to_lonlat(xy)), "EPSG:4326"
    elif georef is not None:
        coords, crs = georef.to_projected(xy), "projected (CRS unknown)"
    else:
        coords, crs = xy, "local"
    features = []
    first = 1  # segment i runs from waypoint i-1 to waypoint i
    for last in range(1, len(route)):
        if last + 1 < len(route) and _run_key(route[last + 1]) == _run_key(route[first]):
            continue
        w = route[first]
        features.append({
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": coords[first - 1:last + 1].tolist()},
            "properties": {
                "segment": w.kind.value, "reverse": w.reverse, "hitch": int(w.hitch),
                "wings": int(w.wings), "speed_kmh": round(w.speed_mps / KMH, 3),
            },
        })
        first = last + 1
    return {"type": "FeatureCollection", "properties": {"crs": crs, **route.info},
            "features": features}


def _run_key(w: Waypoint) -> tuple[SegmentKind, bool, bool, bool]:
    return (w.kind, w.reverse, w.hitch, w.wings)


def write_geojson(route: Route, path: Path, georef: Georeference | None = None) -> None:
    """Write `to_geojson`; the file appears whole or not at all."""
    write_text_atomic(path, json.dumps(to_geojson(route, georef), indent=1))
