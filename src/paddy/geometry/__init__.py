"""The neutral geometry kernel: plain arrays in, plain arrays out, no other `paddy` module.

`frames`: poses and the one placement of body-frame points; the rear-axle <-> implement-centre
conversion. `clearance`: a convex levee as half-planes and the signed clearance of points and
outlines. `arcs`: radii and the sharp-turn excess of sampled paths. What needs the machine or
a route (the rig outline, its reach, poses along a route) is `paddy.rig`, built on these.
"""
