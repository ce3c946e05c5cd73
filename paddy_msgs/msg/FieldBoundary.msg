# A walled paddy field: its levee as a polygon and its single entrance.

uint8 FRAME_MAP=0              # vertices are x/y in metres in header.frame_id (map)
uint8 FRAME_WGS84=1            # vertices are x = longitude, y = latitude in degrees

std_msgs/Header header
string name
uint8 frame
geometry_msgs/Point[] vertices # levee, in order (either orientation), no closing vertex
bool has_entrance
geometry_msgs/Point entrance   # on the levee, same frame as the vertices
string crs                     # FRAME_MAP only: projected CRS the map frame is offset in
float64 origin_easting         # FRAME_MAP only: map origin in that CRS, m
float64 origin_northing
