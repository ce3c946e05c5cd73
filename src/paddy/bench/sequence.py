"""`paddy bench sequence --json`: track order of the puddling planner on the reference fields.

Per field (pentagon, trapezoid = the 'quadrilateral' file, rectangle, the 57.3 x 55.3 m field
test with its corner entrance): the headland-turning distance of eq. 4.1 for the gathering
pattern, the GA and the best-known order (Held-Karp where the blocks allow, else the
multi-start local search), the GA's run time and gap, the reduction against gathering (the
dissertation's Table 14: 28.5 / 33.9 / 45.0 %), the plain GA (the dissertation's operators
only, no seeding or local search) for comparison, the predicted distance and time of the
complete route with each order, and the ideal-following traffic rasters of the GA route
(puddling with the rotary, leveling with the harrow folded or unfolded per waypoint) and
how many corner clean-ups the planner added to reach its leveling target; and the same
optimiser ordering the tillage planner's C pattern (`tillage_c_*`: headland turning and total
predicted time with the gathering pattern and with the GA).

Checked before anything is reported (PlanningError, exit 2): the exact order is no worse
than the GA's, and every optimised order avoids infeasible turns when the exact one does.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import Any

from paddy.errors import PlanningError
from paddy.field import reference_field
from paddy.planning.puddling import PuddlingConfig, plan_puddling, route_traffic, sequence_problem
from paddy.planning.sequence.exact import ExactOrder
from paddy.planning.sequence.genetic import GeneticOrder
from paddy.planning.sequence.patterns import Gathering
from paddy.planning.sequence.problem import TrackOrderer
from paddy.planning.tillage import TillageConfig, TurnPattern, plan_tillage

FIELDS = {
    # bench name -> (reference field file, Table 14 reduction of headland turning, %)
    "pentagon": ("pentagon", 28.5),
    "trapezoid": ("quadrilateral", 33.9),
    "rectangle": ("rectangle", 45.0),
    "field_test": ("field_test", None),
}
FIELD_TEST_TOTAL_M = 1940.1
"""Table 15: autonomous travel distance on the 57.3 x 55.3 m field."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0, help="GA seed")
    parser.add_argument("--fields", nargs="+", choices=sorted(FIELDS), default=list(FIELDS))


def run(args: argparse.Namespace) -> list[dict[str, Any]]:
    return [_bench_field(name, seed=args.seed) for name in args.fields]


