# The path tracker's state and errors, measured at the implement centre.

uint8 IDLE=0                   # no route loaded
uint8 READY=1                  # route loaded, waiting for the start command
uint8 FOLLOWING=2
uint8 SAFE_STOP=3              # stopped for a safety reason (see reason); resume explicitly
uint8 FINISHED=4               # end of route reached

std_msgs/Header header
uint8 state
string reason                  # why the tracker is in SAFE_STOP (e.g. 'pose stale 0.52 s')
float64 lateral_error          # m, right of the travel direction positive (eq. 3.9)
float64 heading_error          # rad (eq. 3.10)
float64 lookahead              # look-ahead distance in use, m
uint32 waypoint_index          # index of the current target waypoint
uint32 waypoint_count
uint8 segment                  # RouteWaypoint segment kind of the current waypoint
float64 sideslip_front         # observed front sideslip angle, rad (eqs. 5.3-5.5)
float64 sideslip_rear          # observed rear sideslip angle, rad
