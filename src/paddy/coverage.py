"""Coverage evaluator and traffic-intensity raster (dissertation sec. 4.2.3, Fig. 37 (b)).

The field is gridded in 5 x 5 cm cells (local `map` frame, ENU metres). The dissertation
joins the two implement end points by a Bresenham line at every step and counts, per cell,
how many passes of the implement went over it. Lines drawn one step apart leave pin-holes
wherever the step, or the line's obliqueness, exceeds a cell, so here every step fills the
quadrilateral swept between consecutive end-point lines instead: the gap-free limit of the
same method. A cell is swept when its centre lies inside (half-open, so quadrilaterals that
share an edge never both take a cell on it).

Intensity counts distinct passes. A pass is a maximal run of steps with the implement down
and one travel direction (forward or reverse); reversing over the ground just covered is a
second pass, as it is on the field (the direction changes once the implement has come
back a cell, `travel_directions`, so jitter at a standstill is no reversal). Each pass is
cut into chunks of about `chunk_m` of travel; within a chunk the swept cells are OR-ed (a
cell swept by many small steps counts once) and chunks are added. Consecutive chunks share
only their boundary line, which the half-open rule gives to one of them, so a straight or
turning pass counts 1 everywhere.
The swept area of a chunk is rasterised by scan conversion with signed edge crossings
(winding number), all in numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from paddy.errors import ConfigError

if TYPE_CHECKING:
    from paddy.field import Field
    from paddy.machine import Implement
    from paddy.route import Route

MAX_INTENSITY = np.iinfo(np.uint8).max
"""Intensity saturates here (uint8 raster: 10 ha at 5 cm is 40 M cells)."""
HISTOGRAM_BAND = 1 << 20
"""Cells per band when counting the intensity histogram."""
BEYOND_COMPACT = 1 << 22
"""Merge the beyond-the-grid cell keys once this many have been collected."""


@dataclass(frozen=True)
class CoverageReport:
    """What a raster says about the work (areas in m2, percentages of the field's cells).

    Percentages and the m2 figures come from cell counts (cell centre inside the levee);
    `field_area_m2` is the polygon's exact area, which the cell count matches to a cell row.
    """

    field_area_m2: float
    covered_m2: float
    """Field cells with intensity >= 1."""
    covered_pct: float
    skipped_m2: float
    """Field cells never swept (intensity 0)."""
    skipped_pct: float
    overlapped_m2: float
    """Field cells swept by two passes or more (intensity >= 2)."""
    outside_m2: float
    """Cells swept outside the levee (should be 0 for a valid plan)."""
    max_intensity: int
    """Largest number of passes over one field cell."""
    histogram: dict[int, float]
    """Intensity -> field area (m2) with that intensity, from 0 to `max_intensity`."""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (histogram keys as strings)."""
        return {
            "field_area_m2": round(self.field_area_m2, 3),
            "covered_m2": round(self.covered_m2, 3),
            "covered_pct": round(self.covered_pct, 3),
            "skipped_m2": round(self.skipped_m2, 3),
            "skipped_pct": round(self.skipped_pct, 3),
            "overlapped_m2": round(self.overlapped_m2, 3),
            "outside_m2": round(self.outside_m2, 3),
            "max_intensity": self.max_intensity,
            "histogram": {str(k): round(v, 3) for k, v in self.histogram.items()},
        }


class CoverageRaster:
    """Traffic-intensity raster over a field (sec. 4.2.3): passes of the implement per cell.

    The grid covers the field's bounding box grown by `margin_m`; swept cells beyond it are
    kept in a sparse set so `outside_m2` stays exact. Row r, column c is the cell centred at
    (x0 + (c + 0.5) cell_m, y0 + (r + 0.5) cell_m) in `map`.
    """

    def __init__(
        self, field: Field, *, cell_m: float = 0.05, margin_m: float = 3.0, chunk_m: float = 8.0
    ) -> None:
        if not cell_m > 0.0:
            raise ConfigError(f"cell_m must be positive, got {cell_m!r}")
        if not margin_m >= 0.0:
            raise ConfigError(f"margin_m must be >= 0, got {margin_m!r}")
        if not chunk_m >= 2.0 * cell_m:
            raise ConfigError(f"chunk_m {chunk_m!r} must be at least two cells ({2 * cell_m} m)")
        self.field = field
        self.cell_m = float(cell_m)
        self.chunk_m = float(chunk_m)
        min_x, min_y, max_x, max_y = field.boundary.bounds
        self.x0 = math.floor((min_x - margin_m) / cell_m) * cell_m
        self.y0 = math.floor((min_y - margin_m) / cell_m) * cell_m
        self.n_cols = math.ceil((max_x + margin_m - self.x0) / cell_m)
        self.n_rows = math.ceil((max_y + margin_m - self.y0) / cell_m)
        self.intensity = np.zeros((self.n_rows, self.n_cols), dtype=np.uint8)
        """Passes per cell, rows from south to north."""
        self.inside = _winding(
            self._grid(field.vertices), 0, 0, self.n_rows, self.n_cols, np.int8
        ) != 0
        """Cells whose centre lies inside the levee."""
        self._beyond: list[np.ndarray] = []  # keys of swept cells beyond the grid

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the grid in `map` metres (matplotlib `extent`)."""
        return (self.x0, self.x0 + self.n_cols * self.cell_m,
                self.y0, self.y0 + self.n_rows * self.cell_m)

    def _grid(self, xy: np.ndarray) -> np.ndarray:
        """`map` metres -> grid units in which cell (r, c) is centred at (c, r)."""
        return (np.asarray(xy, dtype=float) - [self.x0, self.y0]) / self.cell_m - 0.5

    def sweep(
        self,
        implement_xy: np.ndarray,
        headings: np.ndarray,
        widths: np.ndarray | float,
        down: np.ndarray | bool,
    ) -> None:
        """Add the passes of an implement moving through samples to the raster.

        `implement_xy` (n, 2): implement working centre in `map`; `headings` (n,): body yaw
        (rad, ENU; the implement spans `widths` across it); `down[i]`: the implement is down
        over the step from sample i-1 to sample i (`down[0]` is not used). Between samples
        the centre moves straight and yaw and width change linearly; steps are subdivided so
        that no implement end moves more than a cell by rotation and no step exceeds half a
        chunk.
        """
        xy = np.asarray(implement_xy, dtype=float).reshape(-1, 2)
        n = len(xy)
        try:
            yaw = np.unwrap(np.broadcast_to(np.asarray(headings, dtype=float), (n,)))
            width = np.broadcast_to(np.asarray(widths, dtype=float), (n,))
            hitch = np.broadcast_to(np.asarray(down, dtype=bool), (n,))
        except ValueError as exc:
            raise ConfigError(
                f"sweep: headings, widths and down must be scalars or have one value per "
                f"sample ({n}): {exc}"
            ) from exc
        bad = np.flatnonzero(~(np.isfinite(xy).all(axis=1) & np.isfinite(yaw) & np.isfinite(width)))
        if bad.size:
            k = int(bad[0])
            raise ConfigError(
                f"sweep sample {k} is not finite: xy {tuple(xy[k])}, heading {yaw[k]}, "
                f"width {width[k]}"
            )
        if n < 2 or not hitch[1:].any():
            return
        xy, yaw, width, hitch = self._densify(xy, yaw, width, hitch)
        normal = 0.5 * width[:, None] * np.column_stack([-np.sin(yaw), np.cos(yaw)])
        left, right = self._grid(xy + normal), self._grid(xy - normal)
        for first, last in self._chunks(xy, yaw, hitch):
            # outline of the swept band: left ends forward, right ends back
            outline = np.concatenate([left[first:last + 1], right[first:last + 1][::-1]])
            self._add(outline)

    def sweep_route(self, route: Route, implement: Implement) -> None:
        """Sweep an implement along a route with ideal following (straight between waypoints).

        Waypoint i's `hitch` says whether the segment from waypoint i-1 to i is worked; its
        `wings` set the working width at waypoint i (`Implement.working_width`), so a segment
        whose end waypoints differ in `wings` sweeps a trapezoid (the wings unfolding on it).
        """
        widths = np.array([implement.working_width(w.wings) for w in route.waypoints])
        self.sweep(route.xy, route.headings, widths, route.column("hitch").astype(bool))

    def report(self) -> CoverageReport:
        """Covered, skipped, overlapped and outside areas and the intensity histogram."""
        cell_area = self.cell_m**2
        counts = self._field_histogram()
        field_cells = int(counts.sum())
        covered = field_cells - int(counts[0])
        swept_total = int(np.count_nonzero(self.intensity)) + len(self._beyond_keys())
        max_intensity = int(np.flatnonzero(counts)[-1]) if field_cells else 0
        pct = 100.0 / field_cells if field_cells else 0.0
        return CoverageReport(
            field_area_m2=self.field.area_m2,
            covered_m2=covered * cell_area,
            covered_pct=covered * pct,
            skipped_m2=int(counts[0]) * cell_area,
            skipped_pct=int(counts[0]) * pct,
            overlapped_m2=int(counts[2:].sum()) * cell_area,
            outside_m2=(swept_total - covered) * cell_area,
            max_intensity=max_intensity,
            histogram={k: int(c) * cell_area for k, c in enumerate(counts[: max_intensity + 1])},
        )

    def _field_histogram(self) -> np.ndarray:
        """Number of field cells per intensity 0..255 (in bands: bincount widens to int64)."""
        intensity, inside = self.intensity.reshape(-1), self.inside.reshape(-1)
        counts = np.zeros(MAX_INTENSITY + 1, dtype=np.int64)
        for start in range(0, intensity.size, HISTOGRAM_BAND):
            band = slice(start, start + HISTOGRAM_BAND)
            counts += np.bincount(intensity[band][inside[band]], minlength=MAX_INTENSITY + 1)
        return counts

    def _densify(
        self, xy: np.ndarray, yaw: np.ndarray, width: np.ndarray, hitch: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Subdivide steps: rotation moves an end <= one cell, a step <= half a chunk."""
        step = np.diff(xy, axis=0)
        turn = np.abs(np.diff(yaw)) * 0.5 * np.maximum(width[:-1], width[1:])
        length = np.hypot(step[:, 0], step[:, 1])
        parts = np.maximum.reduce([
            np.ones(len(step), dtype=np.int64),
            np.ceil(turn / self.cell_m).astype(np.int64),
            np.ceil(length / (0.5 * self.chunk_m)).astype(np.int64),
        ])
        if np.all(parts == 1):
            return xy, yaw, width, hitch
        origin = np.repeat(np.arange(len(step)), parts)
        # fraction of step `origin` reached by each new sample: 1/k, 2/k, ..., 1
        offset = np.arange(len(origin)) - np.repeat(np.cumsum(parts) - parts, parts) + 1
        t = offset / parts[origin]
        new_xy = xy[origin] + t[:, None] * step[origin]
        new_yaw = yaw[origin] + t * np.diff(yaw)[origin]
        new_width = width[origin] + t * np.diff(width)[origin]
        return (
            np.concatenate([xy[:1], new_xy]),
            np.concatenate([yaw[:1], new_yaw]),
            np.concatenate([width[:1], new_width]),
            np.concatenate([hitch[:1], hitch[1:][origin]]),
        )

    def _chunks(self, xy: np.ndarray, yaw: np.ndarray, hitch: np.ndarray) -> list[tuple[int, int]]:
        """(first, last) sample indices of each chunk of each pass (see module docstring)."""
        step = np.diff(xy, axis=0)
        length = np.hypot(step[:, 0], step[:, 1])
        along = step[:, 0] * np.cos(yaw[1:]) + step[:, 1] * np.sin(yaw[1:])
        direction = travel_directions(along, self.cell_m)
        active = hitch[1:]
        chunks: list[tuple[int, int]] = []
        boundaries = np.flatnonzero(
            np.diff(np.concatenate([[False], active, [False]]).astype(np.int8)) != 0
        )
        for run_start, run_end in zip(boundaries[::2], boundaries[1::2], strict=True):
            # steps run_start .. run_end-1 are down; split on direction changes and length
            steps = np.arange(run_start, run_end)
            flips = np.flatnonzero(np.diff(direction[steps]) != 0) + 1
            for piece in np.split(steps, flips):
                cumulative = np.cumsum(length[piece])
                index = np.floor(cumulative / self.chunk_m).astype(np.int64)
                cuts = np.flatnonzero(np.diff(index) != 0) + 1
                for part in np.split(piece, cuts):
                    chunks.append((int(part[0]), int(part[-1]) + 1))
        return chunks

    def _add(self, outline: np.ndarray) -> None:
        """Add one chunk's swept band (a closed outline in grid units) to the raster."""
        row0 = math.floor(outline[:, 1].min())
        col0 = math.floor(outline[:, 0].min())
        rows = math.ceil(outline[:, 1].max()) - row0 + 1
        cols = math.ceil(outline[:, 0].max()) - col0 + 1
        swept = _winding(outline, row0, col0, rows, cols, np.int16) != 0
        r0, c0 = max(row0, 0), max(col0, 0)
        r1, c1 = min(row0 + rows, self.n_rows), min(col0 + cols, self.n_cols)
        if r0 < r1 and c0 < c1:
            target = self.intensity[r0:r1, c0:c1]
            hit = swept[r0 - row0:r1 - row0, c0 - col0:c1 - col0]
            np.add(target, hit, out=target, where=target < MAX_INTENSITY, casting="unsafe")
        if r0 > row0 or c0 > col0 or r1 < row0 + rows or c1 < col0 + cols:
            r, c = np.nonzero(swept)
            r, c = r + row0, c + col0
            out = (r < 0) | (r >= self.n_rows) | (c < 0) | (c >= self.n_cols)
            self._beyond.append(r[out].astype(np.int64) * (1 << 32) + c[out].astype(np.int64))
            if sum(len(k) for k in self._beyond) > BEYOND_COMPACT:
                self._beyond = [self._beyond_keys()]

    def _beyond_keys(self) -> np.ndarray:
        """Distinct swept cells beyond the grid, as row * 2**32 + column keys."""
        return np.unique(np.concatenate([np.empty(0, dtype=np.int64), *self._beyond]))


def travel_directions(along: np.ndarray, reversal_m: float) -> np.ndarray:
    """+1 (forward) or -1 (reverse) for each step, from its displacement along the body axis.

    With hysteresis: the direction flips only once the implement has come back `reversal_m`
    from the farthest point it reached in the current direction, so position jitter at a
    standstill does not start a new pass. The first `reversal_m` of a real reversal is then
    still counted with the pass before it (an error of one cell row at 5 cm).
    """
    directions = np.empty(len(along))
    position = extreme = 0.0
    cumulative = np.cumsum(along)
    first_move = np.flatnonzero(np.abs(cumulative) > reversal_m)
    direction = float(np.sign(cumulative[first_move[0]])) if first_move.size else 1.0
    for k, step in enumerate(along.tolist()):
        position += step
        if (position - extreme) * direction > 0.0:
            extreme = position
        elif (extreme - position) * direction > reversal_m:
            direction, extreme = -direction, position
        directions[k] = direction
    return directions


def _winding(
    outline: np.ndarray, row0: int, col0: int, rows: int, cols: int, dtype: type
) -> np.ndarray:
    """Winding number of a closed outline (grid units) at each cell centre of a window.

    The window's cell (r, c) is centred at grid point (col0 + c, row0 + r). Each edge adds
    +-1 at the first cell right of where it crosses a cell-centre row (rows half-open,
    [min, max)); a cumulative sum along each row then gives the winding number.
    """
    start, end = outline, np.roll(outline, -1, axis=0)
    y_lo, y_hi = np.minimum(start[:, 1], end[:, 1]), np.maximum(start[:, 1], end[:, 1])
    first = np.ceil(y_lo).astype(np.int64)
    count = np.ceil(y_hi).astype(np.int64) - first
    keep = count > 0
    start, end, first, count = start[keep], end[keep], first[keep], count[keep]
    edge = np.repeat(np.arange(len(count)), count)
    row = first[edge] + np.arange(len(edge)) - np.repeat(np.cumsum(count) - count, count)
    slope = (end[:, 0] - start[:, 0]) / (end[:, 1] - start[:, 1])
    x = start[edge, 0] + (row - start[edge, 1]) * slope[edge]
    col = np.clip(np.ceil(x).astype(np.int64) - col0, 0, cols)
    sign = np.where(end[:, 1] > start[:, 1], 1, -1).astype(dtype)[edge]
    diff = np.zeros((rows, cols + 1), dtype=dtype)
    np.add.at(diff, (row - row0, col), sign)
    np.add.accumulate(diff, axis=1, out=diff)
    return diff[:, :cols]
