"""Georeference: the link between the local `map` frame and the earth.

The planner works in a local metric frame (ENU, metres) whose origin is an offset inside a
projected CRS: the field's transverse Mercator coordinates for the dissertation's TM files,
or a transverse Mercator centred on the field for WGS84 GeoJSON input. Small local numbers
keep float32 consumers (plots, some message fields) precise.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from pyproj import CRS, Transformer

from paddy.errors import FieldError


@dataclass(frozen=True)
class Georeference:
    """`local = projected - origin`; `crs` is the projected CRS, or None when unknown."""

    origin_e: float
    """Easting of the local origin in the projected CRS, metres."""
    origin_n: float
    """Northing of the local origin in the projected CRS, metres."""
    crs: str | None = None
    """Projected CRS (e.g. 'EPSG:5186' or a PROJ string); None: lat/lon cannot be given.
    A geographic (degrees) or geocentric CRS is refused (`projected_crs`)."""

    lonlat_input: bool = False
    """The field was given in WGS84 lon/lat (GeoJSON): messages quote lon/lat."""

    def __post_init__(self) -> None:
        if self.crs is not None:
            projected_crs(self.crs)

    @classmethod
    def centred_on(cls, lon: float, lat: float) -> Georeference:
        """A transverse Mercator frame tangent at (lon, lat): east/north metres, scale 1."""
        proj = f"+proj=tmerc +lat_0={lat:.9f} +lon_0={lon:.9f} +k=1 +x_0=0 +y_0=0 +ellps=WGS84"
        return cls(0.0, 0.0, proj, lonlat_input=True)

    @cached_property
    def _to_wgs84(self) -> Transformer:
        if self.crs is None:
            raise FieldError("the field has no CRS, so lat/lon cannot be computed")
        try:
            return Transformer.from_crs(projected_crs(self.crs), "EPSG:4326", always_xy=True)
        except FieldError:
            raise
        except Exception as exc:  # pyproj raises CRSError and ProjError
            raise FieldError(f"unusable CRS {self.crs!r}: {exc}") from exc

    @property
    def has_crs(self) -> bool:
        return self.crs is not None

    def describe(self, xy: np.ndarray) -> str:
        """A local point (x, y) as the user gave it: 'lon/lat (..)' for a WGS84 field,
        'E/N (..)' in the projected CRS otherwise."""
        if self.lonlat_input:
            lon, lat = self.to_lonlat(np.asarray(xy, dtype=float).reshape(1, 2))
            return f"lon/lat ({float(lon[0]):.7f}, {float(lat[0]):.7f})"
        e, n = self.to_projected(np.asarray(xy, dtype=float))
        return f"E/N ({e:.2f}, {n:.2f})"

    def to_projected(self, xy: np.ndarray) -> np.ndarray:
        """Local (n, 2) -> projected CRS coordinates (n, 2)."""
        return np.asarray(xy, dtype=float) + np.array([self.origin_e, self.origin_n])

    def to_local(self, en: np.ndarray) -> np.ndarray:
        """Projected CRS coordinates (n, 2) -> local (n, 2)."""
        return np.asarray(en, dtype=float) - np.array([self.origin_e, self.origin_n])

    def to_lonlat(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Local (n, 2) -> (lon, lat) arrays in degrees (WGS84)."""
        en = self.to_projected(xy)
        lon, lat = self._to_wgs84.transform(en[:, 0], en[:, 1])
        return np.asarray(lon), np.asarray(lat)

    def point_to_lonlat(self, x: float, y: float) -> tuple[float, float]:
        """`to_lonlat` of one local point (x, y), m -> (lon, lat), degrees: the same
        transformation without the arrays (a GNSS fix per sample)."""
        return self._to_wgs84.transform(x + self.origin_e, y + self.origin_n)

    def from_lonlat(self, lon: np.ndarray, lat: np.ndarray) -> np.ndarray:
        """(lon, lat) in degrees -> local (n, 2)."""
        e, n = self._to_wgs84.transform(
            np.asarray(lon, dtype=float), np.asarray(lat, dtype=float), direction="INVERSE"
        )
        return self.to_local(np.column_stack([e, n]))


def projected_crs(name: str) -> CRS:
    """The CRS `name` (an EPSG code, WKT or PROJ string), refused with a FieldError when
    pyproj cannot read it or when it is not in metres on a map: a geographic CRS such as
    EPSG:4326 takes lon/lat degrees, which the local metric frame cannot be offset from."""
    try:
        crs = CRS.from_user_input(name)
    except Exception as exc:  # pyproj.exceptions.CRSError
        raise FieldError(f"unusable CRS {name!r}: {exc}") from exc
    if crs.is_geographic or crs.is_geocentric:
        kind = "geographic (lon/lat degrees)" if crs.is_geographic else "geocentric"
        raise FieldError(
            f"CRS {name!r} ({crs.name}) is {kind}: a projected text field is in metres, so "
            "give its projected CRS (e.g. EPSG:5186), or give a WGS84 field as GeoJSON"
        )
    return crs


def output_frame(georef: Georeference | None) -> dict:
    """The frame the files of a command are written in (route.csv, trajectory.csv), as
    summary.json and metrics.json record it: `coordinates` 'projected' (x = local x +
    `local_origin_e`, y = local y + `local_origin_n`, metres in `crs`, None when the field
    gave none) or 'local' (the `map` frame of a route given without its field: origin and CRS
    unknown)."""
    if georef is None:
        return {"coordinates": "local", "crs": None, "local_origin_e": None,
                "local_origin_n": None}
    return {"coordinates": "projected", "crs": georef.crs, "local_origin_e": georef.origin_e,
            "local_origin_n": georef.origin_n}
