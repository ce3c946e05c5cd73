"""The figures a planned route carries in its info: the field's area, the predicted time and
distance per segment kind, and the field efficiencies of eqs. 3.11-3.12."""

from __future__ import annotations

from paddy.field import Field
from paddy.route import Route, SegmentKind

WORK = (SegmentKind.INNER_TRACK.value, SegmentKind.HEADLAND_PASS.value)
"""The segment kinds that work the soil (the numerators of eqs. 3.11-3.12)."""


def field_efficiency_pct(work: float, total: float) -> float:
    """Eqs. 3.11-3.12: effective (working) over total time or distance, in percent."""
    return 100.0 * work / total if total > 0.0 else 0.0


def route_figures(route: Route, field: Field) -> dict[str, object]:
    """`field_area_m2`, `predicted_time_s` and `predicted_distance_m` (per segment kind and
    'total'), `field_efficiency_time_pct` and `field_efficiency_distance_pct`."""
    predicted = route.predicted()
    distance, duration = predicted["distance_m"], predicted["time_s"]
    work_d = sum(distance[k] for k in WORK)
    work_t = sum(duration[k] for k in WORK)
    return {
        "field_area_m2": round(field.area_m2, 3),
        "predicted_time_s": {k: round(v, 3) for k, v in duration.items()},
        "predicted_distance_m": {k: round(v, 3) for k, v in distance.items()},
        "field_efficiency_time_pct": round(field_efficiency_pct(work_t, duration["total"]), 3),
        "field_efficiency_distance_pct": round(
            field_efficiency_pct(work_d, distance["total"]), 3),
    }
