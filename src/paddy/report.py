"""Figures of a plan: the route over the field (Fig. 17/41 style), traffic-intensity maps
(Fig. 42/46) and coverage maps (covered, overlapped, skipped cells), written as PNG files
(each whole or not at all, `paddy.outputs.atomic_path`).

Drawn with matplotlib's object API on an Agg canvas (no pyplot, no global backend switch),
in the local `map` frame (metres, ENU).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from paddy.outputs import atomic_path
from paddy.route import SegmentKind

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from paddy.coverage import CoverageRaster
    from paddy.field import Field
    from paddy.route import Route

KIND_COLOURS: dict[SegmentKind, str] = {
    SegmentKind.INNER_TRACK: "tab:green",
    SegmentKind.HEADLAND_TURN: "tab:orange",
    SegmentKind.HEADLAND_PASS: "tab:blue",
    SegmentKind.CORNER_TURN: "tab:red",
    SegmentKind.CONNECTION: "tab:purple",
    SegmentKind.ENTRY: "tab:gray",
    SegmentKind.EXIT: "tab:brown",
}
"""Colour of each segment kind in `plot_plan`."""
WORK_LINE_WIDTH = 1.6
"""Line width of segments driven with the hitch down (points)."""
RAISED_LINE_WIDTH = 0.7
"""Line width of segments driven with the hitch up (points)."""
MAX_IMAGE_CELLS = 2000
"""Raster images are strided down to at most this many cells per side."""


def plot_plan(
    field: Field,
    route: Route,
    path: str | Path,
    *,
    title: str | None = None,
    coverage: CoverageRaster | None = None,
    operating_limit_m: float | None = None,
) -> None:
    """Write a PNG of the route over the field.

    The levee is solid black; the operating limit (eq. 3.3, the boundary moved in by
    `operating_limit_m`, drawn when given) dashed grey; the route coloured by segment kind,
    thick where the hitch is down, thin where raised, reversing segments dashed with an
    arrow in the direction of travel. `coverage` adds its traffic intensity underneath.
    """
    fig, ax = _plan_axes()
    if coverage is not None:
        _draw_intensity(ax, coverage, alpha=0.45, colorbar=False)
    _draw_levee(ax, field)
    if operating_limit_m is not None:
        limit = field.inset(operating_limit_m)
        if not limit.is_empty:
            ring = np.asarray(limit.exterior.coords)
            ax.plot(ring[:, 0], ring[:, 1], color="0.45", lw=1.0, ls="--", zorder=2)
    xy = route.xy
    kinds = [w.kind for w in route.waypoints]
    hitch = route.column("hitch").astype(bool)
    reverse = route.column("reverse").astype(bool)
    for first, last in _runs(kinds, hitch, reverse):
        # segment i runs from waypoint i-1 to waypoint i; a run covers segments first..last
        line = xy[first - 1:last + 1]
        ax.plot(
            line[:, 0], line[:, 1],
            color=KIND_COLOURS[kinds[first]],
            lw=WORK_LINE_WIDTH if hitch[first] else RAISED_LINE_WIDTH,
            ls=(0, (4, 2)) if reverse[first] else "-",
            solid_capstyle="round", zorder=3,
        )
        if reverse[first]:
            _arrow(ax, line, KIND_COLOURS[kinds[first]])
    ax.plot(*xy[0], marker="o", color="black", ms=6, zorder=4)
    ax.plot(*xy[-1], marker="s", color="black", ms=6, zorder=4)
    if field.entrance is not None:
        ax.plot(field.entrance.x, field.entrance.y, marker="v", color="gold", mec="black",
                ms=11, zorder=5)
    ax.legend(handles=_legend(set(kinds), field, operating_limit_m, reverse.any()),
              loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    _finish(ax, title or _plan_title(field, route))
    _save(fig, path)


def plot_traffic(raster: CoverageRaster, path: str | Path, *, title: str | None = None) -> None:
    """Write a PNG heat map of the raster's traffic intensity (passes per 5 cm cell)."""
    fig, ax = _plan_axes()
    _draw_intensity(ax, raster, alpha=1.0, colorbar=True)
    _draw_levee(ax, raster.field)
    report = raster.report()
    summary = (f"covered {report.covered_pct:.2f} %, skipped {report.skipped_m2:.1f} m2, "
               f"outside {report.outside_m2:.1f} m2, max intensity {report.max_intensity}")
    _finish(ax, f"{title or raster.field.name}\n{summary}")
    _save(fig, path)


COVERAGE_CLASSES = (("skipped", "tab:red"), ("covered once", "#9fd69f"),
                    ("overlapped", "tab:blue"), ("swept outside the levee", "0.35"))
"""Cell classes of `plot_coverage`, with their colours."""


