# One waypoint of a route (one RDDF row, dissertation Tables 6 and 13).
# The position is the implement centre, the point the tracker controls.

# Segment kinds: what the stretch of route ending at this waypoint is for.
uint8 INNER_TRACK=0
uint8 HEADLAND_TURN=1
uint8 HEADLAND_PASS=2
uint8 CORNER_TURN=3
uint8 CONNECTION=4
uint8 ENTRY=5
uint8 EXIT=6

geometry_msgs/Point position   # implement centre in the route's frame (map), m; z = 0
float64 heading                # tractor body yaw here, rad, ENU (0 = east, CCW positive)
float64 latitude               # deg WGS84 of the implement centre; NaN when not georeferenced
float64 longitude              # deg WGS84; NaN when not georeferenced
float64 lbo                    # limit of boundary offset: switch waypoint within this, m
float64 speed                  # target speed magnitude, m/s
bool hitch_down                # implement lowered (working)
bool wings_unfolded            # harrow wings unfolded
bool reverse                   # the segment ending here is driven in reverse
uint8 segment                  # one of the segment kinds above
