"""`paddy bench coverage --json`: the traffic-intensity raster on the reference fields.

Per reference field: a synthetic boustrophedon of straight passes along the longest edge
(the default machine's rotary, 2.2 m, spacing w - 0.1 m, clipped to the boundary moved in
by half the width, hitch up between passes) is swept over the 5 cm raster. The raster's
covered area is first checked against the exact area of the same passes computed with
shapely (within one cell row along the covered area's outline); a mismatch raises PaddyError
before anything is printed. Then: grid size, build / sweep / report times (the fastest of
`--repeat`).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from shapely.geometry import LineString, MultiLineString
from shapely.ops import unary_union

from paddy.coverage import CoverageRaster
from paddy.errors import PaddyError
from paddy.field import REFERENCE_FIELDS, Field, reference_field
from paddy.machine import ROTARY, default_machine
from paddy.planning.tillage import TillageConfig

WIDTH_M = default_machine().implement(ROTARY).width_m
"""The passes' width: the default machine's rotary cultivator."""
SPACING_M = WIDTH_M - TillageConfig().overlap_init_m
"""Pass spacing: w - w_o with the planners' initial overlap."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--fields", nargs="+", default=list(REFERENCE_FIELDS), metavar="NAME",
        help=f"reference fields (default: all; known: {', '.join(REFERENCE_FIELDS)})",
    )
    parser.add_argument("--cell", type=float, default=0.05, metavar="M", help="cell size")
    parser.add_argument("--repeat", type=int, default=3, help="runs per field; fastest counts")


def run(args: argparse.Namespace) -> list[dict]:
    rows = []
    for name in args.fields:
        field = reference_field(name)
        passes = boustrophedon(field, WIDTH_M, SPACING_M)
        xy, headings, down = _samples(passes)
        best: dict[str, float] = {}
        for _ in range(max(1, args.repeat)):
            t0 = time.perf_counter()
            raster = CoverageRaster(field, cell_m=args.cell)
            t1 = time.perf_counter()
            raster.sweep(xy, headings, WIDTH_M, down)
            t2 = time.perf_counter()
            report = raster.report()
            t3 = time.perf_counter()
            times = {"build_ms": t1 - t0, "sweep_ms": t2 - t1, "report_ms": t3 - t2}
            for key, value in times.items():
                best[key] = min(best.get(key, math.inf), 1000.0 * value)
        swept = unary_union([
            LineString(p).buffer(0.5 * WIDTH_M, cap_style="flat") for p in passes
        ]).intersection(field.boundary)
        tolerance = swept.length * args.cell
        if abs(report.covered_m2 - swept.area) > tolerance or report.outside_m2 > 0.0:
            raise PaddyError(
                f"{name}: raster covered {report.covered_m2:.2f} m2, outside "
                f"{report.outside_m2:.2f} m2; exact covered {swept.area:.2f} m2 "
                f"(tolerance {tolerance:.2f} m2)"
            )
        rows.append({
            "field": name,
            "field_area_m2": round(field.area_m2, 1),
            "passes": len(passes),
            "swept_length_m": round(sum(LineString(p).length for p in passes), 1),
            "cells": int(raster.intensity.size),
            **{k: round(v, 1) for k, v in best.items()},
            "total_ms": round(sum(best.values()), 1),
            "covered_m2": round(report.covered_m2, 2),
            "exact_covered_m2": round(swept.area, 2),
            "covered_pct": round(report.covered_pct, 3),
            "overlapped_m2": round(report.overlapped_m2, 2),
            "max_intensity": report.max_intensity,
        })
    return rows


def boustrophedon(field: Field, width_m: float, spacing_m: float) -> list[np.ndarray]:
    """Straight passes (2, 2) along the longest edge, alternating direction, inside the
    boundary moved in by half the width."""
    angle = field.longest_edge_angle()
    along = np.array([math.cos(angle), math.sin(angle)])
    across = np.array([-along[1], along[0]])
    inner = field.inset(0.5 * width_m)
    corners = np.asarray(inner.exterior.coords)
    offsets = corners @ across
    reach = corners @ along
    passes = []
    for k, offset in enumerate(np.arange(offsets.min() + 1e-3, offsets.max(), spacing_m)):
        line = LineString([offset * across + (reach.min() - 1.0) * along,
                           offset * across + (reach.max() + 1.0) * along])
        piece = line.intersection(inner)
        if isinstance(piece, MultiLineString) or piece.is_empty or piece.length < 1e-6:
            continue
        ends = np.asarray(piece.coords)
        passes.append(ends if k % 2 == 0 else ends[::-1])
    return passes


def _samples(passes: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Concatenate passes into samples; the steps between passes have the hitch up."""
    xy = np.concatenate(passes)
    steps = np.concatenate([p[1:2] - p[0:1] for p in passes])
    headings = np.repeat(np.arctan2(steps[:, 1], steps[:, 0]), 2)
    down = np.tile([False, True], len(passes))
    return xy, headings, down
