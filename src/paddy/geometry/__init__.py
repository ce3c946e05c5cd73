"""The neutral geometry kernel: plain numbers and arrays in and out, no other `paddy` module.

`frames`: poses, the one placement of body-frame points (`place`), pose transforms, the
rear-axle <-> implement-centre conversion, angle wrap. `clearance`: a convex levee as
half-planes and the signed clearance of points and outlines. `arcs`: circumradii and the
sharp-turn excess of sampled paths. What needs the machine or a route (the rig outline, its
reach, poses along a route) is `paddy.rig`, built on these.
"""
