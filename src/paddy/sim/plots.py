"""Figures and files of a run, simulated or recorded: trajectory over the route and errors
against time (report.png), with route.csv, trajectory.csv and metrics.json (`write_run`);
errors against the distance the implement travelled (`plot_errors_over_distance`).

Drawn with matplotlib's object API on an Agg canvas, like `paddy.report`, in the local `map`
frame (metres, ENU); the files are in the field's projected frame when it has one
(`write_run`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from paddy.geo import Georeference, output_frame
from paddy.outputs import atomic_path, write_text_atomic
from paddy.report import KIND_COLOURS
from paddy.route import write_csv
from paddy.sim.scenario import SimResult, write_trajectory_csv


def plot_run(result: SimResult, path: str | Path, *, title: str = "") -> None:
    """Route (grey), implement trajectory (green with the hitch down, blue up), tractor path,
    the levee when known; lateral error and steering against time."""
    c = result.columns
    figure = Figure(figsize=(13, 6), layout="constrained")
    FigureCanvasAgg(figure)
    grid = figure.add_gridspec(2, 2, width_ratios=(1.3, 1.0))
    plan = figure.add_subplot(grid[:, 0])
    if result.field is not None:
        levee = np.asarray(result.field.boundary.exterior.coords)
        plan.plot(levee[:, 0], levee[:, 1], color="black", linewidth=1.2, label="levee")
    xy = result.route.xy
    plan.plot(xy[:, 0], xy[:, 1], color="0.6", linewidth=0.8, label="route (implement)")
    plan.plot(c["x"], c["y"], color="tab:purple", linewidth=0.5, alpha=0.6, label="tractor")
    down = c["hitch"].astype(bool)
    plan.plot(np.where(down, c["impl_x"], np.nan), np.where(down, c["impl_y"], np.nan),
              color="tab:green", linewidth=1.2, label="implement, down")
    plan.plot(np.where(down, np.nan, c["impl_x"]), np.where(down, np.nan, c["impl_y"]),
              color="tab:blue", linewidth=0.8, label="implement, raised")
    plan.set_aspect("equal")
    plan.set_xlabel("x east (m)")
    plan.set_ylabel("y north (m)")
    plan.legend(loc="best", fontsize=8)
    plan.set_title(title or "simulated run")
    errors = figure.add_subplot(grid[0, 1])
    errors.plot(c["t"], 100.0 * c["lateral_error"], color="tab:red", linewidth=0.6)
    errors.set_ylabel("implement lateral error (cm)")
    errors.grid(alpha=0.3)
    steer = figure.add_subplot(grid[1, 1], sharex=errors)
    steer.plot(c["t"], np.degrees(c["steer"]), color="tab:blue", linewidth=0.6, label="steering")
    steer.plot(c["t"], np.degrees(c["est_sideslip_rear"]) * 10.0, color="tab:orange",
               linewidth=0.6, label="observed beta_r x 10")
    steer.set_xlabel("time (s)")
    steer.set_ylabel("deg")
    steer.legend(loc="best", fontsize=8)
    steer.grid(alpha=0.3)
    m = result.metrics()
    errors.set_title(
        f"work: lateral RMSE {100 * m['lateral_rmse_m']:.1f} cm, max "
        f"{100 * m['lateral_max_m']:.1f} cm,\nheading RMSE {m['heading_rmse_deg']:.2f} deg"
        + ("" if m["skipped_pct"] is None else f", skipped {m['skipped_pct']:.2f} %")
        + f", {m['time_s']:.0f} s",
        fontsize=10,
    )
    with atomic_path(path) as temp:
        figure.savefig(temp, dpi=110)


def plot_errors_over_distance(result: SimResult, path: str | Path, *, title: str = "") -> None:
    """The implement's lateral and heading errors against its segment (eqs. 3.9-3.10) at
    every sample taken while following, over the distance the implement travelled (m),
    coloured by the segment's kind; work samples (straight, hitch down) drawn solid."""
    c = result.columns
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(c["impl_x"]),
                                                          np.diff(c["impl_y"])))])
    errors = result.tracking_errors()
    distance = travelled[errors.rows]
    kinds = np.array([k.value for k in errors.kind], dtype=object)
    figure = Figure(figsize=(13, 6), layout="constrained")
    FigureCanvasAgg(figure)
    lateral = figure.add_subplot(2, 1, 1)
    heading = figure.add_subplot(2, 1, 2, sharex=lateral)
    for kind, colour in KIND_COLOURS.items():
        for work, alpha in ((True, 1.0), (False, 0.35)):
            mask = (kinds == kind.value) & (errors.work == work)
            if not mask.any():
                continue
            label = kind.value.replace("_", " ") + ("" if work else ", not work")
            lateral.scatter(distance[mask], 100.0 * errors.lateral_m[mask], s=1.5, color=colour,
                            alpha=alpha, linewidths=0, label=label)
            heading.scatter(distance[mask], np.degrees(errors.heading_rad[mask]), s=1.5,
                            color=colour, alpha=alpha, linewidths=0)
    lateral.set_ylabel("implement lateral error (cm)")
    heading.set_ylabel("heading error (deg)")
    heading.set_xlabel("distance travelled by the implement (m)")
    for axes in (lateral, heading):
        axes.grid(alpha=0.3)
    lateral.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False,
                   markerscale=6)
    lateral.set_title(title or "errors over distance", fontsize=10)
    with atomic_path(path) as temp:
        figure.savefig(temp, dpi=110)


def write_run(
    result: SimResult, out: Path, metrics: dict, *, title: str, georef: Georeference | None = None
) -> None:
    """The files of a run in `out`, each whole or not at all (`paddy.outputs.atomic_path`):
    route.csv (the route followed) and trajectory.csv in one frame, `georef`'s projected
    coordinates when given (as `paddy plan` writes route.csv), else the local `map` frame;
    metrics.json with that frame under `frame` (`output_frame`); report.png (local frame)."""
    write_csv(result.route, out / "route.csv", implement=result.vehicle_config.implement,
              georef=georef)
    write_trajectory_csv(result, out / "trajectory.csv", georef=georef)
    metrics = {**metrics, "frame": output_frame(georef)}
    write_text_atomic(out / "metrics.json", json.dumps(metrics, indent=1))
    plot_run(result, out / "report.png", title=title)

