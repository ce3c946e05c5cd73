"""`paddy bench fields --json`: the planner on a seeded corpus of realistic paddy outlines.

The corpus (`paddy.bench.corpus`: clean convex polygons, their surveyed RTK rings, dense
circles and ellipses, kinked polygons; `--count` of each) is planned for tillage X and C
with the defaults of the CLI and the planner service: `Field.from_vertices(ring)` and
`plan(field, PlanRequest(pattern=...))`, the entry point behind `paddy plan`. Every planned
route is then checked against the ring as given (the levee as surveyed, consecutive points
within `DUPLICATE_TOL_M` as one): `check_route` (route problems outside the levee: centres
closer than 0.5 w, tractor or implement outline leaving it) and the ideal-following 5 cm
coverage raster (`paddy.coverage`, as `paddy bench planner` computes coverage: swept
area outside the levee, coverage %). `bound_pct` is `coverage_bound_pct` of the true levee
(for a surveyed ring, the clean polygon it was walked on), with the request's tractor,
implement and levee margin.

stdout (with `--json`) is the contract: a JSON list, one object per field and pattern (keys
in `ROW_KEYS`). The summary (share planned, refusals by reason, routes outside the levee,
coverage against the bound, surveyed against clean predicted time, plan-time percentiles)
and the issue's targets, each PASS or FAIL, go to stderr, and to `--summary PATH` as JSON.
A refused plan is a result, not an error; the exit status is 1 only when a planned route
leaves the levee.

Each plan runs under a time budget (`--budget-s`): the cooperative deadline of
`paddy.planning.budget.PlanBudget`, and a SIGALRM in the planning process that interrupts a
plan still running `ALARM_GRACE_S` later. Such a plan is reported refused with
`timed_out`. `--jobs N` plans N fields at once in worker processes; `plan_ms` is then
measured while they share the cores.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import json
import platform
import re
import signal
import sys
import threading
import time
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from paddy.bench.corpus import KINDS, CorpusField, generate
from paddy.coverage import CoverageRaster
from paddy.errors import PaddyError, PlanningTimeoutError
from paddy.field import DUPLICATE_TOL_M, Field
from paddy.machine import default_machine
from paddy.planning.budget import PlanBudget
from paddy.planning.diagnostics import check_route
from paddy.planning.reach import coverage_bound_pct
from paddy.planning.request import PlanRequest, plan

PATTERNS = ("X", "C")
ROW_KEYS = (
    "field", "kind", "pattern", "source", "ok", "reason", "timed_out", "outside", "problems",
    "outside_m2", "coverage_pct", "bound_pct", "coverage_gap_pp", "time_s",
    "surveyed_vs_clean_time_pct", "plan_ms", "area_ha", "vertices", "n_h", "headland_only",
)
"""Keys of every row, in order."""
OUTSIDE_CHECKS = frozenset({"inside_operating_limit", "tractor_outline", "implement_outline"})
"""`check_route` checks that flag a route outside the levee (it names at most 5 per check)."""
ALARM_GRACE_S = 2.0
"""The hard stop follows the cooperative deadline by this much."""
TARGET_COVERAGE_GAP_PP = 0.5
TARGET_SURVEYED_TIME_PCT = 5.0
TARGET_PLAN_P95_MS = 1000.0
SMALL_FIELD_HA = 1.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--count", type=int, default=25, metavar="N",
                        help="fields of each kind (default 25: 100 fields, 200 plans)")
    parser.add_argument("--seed", type=int, default=0, help="corpus seed")
    parser.add_argument("--kinds", nargs="+", choices=KINDS, default=list(KINDS),
                        metavar="KIND", help=f"corpus kinds (default all: {', '.join(KINDS)})")
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="fields planned at once in worker processes")
    parser.add_argument("--budget-s", type=float, default=10.0, metavar="S",
                        help="time budget of each plan (default 10 s)")
    parser.add_argument("--cell", type=float, default=0.05, metavar="M",
                        help="coverage raster cell (default 0.05 m, as bench planner)")
    parser.add_argument("--summary", metavar="PATH", default=None,
                        help="also write the summary and targets as JSON to PATH")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


@dataclass(frozen=True)
class Settings:
    """What every field is planned and measured with."""

    budget_s: float
    cell_m: float = 0.05


def run(args: argparse.Namespace) -> list[dict]:
    if args.count < 1 or args.jobs < 1 or not args.budget_s > 0.0 or not args.cell > 0.0:
        raise PaddyError(
            f"--count ({args.count}) and --jobs ({args.jobs}) must be >= 1, --budget-s "
            f"({args.budget_s}) and --cell ({args.cell}) > 0"
        )
    corpus = generate(args.count, seed=args.seed, kinds=args.kinds)
    settings = Settings(budget_s=args.budget_s, cell_m=args.cell)
    log = None if args.quiet else _progress(len(corpus))
    started = time.perf_counter()
    rows = bench(corpus, settings, jobs=args.jobs, log=log)
    summary = summarise(rows)
    summary["run"] = {
        "count": args.count, "seed": args.seed, "kinds": list(args.kinds), "jobs": args.jobs,
        "budget_s": args.budget_s,
        "cell_m": args.cell, "wall_s": round(time.perf_counter() - started, 1),
        "machine": f"{platform.node()} ({platform.processor() or platform.machine()})",
    }
    print(format_summary(summary), file=sys.stderr)
    if args.summary:
        with open(args.summary, "w", encoding="utf-8") as out:
            json.dump(summary, out, indent=1)
            out.write("\n")
    return rows


def exit_status(rows: Sequence[dict]) -> int:
    """1 when a planned route leaves the levee (a wrong plan), else 0."""
    return int(any(r["ok"] and (r["outside"] or r["outside_m2"]) for r in rows))


def bench(
    corpus: Sequence[CorpusField], settings: Settings, *, jobs: int = 1, log=None
) -> list[dict]:
    """Rows (`ROW_KEYS`) of every corpus field and pattern, in corpus order."""
    results: dict[str, list[dict]] = {}
    if jobs == 1:
        for item in corpus:
            results[item.name] = evaluate(item, settings)
            if log:
                log(results[item.name])
    else:
        with concurrent.futures.ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(evaluate, item, settings): item.name for item in corpus}
            for future in concurrent.futures.as_completed(futures):
                results[futures[future]] = future.result()
                if log:
                    log(results[futures[future]])
    rows = [row for item in corpus for row in results[item.name]]
    _pair_surveyed_with_clean(rows)
    return rows


def evaluate(item: CorpusField, settings: Settings) -> list[dict]:
    """Plan one corpus field with X and C, check and measure the routes (one row each)."""
    request = PlanRequest()
    config = request.tillage_config(default_machine())
    tractor, implement = config.tractor, config.implement
    levee = _levee(item.vertices, item.name)
    try:
        bound = coverage_bound_pct(
            Field.from_vertices(item.reference, name=item.source), tractor, implement,
            margin_m=request.levee_margin_m,
        )
    except PaddyError:  # no corpus reference is refused; a hand-made one may be
        bound = None
    rows = []
    for pattern in PATTERNS:
        row = dict.fromkeys(ROW_KEYS)
        row.update(
            field=item.name, kind=item.kind, pattern=pattern, source=item.source, ok=False,
            reason="", timed_out=False, outside=0, problems=0, outside_m2=0.0,
            bound_pct=None if bound is None else round(bound, 3),
            area_ha=round(levee.area_m2 / 1e4, 4), vertices=len(item.vertices),
        )
        started = time.perf_counter()
        try:
            with time_budget(settings.budget_s):
                field = Field.from_vertices(item.vertices, name=item.name)
                route = plan(field, request.replace(pattern=pattern))
        except (PaddyError, BudgetExceeded) as exc:
            row["plan_ms"] = round(1000.0 * (time.perf_counter() - started), 2)
            row["reason"] = _one_line(exc)
            row["timed_out"] = isinstance(exc, BudgetExceeded | PlanningTimeoutError)
            rows.append(row)
            continue
        row["plan_ms"] = round(1000.0 * (time.perf_counter() - started), 2)
        problems = check_route(levee, route, tractor, implement)
        raster = CoverageRaster(levee, cell_m=settings.cell_m)
        raster.sweep_route(route, implement)
        coverage = raster.report()
        row.update(
            ok=True,
            outside=sum(p.check in OUTSIDE_CHECKS for p in problems),
            problems=len(problems),
            outside_m2=round(coverage.outside_m2, 4),
            coverage_pct=round(coverage.covered_pct, 3),
            coverage_gap_pp=None if bound is None else round(bound - coverage.covered_pct, 3),
            time_s=round(route.info["predicted_time_s"]["total"], 1),
            n_h=route.info.get("n_h"),
            headland_only=bool(route.info.get("headland_only")),
        )
        rows.append(row)
    return rows


# --- the time budget -----------------------------------------------------------------------


class BudgetExceeded(BaseException):
    """The bench's hard stop of a plan over its budget (a BaseException, so that no
    `except PlanningError` of a search loop takes it for one candidate's failure)."""

    def __init__(self, seconds: float) -> None:
        super().__init__(f"plan interrupted after the bench's time budget of {seconds:g} s")


