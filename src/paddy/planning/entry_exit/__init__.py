r"""Entry-exit planner: entrance -> start of the work route, end of it -> entrance (chapter 5).

Three stages, as in Figure 49 of the dissertation, and a fourth that makes the path drivable:

1. **Search space** (Figure 50, eq. 4.1): the levee moved in by half the implement width on
   every edge except the entrance edge (kept, so that the path can reach the entrance), laid
   on a square grid of `grid_m` over the field's bounding box (ENU `map` frame, axis-aligned,
   as the dissertation grids the east-aligned box). A cell is free only when the whole cell
   square lies in the search space, so any polyline through free cells keeps the implement
   0.5 w off the levee; every other cell has the prohibitive cost (it is never entered).
   `keep_entrance_edge=False` (beyond the dissertation) moves the entrance edge in too and
   keeps only a gate one implement wide at the entrance, so no path runs along that levee.
2. **U-shaped virtual obstacles** (Figure 51) at the start and at the goal, so that A* has to
   leave the start and reach the goal along the required heading. Our reading of the missing
   figure, for a pose E with heading u and buffer track E -> M of the look-ahead length
   (M = E + L u at the start, M = E - L u at the goal):

   * a **buffer-track corridor** E -> M, 1.5 cells either side of the axis, walled on both
     sides and closed behind E: the path can only enter or leave it at its mouth M;
   * two **turning circles** of the minimum turning radius R tangent to the corridor at M
     (centres M +- (R + half corridor) n), polygons through arc points every 45 deg: a tractor
     reaching M with heading u must have come round one of them, so A*'s shortest path hugs
     their arcs, a curve of about radius R.

   Either end can go without its U (`u_at_start` / `u_at_goal`); a work route that starts
   or ends close to the levee often leaves no room for one (`TooNarrowError`).
3. **A\*** (eq. 4.2, f = g + h + o) 8-connected with move costs 10 / 14, diagonal-distance
   heuristic; o is 0 on free cells and prohibitive elsewhere, so blocked cells are closed
   from the start. Then **LOPS** (drop B while the straight A-C stays in free cells; A-C is
   never longer than A-B-C by the triangle inequality, so only the line of sight is tested)
   and **CNS** (drop collinear nodes). LOPS is applied to every node: because the U obstacles
   are blocked cells, a shortcut cannot cut their arcs (the dissertation kept turning-zone
   nodes out of LOPS instead). The buffer tracks are then written exactly: S -> M at the start
   and M -> G at the goal. The result is the **guide polyline**.
4. **Drivable path** (beyond the dissertation, whose polyline turns on the spot at its
   nodes): the rear axle, `Implement.offset_m` ahead of the implement centre, drives Dubins
   words (arcs of radius exactly R, straights) from the start to the goal through via
   poses taken from the guide every 2 m (`drive`), leaving and reaching the ends along
   their yaws for one look-ahead length, so the implement, a rigid point behind the axle
   on the body yaw, moves along the required heading there. Every sample (<= 0.25 m) keeps
   the implement centre in the search space and the tractor and implement outlines inside
   the levee, or in the entrance gap near the entrance (`Rig`). A work end with no room to
   drive forward (a last headland pass that ends with the tractor's front at the levee) is
   left, or reached, with a straight reverse along its yaw. A work start on a line close to
   the levee (the outermost headland pass, 1.2-1.25 m off it) is reached by overshooting:
   a wide arc (6-16 R) onto the line ahead of the start, whose front-corner swing is a few
   centimetres where a radius-R turn onto the line swings 0.8 m, then the straight reverse
   back onto the start. Body clearance is thus checked
   on the real poses instead of growing the search space's inset: the guide only proposes
   vias, and a word whose body crosses the levee is never taken while another exists.

Waypoints are implement-centre positions with hitch up, kind ENTRY or EXIT, heading the
body yaw (the rear axle's direction of travel; `reverse` on a reverse), one per 0.25 m on
arcs and at the ends of each straight. Turning speed on arcs, buffer tracks and reverses,
transit speed on the straights. `check_entry_exit` checks a route's entry and exit parts.

Modules, in the order of the stages: `config` (settings, poses), `space` (the search space
and the entrance), `grid` (the grid and A*), `u_obstacles`, `smoothing` (LOPS, CNS), `rig`
(where the outlines may be), `drivable` (Dubins words through the guide's vias), `checks`
(`check_entry_exit`) and `planner` (`plan_path`, `entry_path`, `exit_path`,
`complete_route`).
"""
