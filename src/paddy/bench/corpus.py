"""A seeded corpus of paddy outlines for `paddy bench fields`: what real levees look like.

Four kinds, `count` fields each, named `<kind>-<index>` (`clean-007`):

- `clean`: convex polygons of `CLEAN_CORNERS` corners and `CLEAN_AREA_M2` area, shaped like
  paddies (no slivers): every interior angle within `CLEAN_ANGLE_DEG`, aspect ratio (long
  over short side of the smallest enclosing rectangle) at most `CLEAN_MAX_ASPECT`, no edge
  shorter than `CLEAN_MIN_EDGE_M`.
- `surveyed`: clean polygon i as an RTK rover walks it: every corner and points every
  `SURVEY_SPACING_M` along each edge (evenly spaced per edge), each moved by Gaussian noise
  of a per-field sigma in `SURVEY_SIGMA_M` (per axis, clipped at 3 sigma); in about one
  field of three, a few points logged twice (the same point again, or a second fix of it
  with fresh noise).
- `dense`: circles and ellipses of `DENSE_VERTICES` vertices, semi-axes in `DENSE_RADIUS_M`.
- `kinked`: clean polygon i with one vertex inserted `KINK_OFFSET_M` outside the midpoint of
  one of its edges of at least `KINK_MIN_EDGE_M` (so the outline stays convex).

`surveyed` and `kinked` field i are derived from `clean` field i (`CorpusField.source`). Each
kind draws from its own stream of one `numpy.random.SeedSequence(seed)`, so a kind's fields
do not depend on which other kinds are asked for. Frames: `map` (ENU, metres), the fields
placed around (0, 0) in a random orientation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from paddy.errors import ConfigError

KINDS: tuple[str, ...] = ("clean", "surveyed", "dense", "kinked")
"""Corpus kinds, in the order they are generated and reported."""

CLEAN_CORNERS = (3, 12)
"""Corners of a clean polygon (inclusive)."""
CLEAN_AREA_M2 = (1_000.0, 50_000.0)
"""Area of a clean polygon: 0.1 to 5 ha, log-uniform."""
CLEAN_ANGLE_DEG = (45.0, 170.0)
"""Interior angles of a clean polygon: no sharp spike, no near-collinear corner."""
CLEAN_MAX_ASPECT = 4.0
"""Long over short side of a clean polygon's smallest enclosing rectangle."""
CLEAN_MIN_EDGE_M = 5.0
"""Shortest edge of a clean polygon (also what lets `surveyed` space every edge 2-3 m)."""
SURVEY_SPACING_M = (2.0, 3.0)
"""Distance between consecutive surveyed points along the levee, before noise."""
SURVEY_SIGMA_M = (0.01, 0.02)
"""Per-field standard deviation of the survey noise, per axis."""
SURVEY_CLIP_SIGMA = 3.0
"""Survey noise is clipped at this many sigma per axis."""
SURVEY_DUPLICATE_SHARE = 1.0 / 3.0
"""Share of surveyed fields with some points logged twice."""
SURVEY_DUPLICATES = (1, 3)
"""Points logged twice in such a field (inclusive)."""
DENSE_VERTICES = (40, 400)
"""Vertices of a dense circle or ellipse (inclusive)."""
DENSE_RADIUS_M = (25.0, 60.0)
"""Semi-axes of a dense ellipse (a circle when they are equal)."""
DENSE_CIRCLE_SHARE = 0.5
"""Share of dense fields that are circles."""
KINK_OFFSET_M = (0.05, 0.5)
"""Distance of the inserted kink vertex outside its edge's midpoint."""
KINK_MIN_EDGE_M = 20.0
"""Shortest edge a kink is put on: its neighbouring angles grow by at most atan(0.5 / 10)."""
MAX_TRIES = 10_000
"""Rejection-sampling attempts per clean polygon before giving up (never reached in use)."""


@dataclass(frozen=True, eq=False)
class CorpusField:
    """One outline of the corpus, as it would be handed to `Field.from_vertices`."""

    name: str
    """`<kind>-<index>`, e.g. `clean-007`."""
    kind: str
    """One of `KINDS`."""
    vertices: np.ndarray
    """The ring (n, 2) as given to the planner, `map` metres, no closing vertex."""
    reference: np.ndarray
    """The true levee (m, 2): the clean polygon a surveyed ring was walked on; the outline
    itself for the other kinds. Convex, counter-clockwise."""
    source: str
    """Name of the clean polygon this outline derives from (its own name if none)."""
    noise_sigma_m: float = 0.0
    """Survey noise sigma (surveyed only)."""
    duplicates: int = 0
    """Points logged twice (surveyed only)."""
    kink_offset_m: float = 0.0
    """Distance of the kink vertex outside its edge's midpoint (kinked only)."""


