# What the tracker asks of the tractor; the drivers (or the simulator) carry it out.

int8 FORWARD=1
int8 NEUTRAL=0
int8 REVERSE=-1

std_msgs/Header header         # stamp: time of the pose measurement this command answers
float64 steering_angle         # front wheel angle, rad, positive turns left (REP 103); NaN = hold
float64 speed                  # target speed magnitude, m/s; 0 = stop
float64 throttle               # hand-throttle position 0..1 for the throttle servo
int8 direction                 # FORWARD, NEUTRAL or REVERSE
bool hitch_down                # lower (true) / raise (false) the implement
bool wings_unfolded            # unfold (true) / fold (false) the harrow wings
bool safe_stop                 # the tracker is in its safe state: stop and hold steering
