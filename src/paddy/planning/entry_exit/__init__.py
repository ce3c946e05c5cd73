r"""Entry-exit planner: entrance -> start of the work route, end of it -> entrance (chapter 5).

Three stages, as in Figure 49 of the dissertation, and a fourth that makes the path drivable,
each in its module (ENU `map` frame, metres):

1. **Search space** (`space`, Figure 50): the levee moved in by half the implement width on
   every edge except the entrance edge, laid on a square grid (`grid`, eq. 4.1) whose cells
   are free only where their whole square lies in it.
2. **U-shaped virtual obstacles** (`u_obstacles`, Figure 51) at the start and at the goal,
   so that A* has to leave the start and reach the goal along the required heading.
3. **A\*** (`grid`, eq. 4.2, f = g + h + o), then **LOPS** and **CNS** (`smoothing`); the
   buffer tracks are then written exactly. The result is the **guide polyline**.
4. **Drivable path** (`drivable`, beyond the dissertation, whose polyline turns on the spot
   at its nodes): Dubins words of radius R for the rear axle through via poses of the
   guide, every sample keeping the implement centre in the search space and the tractor
   and implement outlines where `rig` allows them (inside the levee or the entrance gap).

`planner` composes the stages (`plan_path`, `entry_path`, `exit_path`) and joins both paths
to a coverage route (`complete_route`); `checks.check_entry_exit` checks a route's entry and
exit parts; `config` holds the settings (`EntryExitConfig`) and the pose (`Pose2D`).
"""