def _bench_field(name: str, *, seed: int) -> dict[str, Any]:
    file, paper_reduction = FIELDS[name]
    field = reference_field(file)
    config = PuddlingConfig(orderer=GeneticOrder(seed=seed))
    route = plan_puddling(field, config)
    n_h = route.info["n_h"]
    problem = sequence_problem(field, config, n_h)
    gathering = Gathering().order(problem)
    started = time.perf_counter()
    ga = GeneticOrder(seed=seed).order(problem)
    ga_ms = 1000.0 * (time.perf_counter() - started)
    started = time.perf_counter()
    plain = GeneticOrder(seed=seed, polish=False).order(problem)
    plain_ms = 1000.0 * (time.perf_counter() - started)
    best = ExactOrder(seed=seed).order(problem)
    _check(name, ga, best)
    fixed = dataclasses.replace(config.geometry, headland_passes=n_h)
    totals = {"ga": route.info}
    for label, orderer in (("gathering", Gathering()), ("best", ExactOrder(seed=seed))):
        totals[label] = _route_info(field, config, fixed, orderer)
    traffic = {k: r.report() for k, r in route_traffic(field, route, config).items()}
    row: dict[str, Any] = {
        "field": name,
        "area_m2": round(field.area_m2, 1),
        "n_tracks": problem.n,
        "n_h": n_h,
        "gathering_turn_m": round(gathering.turn_m, 2),
        "ga_turn_m": round(ga.turn_m, 2),
        "best_turn_m": round(best.turn_m, 2),
        "best_method": best.info["method"],
        "ga_ms": round(ga_ms, 1),
        "ga_gap_pct": round(100.0 * (ga.cost - best.cost) / best.cost, 3),
        "ga_turn_gap_pct": round(100.0 * (ga.turn_m - best.turn_m) / best.turn_m, 3),
        "plain_ga_turn_m": round(plain.turn_m, 2),
        "plain_ga_ms": round(plain_ms, 1),
        "plain_ga_gap_pct": round(100.0 * (plain.cost - best.cost) / best.cost, 3),
        "reduction_vs_gathering_pct": round(
            100.0 * (gathering.turn_m - ga.turn_m) / gathering.turn_m, 2),
        "paper_reduction_pct": paper_reduction,
        "infeasible_transitions": ga.infeasible_transitions,
        "gathering_infeasible_transitions": gathering.infeasible_transitions,
        "ga_order": [t + 1 for t in ga.tracks],
        "puddling_coverage_pct": round(traffic["puddling"].covered_pct, 3),
        "leveling_coverage_pct": round(traffic["leveling"].covered_pct, 3),
        "corner_cleanups": route.info["corner_cleanups"],
        "max_intensity": traffic["puddling"].max_intensity,
        "leveling_max_intensity": traffic["leveling"].max_intensity,
        "puddling_outside_m2": round(traffic["puddling"].outside_m2, 3),
        "leveling_outside_m2": round(traffic["leveling"].outside_m2, 3),
        "leveling_histogram_m2": {str(k): round(v, 1)
                                  for k, v in traffic["leveling"].histogram.items()},
    }
    for label, info in totals.items():
        row[f"{label}_total_m"] = round(info["predicted_distance_m"]["total"], 1)
        row[f"{label}_total_s"] = round(info["predicted_time_s"]["total"], 1)
        row[f"{label}_route_turning_m"] = round(info["predicted_distance_m"]["headland_turning"], 1)
        row[f"{label}_route_n_h"] = info["n_h"]
    row.update(_tillage_c(field, seed=seed))
    if name == "field_test":
        row["paper_total_m"] = FIELD_TEST_TOTAL_M
        row["ga_total_vs_paper_pct"] = round(
            100.0 * (row["ga_total_m"] - FIELD_TEST_TOTAL_M) / FIELD_TEST_TOTAL_M, 2)
    return row


def _tillage_c(field, *, seed: int) -> dict[str, Any]:
    """Tillage with the C pattern, gathering order against the GA's (TillageConfig.orderer)."""
    out: dict[str, Any] = {}
    for label, orderer in (("gathering", None), ("ga", GeneticOrder(seed=seed))):
        info = plan_tillage(field, TillageConfig(pattern=TurnPattern.C, orderer=orderer)).info
        out[f"tillage_c_{label}_turn_m"] = round(info["predicted_distance_m"]["headland_turn"], 1)
        out[f"tillage_c_{label}_total_s"] = round(info["predicted_time_s"]["total"], 1)
        out[f"tillage_c_{label}_plan_ms"] = round(info["plan_ms"], 1)
    out["tillage_c_reduction_vs_gathering_pct"] = round(
        100.0 * (1.0 - out["tillage_c_ga_turn_m"] / out["tillage_c_gathering_turn_m"]), 2)
    return out


def _route_info(field, config: PuddlingConfig, geometry, orderer: TrackOrderer) -> dict:
    """Route facts with `orderer` at the GA route's n_h; a fixed pattern whose order cannot
    be driven there (a turn or exit that leaves the levee) gets the n_h it needs."""
    try:
        route = plan_puddling(field, dataclasses.replace(config, geometry=geometry,
                                                         orderer=orderer))
    except PlanningError:
        route = plan_puddling(field, dataclasses.replace(config, orderer=orderer))
    return route.info


def _check(name: str, ga, best) -> None:
    if best.info["method"] == "held_karp" and best.cost > ga.cost + 1e-6:
        raise PlanningError(
            f"{name}: Held-Karp order costs {best.cost:.3f}, more than the GA's {ga.cost:.3f}"
        )
    if ga.infeasible_transitions > best.infeasible_transitions:
        raise PlanningError(
            f"{name}: the GA order has {ga.infeasible_transitions} infeasible turns, the "
            f"best-known {best.infeasible_transitions}"
        )
