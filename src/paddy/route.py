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
import json
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from paddy.errors import RouteError

if TYPE_CHECKING:
    from paddy.geo import Georeference
    from paddy.vehicle import Implement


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


def write_csv(
    route: Route, path: Path, *, implement: Implement, georef: Georeference | None = None
) -> None:
    """Write `route.csv` (one row per waypoint, hitch 1 = down, speed in km/h)."""
    xy = route.xy
    heads = route.headings
    tractor = xy + implement.offset_m * np.column_stack([np.cos(heads), np.sin(heads)])
    out_xy, out_tractor = xy, tractor
    lat = lon = None
    if georef is not None:
        out_xy, out_tractor = georef.to_projected(xy), georef.to_projected(tractor)
        if georef.has_crs:
            lon, lat = georef.to_lonlat(xy)
    with Path(path).open("w", newline="") as fh:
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


def read_csv(path: Path, *, georef: Georeference | None = None) -> Route:
    """Read a `route.csv` written by `write_csv` back into a local-frame route."""
    rows = _read_rows(Path(path))
    xy = np.array([(float(r["x"]), float(r["y"])) for r in rows])
    if georef is not None:
        xy = georef.to_local(xy)
    waypoints = []
    for (x, y), row in zip(xy, rows, strict=True):
        try:
            waypoints.append(Waypoint(
                x=float(x), y=float(y), heading=float(row["heading"]),
                kind=SegmentKind(row["segment"]), speed_mps=float(row["speed_kmh"]) * KMH,
                lbo_m=float(row["lbo"]), hitch=row["hitch"] == "1", wings=row["wings"] == "1",
                reverse=row["reverse"] == "1",
            ))
        except (KeyError, ValueError) as exc:
            raise RouteError(f"{path}: row {row.get('index', '?')} is malformed: {exc}") from exc
    return Route(tuple(waypoints))


def _read_rows(path: Path) -> Sequence[dict[str, str]]:
    try:
        with path.open(newline="") as fh:
            reader = csv.DictReader(fh)
            missing = {"x", "y", "heading", "segment", "speed_kmh", "lbo", "hitch"} - set(
                reader.fieldnames or ()
            )
            if missing:
                raise RouteError(f"{path}: missing columns {sorted(missing)}")
            return list(reader)
    except OSError as exc:
        raise RouteError(f"cannot read route {path}: {exc}") from exc


def to_geojson(route: Route, georef: Georeference | None = None) -> dict[str, Any]:
    """A FeatureCollection of LineStrings, one per run of segments of equal kind and commands.

    Coordinates are lon/lat (RFC 7946) when a georeference is known, else local metres.
    """
    xy = route.xy
    georef = georef if georef is not None and georef.has_crs else None
    coords = np.column_stack(georef.to_lonlat(xy)) if georef is not None else xy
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
    crs = "local" if georef is None else "EPSG:4326"
    return {"type": "FeatureCollection", "properties": {"crs": crs, **route.info},
            "features": features}


def _run_key(w: Waypoint) -> tuple[SegmentKind, bool, bool, bool]:
    return (w.kind, w.reverse, w.hitch, w.wings)


def write_geojson(route: Route, path: Path, georef: Georeference | None = None) -> None:
    Path(path).write_text(json.dumps(to_geojson(route, georef), indent=1))
