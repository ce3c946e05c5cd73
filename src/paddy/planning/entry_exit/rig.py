"""Where the tractor and its implement may be on an entry or exit path (chapter 5, beyond
the dissertation): the implement centre in the search space, the outlines inside the levee
or in the entrance gap."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from paddy.field import Field
from paddy.geometry.frames import centre_from_rear_axle, place
from paddy.planning.entry_exit.config import EntryExitConfig
from paddy.planning.entry_exit.space import entrance_poses
from paddy.rig import body_points, rig_reach_m


class Rig:
    """Where the tractor and its implement may be on an entry or exit path (`map` frame).

    The implement centre must stay in the search space (the levee moved in by 0.5 w but on
    the entrance edge); the outlines of the tractor and of every implement on the hitch
    (`EntryExitConfig.rig`; `Tractor.outline`, `Implement.outline`, wings folded)
    `levee_margin_m` inside the levee, except that near the entrance they may pass through
    the **entrance gap**: a strip `entrance_gap_m` wide centred on the entrance,
    perpendicular to its edge, reaching one rig length out. The
    **entrance zone** is the set of poses whose implement centre lies within one rig length
    of the entrance; the reported body clearance leaves it out. Poses are rear-axle poses.
    """

    def __init__(self, field: Field, space: Polygon | MultiPolygon,
                 config: EntryExitConfig) -> None:
        self.offset_m = config.implement.offset_m
        self.space = space.buffer(1e-6)
        inward, _ = entrance_poses(field)
        self.entrance = inward.xy
        self.zone_m = rig_reach_m(config.tractor, *config.rig)
        into, along = inward.direction, np.array([inward.direction[1], -inward.direction[0]])
        half = 0.5 * config.entrance_gap_m
        gap = Polygon([self.entrance + sa * half * along + si * into
                       for sa, si in ((1, 0.5), (-1, 0.5), (-1, -self.zone_m),
                                      (1, -self.zone_m))])
        # 1 mm allowance: a coverage route may end with a corner exactly at its own margin
        inner = field.boundary.buffer(-max(config.levee_margin_m - 1e-3, 0.0),
                                      join_style="mitre")
        self.allowed = shapely.union(inner, gap).buffer(1e-6)
        self.levee = field.boundary.exterior
        self.inside = field.boundary
        for geom in (self.space, self.allowed, self.levee, self.inside):
            shapely.prepare(geom)
        self.corners = body_points(config.tractor, *config.rig)
        """Tractor and implement corners (4 + 4 per implement, 2) in the rear-axle body
        frame."""

    def implement_xy(self, poses: np.ndarray) -> np.ndarray:
        """Implement centres (n, 2) for rear-axle poses (n, 3)."""
        return np.column_stack(centre_from_rear_axle(*poses.T, self.offset_m))

    def outlines(self, poses: np.ndarray) -> np.ndarray:
        """Outline corners (n, k, 2) for rear-axle poses (n, 3), k = `len(corners)`."""
        return place(self.corners, poses)

    def free(self, poses: np.ndarray, *, body: bool) -> bool:
        """Implement centres in the search space and, with `body`, outlines allowed."""
        xy = self.implement_xy(poses)
        if not shapely.contains_xy(self.space, xy[:, 0], xy[:, 1]).all():
            return False
        if not body:
            return True
        corners = self.outlines(poses).reshape(-1, 2)
        return bool(shapely.contains_xy(self.allowed, corners[:, 0], corners[:, 1]).all())

    def outline_outside(self, poses: np.ndarray) -> np.ndarray:
        """Per pose (n,): some outline corner lies outside the levee and the entrance gap."""
        corners = self.outlines(poses)
        inside = shapely.contains_xy(self.allowed, corners[..., 0], corners[..., 1])
        return ~inside.all(axis=1)

    def in_zone(self, poses: np.ndarray) -> np.ndarray:
        """Per pose (n,): the implement centre lies in the entrance zone."""
        return np.hypot(*(self.implement_xy(poses) - self.entrance).T) < self.zone_m

    def clearance(self, poses: np.ndarray) -> float:
        """Smallest signed distance (m, negative outside) of the outlines to the levee over
        the poses outside the entrance zone (all poses when every one is inside it)."""
        keep = ~self.in_zone(poses)
        corners = self.outlines(poses[keep] if keep.any() else poses).reshape(-1, 2)
        dist = shapely.distance(self.levee, shapely.points(corners))
        inside = shapely.contains_xy(self.inside, corners[:, 0], corners[:, 1])
        return float(np.min(np.where(inside, dist, -dist)))