@contextlib.contextmanager
def time_budget(seconds: float) -> Iterator[None]:
    """Run the block under `PlanBudget(seconds)`, and interrupt it with `BudgetExceeded` by
    SIGALRM if it still runs `ALARM_GRACE_S` later. Off the main thread only the cooperative
    budget works."""
    cooperative = PlanBudget(seconds)
    if threading.current_thread() is not threading.main_thread():
        with cooperative:
            yield
        return
    hard_s = seconds + ALARM_GRACE_S

    def on_alarm(signum: int, frame: object) -> None:
        raise BudgetExceeded(hard_s)

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, hard_s)
    try:
        with cooperative:
            yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


# --- the summary ---------------------------------------------------------------------------


def summarise(rows: Sequence[dict]) -> dict[str, Any]:
    """Summary figures and the issue's targets (module docstring) of the rows; a target's
    `pass` is None where the rows hold nothing it applies to (no surveyed ring, no field up
    to 1 ha)."""
    planned = [r for r in rows if r["ok"]]
    kinds = [k for k in KINDS if any(r["kind"] == k for r in rows)]
    per_kind = {}
    for kind in kinds:
        mine = [r for r in rows if r["kind"] == kind]
        ok = sum(r["ok"] for r in mine)
        per_kind[kind] = {
            "routes": len(mine), "planned": ok, "planned_pct": _pct(ok, len(mine)),
            "refused": len(mine) - ok, "timed_out": sum(r["timed_out"] for r in mine),
        }
    refusals = Counter(_reason_class(r["reason"]) for r in rows if not r["ok"])
    outside = [r["field"] + " " + r["pattern"] for r in planned
               if r["outside"] or r["outside_m2"]]
    gaps = [r["coverage_gap_pp"] for r in planned if r["coverage_gap_pp"] is not None]
    within_gap = sum(g <= TARGET_COVERAGE_GAP_PP for g in gaps)
    pairs = [r["surveyed_vs_clean_time_pct"] for r in rows
             if r["kind"] == "surveyed" and r["surveyed_vs_clean_time_pct"] is not None]
    surveyed = [r for r in rows if r["kind"] == "surveyed"]
    within_time = sum(abs(p) <= TARGET_SURVEYED_TIME_PCT for p in pairs)
    plan_ms = _percentiles(r["plan_ms"] for r in rows)
    small = [r for r in rows if r["area_ha"] <= SMALL_FIELD_HA]
    plan_ms_small = _percentiles(r["plan_ms"] for r in small)
    plan_ms_small_planned = _percentiles(r["plan_ms"] for r in small if r["ok"])
    small_p95 = max(plan_ms_small["p95"] or 0.0, plan_ms_small_planned["p95"] or 0.0)
    targets = {
        "every_field_plans": {
            "pass": len(planned) == len(rows), "value": f"{len(planned)}/{len(rows)} planned"},
        "nothing_outside": {
            "pass": not outside, "value": f"{len(outside)} planned routes outside the levee"},
        "coverage_within_0.5pp_of_bound": {
            "pass": bool(planned) and within_gap == len(planned),  # no bound: no pass
            "value": f"{within_gap}/{len(planned)} planned routes"
                     + (f", worst gap {max(gaps):.2f} pp" if gaps else "")},
        "surveyed_time_within_5pct_of_clean": {
            "pass": within_time == len(surveyed) if surveyed else None,
            "value": f"{within_time}/{len(surveyed)} surveyed routes "
                     f"({len(pairs)} planned with their clean pair)"},
        "plan_p95_below_1s_up_to_1ha": {
            "pass": small_p95 < TARGET_PLAN_P95_MS if small else None,
            "value": f"p95 {small_p95:.0f} ms (all attempts and planned only, the larger)"},
    }
    return {
        "fields": len({r["field"] for r in rows}),
        "routes": len(rows),
        "planned": len(planned),
        "planned_pct": _pct(len(planned), len(rows)),
        "per_kind": per_kind,
        "refusals": dict(refusals.most_common()),
        "outside": outside,
        "coverage_gap_pp": {
            "routes": len(gaps), "within_0.5": within_gap,
            **({"p50": _round(np.median(gaps)), "max": _round(max(gaps)),
                "min": _round(min(gaps))} if gaps else {}),
        },
        "surveyed_vs_clean_time_pct": {
            "pairs": len(pairs), "within_5": within_time,
            **({"p50": _round(np.median(pairs)), "max_abs": _round(max(map(abs, pairs)))}
               if pairs else {}),
        },
        "plan_ms": {
            "all": plan_ms, "planned": _percentiles(r["plan_ms"] for r in planned),
            "up_to_1ha": plan_ms_small, "up_to_1ha_planned": plan_ms_small_planned,
        },
        "targets": targets,
    }


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as readable lines (stderr)."""
    run = summary.get("run", {})
    lines = [
        f"# bench fields: {summary['fields']} fields, {summary['routes']} plans"
        + (f", seed {run['seed']}, {run['jobs']} job(s), budget {run['budget_s']:g} s"
           f", {run['wall_s']} s on {run['machine']}" if run else ""),
        f"{'kind':<10}{'plans':>6}{'planned':>9}{'refused':>9}{'timed out':>11}",
    ]
    for kind, k in summary["per_kind"].items():
        planned = f"{k['planned']} {k['planned_pct']:.0f}%"
        lines.append(f"{kind:<10}{k['routes']:>6}{planned:>9}{k['refused']:>9}"
                     f"{k['timed_out']:>11}")
    if summary["refusals"]:
        lines.append("refusals:")
        lines += [f"  {n:>4}  {reason}" for reason, n in summary["refusals"].items()]
    gap, pair = summary["coverage_gap_pp"], summary["surveyed_vs_clean_time_pct"]
    if gap["routes"]:
        lines.append(f"coverage below bound: p50 {gap['p50']} pp, max {gap['max']} pp, "
                     f"{gap['within_0.5']}/{gap['routes']} within 0.5 pp")
    if pair["pairs"]:
        lines.append(f"surveyed vs clean time: p50 {pair['p50']:+} %, max |{pair['max_abs']}| %, "
                     f"{pair['within_5']}/{pair['pairs']} pairs within 5 %")
    for name, p in summary["plan_ms"].items():
        if p["n"]:
            lines.append(f"plan ms {name:<18} n {p['n']:>4}  p50 {p['p50']:>8.1f}  "
                         f"p95 {p['p95']:>8.1f}  max {p['max']:>8.1f}")
    lines.append("targets:")
    verdict = {True: "PASS", False: "FAIL", None: "n/a "}
    lines += [f"  {verdict[t['pass']]}  {name}: {t['value']}"
              for name, t in summary["targets"].items()]
    return "\n".join(lines)


# --- helpers -------------------------------------------------------------------------------


def _levee(vertices: np.ndarray, name: str) -> Field:
    """The ring as given, as a `Field` (consecutive points within `DUPLICATE_TOL_M` merged),
    bypassing whatever conditioning `Field.from_vertices` applies: what routes are checked
    and coverage is measured against."""
    keep = [0]
    for k in range(1, len(vertices)):
        if np.hypot(*(vertices[k] - vertices[keep[-1]])) > DUPLICATE_TOL_M:
            keep.append(k)
    return Field(orient(Polygon(vertices[keep]), sign=1.0), name=name)


def _pair_surveyed_with_clean(rows: list[dict]) -> None:
    """Fill `surveyed_vs_clean_time_pct` of each planned surveyed row whose clean polygon
    (`source`) planned with the same pattern: 100 (t_surveyed - t_clean) / t_clean."""
    clean = {(r["field"], r["pattern"]): r["time_s"] for r in rows
             if r["kind"] == "clean" and r["ok"]}
    for r in rows:
        t_clean = clean.get((r["source"], r["pattern"]))
        if r["kind"] == "surveyed" and r["ok"] and t_clean:
            r["surveyed_vs_clean_time_pct"] = round(100.0 * (r["time_s"] - t_clean) / t_clean, 2)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _reason_class(reason: str) -> str:
    """A refusal's message without its field name and numbers, to count alike ones."""
    text = re.sub(r"field '[^']*'[:]? ?", "", reason)
    text = re.sub(r"\(-?\d[^)]*\)", "(...)", text)
    text = re.sub(r"-?\d+(\.\d+)?", "#", text)
    return text if len(text) <= 110 else text[:107] + "..."