def plot_coverage(raster: CoverageRaster, path: str | Path, *, title: str | None = None) -> None:
    """Write a PNG of the raster's field cells as skipped (never swept), covered once or
    overlapped (two passes or more), and of the cells swept outside the levee."""
    fig, ax = _plan_axes()
    stride = max(1, math.ceil(max(raster.intensity.shape) / MAX_IMAGE_CELLS))
    intensity = raster.intensity[::stride, ::stride]
    inside = raster.inside[::stride, ::stride]
    cells = np.select([inside & (intensity == 0), inside & (intensity == 1), inside,
                       intensity > 0], [0, 1, 2, 3], -1)
    cmap = ListedColormap([colour for _, colour in COVERAGE_CLASSES])
    ax.imshow(np.ma.masked_less(cells, 0), origin="lower", extent=raster.extent, cmap=cmap,
              norm=BoundaryNorm(np.arange(-0.5, len(COVERAGE_CLASSES)), cmap.N),
              interpolation="nearest", zorder=1)
    _draw_levee(ax, raster.field)
    ax.legend(handles=[Line2D([], [], color=colour, marker="s", ls="", ms=9, label=label)
                       for label, colour in COVERAGE_CLASSES],
              loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    report = raster.report()
    summary = (f"covered {report.covered_pct:.2f} %, skipped {report.skipped_m2:.1f} m2, "
               f"overlapped {report.overlapped_m2:.1f} m2, outside {report.outside_m2:.1f} m2")
    _finish(ax, f"{title or raster.field.name}\n{summary}")
    _save(fig, path)


def _runs(
    kinds: list[SegmentKind], hitch: np.ndarray, reverse: np.ndarray
) -> list[tuple[int, int]]:
    """(first, last) segment indices of runs with equal kind, hitch and reverse flag."""
    runs = []
    first = 1
    for last in range(1, len(kinds)):
        nxt = last + 1
        if nxt < len(kinds) and (kinds[nxt], hitch[nxt], reverse[nxt]) == (
            kinds[first], hitch[first], reverse[first]
        ):
            continue
        runs.append((first, last))
        first = nxt
    return runs


def _arrow(ax: Axes, line: np.ndarray, colour: str) -> None:
    """An arrow head at the middle of a polyline, pointing along it."""
    steps = np.diff(line, axis=0)
    lengths = np.hypot(steps[:, 0], steps[:, 1])
    total = float(lengths.sum())
    if total <= 0.0:
        return
    k = int(np.searchsorted(np.cumsum(lengths), 0.5 * total))
    direction = steps[k] / lengths[k]
    tip = line[k] + 0.5 * direction * lengths[k]
    size = min(1.5, 0.4 * total)
    ax.annotate("", xy=tip + 0.5 * size * direction, xytext=tip - 0.5 * size * direction,
                arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.2,
                            "mutation_scale": 14}, zorder=4)


def _draw_levee(ax: Axes, field: Field) -> None:
    ring = np.vstack([field.vertices, field.vertices[:1]])
    ax.plot(ring[:, 0], ring[:, 1], color="black", lw=2.0, zorder=2)


def _draw_intensity(ax: Axes, raster: CoverageRaster, *, alpha: float, colorbar: bool) -> None:
    """Intensity as discrete colours; cells outside the levee with no traffic left blank."""
    stride = max(1, math.ceil(max(raster.intensity.shape) / MAX_IMAGE_CELLS))
    intensity = raster.intensity[::stride, ::stride]
    blank = (intensity == 0) & ~raster.inside[::stride, ::stride]
    top = max(int(intensity.max()), 1)
    colours = ["#f2f2f2", *_heat_colours(top)]
    cmap = ListedColormap(colours)
    norm = BoundaryNorm(np.arange(-0.5, top + 1.0), cmap.N)
    image = ax.imshow(np.ma.masked_where(blank, intensity), origin="lower", extent=raster.extent,
                      cmap=cmap, norm=norm, interpolation="nearest", alpha=alpha, zorder=1)
    if colorbar:
        bar = ax.figure.colorbar(image, ax=ax, ticks=range(top + 1), shrink=0.8)
        bar.set_label("traffic intensity (passes per 5 x 5 cm cell)")


def _heat_colours(top: int) -> list[tuple[float, float, float, float]]:
    from matplotlib import colormaps

    heat = colormaps["YlOrRd"]
    return [heat(0.25 + 0.75 * k / max(top - 1, 1)) for k in range(top)]


def _legend(
    kinds: set[SegmentKind], field: Field, operating_limit_m: float | None, reversing: bool
) -> list[Line2D]:
    handles = [Line2D([], [], color="black", lw=2.0, label="levee")]
    if operating_limit_m is not None:
        handles.append(Line2D([], [], color="0.45", lw=1.0, ls="--",
                              label=f"operating limit ({operating_limit_m:.2f} m)"))
    handles += [
        Line2D([], [], color=KIND_COLOURS[kind], lw=WORK_LINE_WIDTH,
               label=kind.value.replace("_", " "))
        for kind in SegmentKind
        if kind in kinds
    ]
    handles.append(Line2D([], [], color="black", lw=RAISED_LINE_WIDTH, label="hitch up (thin)"))
    if reversing:
        handles.append(Line2D([], [], color="black", lw=1.2, ls=(0, (4, 2)),
                              label="reversing (dashed, arrow)"))
    handles.append(Line2D([], [], color="black", marker="o", ls="", label="start"))
    handles.append(Line2D([], [], color="black", marker="s", ls="", label="end"))
    if field.entrance is not None:
        handles.append(Line2D([], [], color="gold", mec="black", marker="v", ls="", ms=9,
                              label="entrance"))
    return handles


def _plan_title(field: Field, route: Route) -> str:
    info = route.info
    facts = [f"{field.name}, {field.area_m2:.1f} m2"]
    for key, label in (("operation", ""), ("pattern", "pattern "), ("n_h", "n_h "),
                       ("n_i", "n_i ")):
        if key in info:
            facts.append(f"{label}{info[key]}")
    total = route.predicted()["distance_m"]["total"]
    facts.append(f"{total:.1f} m")
    return ", ".join(facts)


def _finish(ax: Axes, title: str) -> None:
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.5)


def _plan_axes() -> tuple[Figure, Axes]:
    """A figure of one plan view, on an Agg canvas."""
    fig = Figure(figsize=(9, 8), dpi=110)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def _save(fig: Figure, path: str | Path) -> None:
    """The figure as a PNG at `path`, whole or not at all."""
    with atomic_path(path) as temp:
        fig.savefig(temp, bbox_inches="tight")