def generate(count: int, *, seed: int = 0, kinds: Sequence[str] = KINDS) -> list[CorpusField]:
    """`count` fields of each of `kinds` (in `KINDS` order), reproducible from `seed`."""
    if count < 0:
        raise ConfigError(f"count must be >= 0, got {count}")
    unknown = sorted(set(kinds) - set(KINDS))
    if unknown:
        raise ConfigError(f"unknown corpus kind(s) {', '.join(unknown)}; use {', '.join(KINDS)}")
    streams = dict(
        zip(KINDS, (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4)),
            strict=True)
    )
    clean = [clean_polygon(streams["clean"]) for _ in range(count)]
    fields: list[CorpusField] = []
    for kind in KINDS:
        if kind not in kinds:
            continue
        rng = streams[kind]
        for i in range(count):
            name, source = f"{kind}-{i:03d}", f"clean-{i:03d}"
            if kind == "clean":
                fields.append(CorpusField(name, kind, clean[i], clean[i], name))
            elif kind == "surveyed":
                ring, sigma, dups = surveyed_ring(clean[i], rng)
                fields.append(CorpusField(name, kind, ring, clean[i], source, sigma, dups))
            elif kind == "dense":
                ring = dense_ring(rng)
                fields.append(CorpusField(name, kind, ring, ring, name))
            else:
                ring, offset = kinked_ring(clean[i], rng)
                fields.append(CorpusField(name, kind, ring, ring, source, kink_offset_m=offset))
    return fields


# --- the kinds -----------------------------------------------------------------------------


def clean_polygon(rng: np.random.Generator) -> np.ndarray:
    """A convex paddy outline (module docstring, `clean`), counter-clockwise (n, 2)."""
    lo, hi = CLEAN_AREA_M2
    n = int(rng.integers(CLEAN_CORNERS[0], CLEAN_CORNERS[1] + 1))
    area = math.exp(rng.uniform(math.log(lo), math.log(hi)))
    for _ in range(MAX_TRIES):
        # corners spread round an ellipse, jittered in angle and radius
        spacing = 2.0 * math.pi / n
        theta = np.sort(spacing * (np.arange(n) + rng.uniform(-0.35, 0.35, n)))
        stretch = rng.uniform(1.0, 3.0)
        radius = rng.uniform(0.85, 1.0, n)
        points = np.column_stack([stretch * radius * np.cos(theta), radius * np.sin(theta)])
        hull = orient(shapely.MultiPoint(points).convex_hull, sign=1.0)
        if len(hull.exterior.coords) - 1 != n:
            continue
        ring = _placed(np.asarray(hull.exterior.coords)[:-1], area, rng)
        if is_paddy_shaped(ring):
            return ring
    raise RuntimeError(f"no clean polygon in {MAX_TRIES} tries")  # pragma: no cover


def surveyed_ring(
    clean: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, float, int]:
    """The rover walk of `clean` (module docstring, `surveyed`): ring, sigma, duplicates."""
    sigma = float(rng.uniform(*SURVEY_SIGMA_M))
    true_points = []
    for a, b in zip(clean, np.roll(clean, -1, axis=0), strict=True):
        length = float(np.hypot(*(b - a)))
        # k steps of length / k in SURVEY_SPACING_M (an edge >= 4 m always has such a k)
        k_min = math.ceil(length / SURVEY_SPACING_M[1])
        k_max = math.floor(length / SURVEY_SPACING_M[0])
        k = int(rng.integers(k_min, k_max + 1))
        t = np.arange(k)[:, None] / k
        true_points.append(a + t * (b - a))
    truth = np.vstack(true_points)
    duplicates = 0
    if rng.uniform() < SURVEY_DUPLICATE_SHARE:
        duplicates = int(rng.integers(SURVEY_DUPLICATES[0], SURVEY_DUPLICATES[1] + 1))
    for _ in range(MAX_TRIES):
        ring, walked = truth + _noise(rng, sigma, len(truth)), truth
        for _ in range(duplicates):
            k = int(rng.integers(len(ring)))
            again = ring[k] if rng.uniform() < 0.5 else walked[k] + _noise(rng, sigma, 1)[0]
            ring = np.insert(ring, k + 1, again, axis=0)
            walked = np.insert(walked, k + 1, walked[k], axis=0)
        if Polygon(ring).is_valid:
            return ring, sigma, duplicates
    raise RuntimeError(f"no valid surveyed ring in {MAX_TRIES} tries")  # pragma: no cover


