# The machine every Paddy component is given: the dissertation's test platform, a TYM TX853
# tractor with its implements, steering and sensors (SPEC "The machine and its parameters";
# shared/notes/DEVICES.md sec. 1). Lengths in metres, angles in degrees, times in seconds.
# Loaded by `paddy.machine.load_machine`; paddy_bringup/config/machine.yaml is this file.
name: TYM TX853
tractor:
  wheelbase_m: 2.2            # rear to front axle
  min_turn_radius_m: 4.0      # R, smallest radius of the rear-axle path
  max_steer_deg: 35.0         # front-wheel steering limit, either side
  length_m: 3.7               # body outline
  width_m: 2.0
  rear_overhang_m: 0.8        # rear-axle centre back to the rear of the body
  mass_kg: 3421.0
hitch_delay_s: 1.0            # hitch command to the implement being up/down
wings_delay_s: 3.0            # wings command to the wings being folded/unfolded
implements:                   # on the three-point hitch; working centre behind the rear axle
  rotary:                     # rotary cultivator (tillage, chapter 3; puddling pass)
    width_m: 2.2
    offset_m: 1.6
    depth_m: 0.9
  harrow:                     # paddy drive harrow (leveling, chapter 4)
    width_m: 2.4              # wings folded
    wings_width_m: 5.64       # wings unfolded
    offset_m: 1.7
    depth_m: 0.9
eps:                          # electric power steering (Unmanned Solution Co.)
  steer_rate_deg_s: 40.0      # slew rate of the front-wheel angle
  can_bitrate_bps: 500000     # control board CAN
wheel_angle_sensor:           # ComeSys, analog, at the front kingpin centre (sign UNKNOWN)
  volts: [0.0, 2.5]
  angles_deg: [100.0, 0.0]
throttle:                     # hand throttle on a Dynamixel MX-106R through a steel cable
  idle_deg: 90.0              # servo position at idle (UNKNOWN on the TX853: calibrate)
  full_deg: 210.0             # servo position at full throttle (UNKNOWN: calibrate)
  full_speed_kmh: 8.0         # ground speed at full throttle in the working gear
ins:                          # SBG Ellipse-D on the roof canopy
  lever_arm_m: [0.3, 0.0, 2.71]  # from the rear-axle centre on the ground (x UNKNOWN: measure)