def _percentiles(values) -> dict[str, float | None]:
    data = np.asarray(list(values), dtype=float)
    if not data.size:
        return {"n": 0, "p50": None, "p95": None, "max": None}
    return {"n": int(data.size), "p50": _round(np.percentile(data, 50)),
            "p95": _round(np.percentile(data, 95)), "max": _round(data.max())}


def _pct(part: int, whole: int) -> float:
    return round(100.0 * part / whole, 1) if whole else 0.0


def _round(value: float) -> float:
    return round(float(value), 2)


def _progress(total: int):
    done = 0

    def log(rows: list[dict]) -> None:
        nonlocal done
        done += 1
        parts = []
        for r in rows:
            state = "ok" if r["ok"] else ("timed out" if r["timed_out"] else "refused")
            extra = f", {r['coverage_pct']} % of {r['bound_pct']} %" if r["ok"] else ""
            parts.append(f"{r['pattern']} {state} {r['plan_ms']:.0f} ms{extra}")
        first = rows[0]
        reason = next((r["reason"] for r in rows if r["reason"]), "")
        print(f"fields [{done}/{total}] {first['field']} ({first['area_ha']} ha, "
              f"{first['vertices']} vertices): {'; '.join(parts)}"
              + (f" -- {reason[:90]}" if reason else ""), file=sys.stderr, flush=True)

    return log