def dense_ring(rng: np.random.Generator) -> np.ndarray:
    """A circle or ellipse of many vertices (module docstring, `dense`)."""
    n = int(rng.integers(DENSE_VERTICES[0], DENSE_VERTICES[1] + 1))
    a = rng.uniform(*DENSE_RADIUS_M)
    b = a if rng.uniform() < DENSE_CIRCLE_SHARE else rng.uniform(*DENSE_RADIUS_M)
    phi = rng.uniform(0.0, 2.0 * math.pi / n) + 2.0 * math.pi * np.arange(n) / n
    ring = np.column_stack([a * np.cos(phi), b * np.sin(phi)])
    return _rotated(ring, rng.uniform(0.0, 2.0 * math.pi))


def kinked_ring(clean: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """`clean` with one vertex just outside an edge's midpoint: ring and offset (m)."""
    edges = np.roll(clean, -1, axis=0) - clean
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    candidates = np.flatnonzero(lengths >= KINK_MIN_EDGE_M)
    k = int(rng.choice(candidates))
    offset = float(rng.uniform(*KINK_OFFSET_M))
    outward = np.array([edges[k, 1], -edges[k, 0]]) / lengths[k]  # right of a CCW edge
    kink = clean[k] + 0.5 * edges[k] + offset * outward
    return np.insert(clean, k + 1, kink, axis=0), offset


# --- properties ----------------------------------------------------------------------------


def interior_angles_deg(ring: np.ndarray) -> np.ndarray:
    """Interior angle at each vertex of a counter-clockwise ring, degrees."""
    edges = np.roll(ring, -1, axis=0) - ring
    incoming = np.roll(edges, 1, axis=0)
    turn = np.arctan2(
        incoming[:, 0] * edges[:, 1] - incoming[:, 1] * edges[:, 0],
        np.einsum("ij,ij->i", incoming, edges),
    )
    return 180.0 - np.degrees(turn)


def aspect_ratio(ring: np.ndarray) -> float:
    """Long over short side of the smallest rectangle enclosing `ring`."""
    box = np.asarray(Polygon(ring).minimum_rotated_rectangle.exterior.coords)
    sides = np.hypot(*np.diff(box[:3], axis=0).T)
    return float(sides.max() / sides.min())


def is_paddy_shaped(ring: np.ndarray) -> bool:
    """The promises of a clean polygon: convex, angles, aspect, edges, area (docstring)."""
    angles = interior_angles_deg(ring)
    edges = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
    area = Polygon(ring).area
    return bool(
        Polygon(ring).is_valid
        and CLEAN_ANGLE_DEG[0] <= angles.min()
        and angles.max() <= CLEAN_ANGLE_DEG[1]
        and aspect_ratio(ring) <= CLEAN_MAX_ASPECT
        and edges.min() >= CLEAN_MIN_EDGE_M
        and edges.max() >= KINK_MIN_EDGE_M
        and CLEAN_AREA_M2[0] <= area <= CLEAN_AREA_M2[1]
    )


# --- helpers -------------------------------------------------------------------------------


def _placed(points: np.ndarray, area_m2: float, rng: np.random.Generator) -> np.ndarray:
    """`points` (CCW) scaled to `area_m2`, rotated at random, centroid at the origin."""
    polygon = Polygon(points)
    centred = points - np.asarray(polygon.centroid.coords[0])
    scaled = centred * math.sqrt(area_m2 / polygon.area)
    return _rotated(scaled, rng.uniform(0.0, 2.0 * math.pi))


def _rotated(points: np.ndarray, angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return points @ np.array([[c, s], [-s, c]])


def _noise(rng: np.random.Generator, sigma: float, n: int) -> np.ndarray:
    clip = SURVEY_CLIP_SIGMA * sigma
    return np.clip(rng.normal(0.0, sigma, (n, 2)), -clip, clip)
