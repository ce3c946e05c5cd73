# A complete route for one field operation, as the planner produced it.
std_msgs/Header header         # frame_id: map; stamp: when planned

string operation               # tillage | puddling
string pattern                 # headland turn pattern: X | C
string crs                     # projected CRS of the map frame ('' when unknown)
float64 origin_easting         # map origin in that CRS, m
float64 origin_northing
RouteWaypoint[] waypoints
RouteSummary summary
