# Hardware in the loop: the graph with its real drivers (ellipse, eps, throttle) talking, in
# the devices' own bytes, to emulated devices around the simulated tractor (`paddy.sim.hil`):
# an Ellipse-D and an MX-106R on pseudo-terminals, the EPS board on a CAN bus between
# processes (python-can udp_multicast). Everything runs in lockstep on simulated time.
# Here:               install/paddy_bringup/lib/paddy_bringup/launch paddy_bringup hil.launch.yaml
# On a Jazzy install: ros2 launch paddy_bringup hil.launch.yaml rate_factor:=10.0
launch:
- arg: {name: rate_factor, default: "1.0"}
- arg: {name: soil, default: "wet"}
- arg: {name: seed, default: "0"}
- arg: {name: machine_file, default: "$(find-pkg-share paddy_bringup)/config/machine.yaml"}
- arg: {name: device_dir, default: "/tmp/paddy-hil"}
- arg: {name: can_group, default: "239.74.163.2"}
- arg: {name: can_udp_port, default: "43113"}
- arg: {name: crs, default: "EPSG:5186"}  # the map frame until a route gives one
- arg: {name: origin_easting, default: "200000.0"}
- arg: {name: origin_northing, default: "600000.0"}
- arg: {name: record, default: "false"}  # record every topic to a bag (paddy_bag recorder)
- arg: {name: bag, default: ""}  # the bag's folder; "": rosbag2_YYYY_MM_DD-HH_MM_SS

- node:
    pkg: paddy_planner
    exec: planner
    name: planner
    param:
    - {from: "$(find-pkg-share paddy_planner)/config/planner.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}

- node:
    pkg: paddy_sim
    exec: simulator
    name: simulator
    param:
    - {from: "$(find-pkg-share paddy_sim)/config/simulator.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: rate_factor, value: "$(var rate_factor)"}
    - {name: publish_clock, value: "true"}
    - {name: lockstep, value: "true"}
    - {name: soil, value: "$(var soil)"}
    - {name: seed, value: "$(var seed)"}
    - {name: devices, value: "true"}
    - {name: hil.ellipse_port, value: "$(var device_dir)/ellipse"}
    - {name: hil.servo_port, value: "$(var device_dir)/throttle"}
    - {name: hil.can.interface, value: "udp_multicast"}
    - {name: hil.can.channel, value: "$(var can_group)"}
    - {name: hil.can.udp_port, value: "$(var can_udp_port)"}
    - {name: hil.crs, value: "$(var crs)"}
    - {name: hil.origin_easting, value: "$(var origin_easting)"}
    - {name: hil.origin_northing, value: "$(var origin_northing)"}
    remap:
    - {from: cmd, to: cmd_safe}

- node:
    pkg: paddy_drivers
    exec: ellipse
    name: ellipse
    param:
    - {from: "$(find-pkg-share paddy_drivers)/config/ellipse.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: use_sim_time, value: "true"}
    - {name: port, value: "$(var device_dir)/ellipse"}
    - {name: time_reference, value: "ins_utc"}  # the emulated UTC is the simulated clock
    - {name: crs, value: "$(var crs)"}
    - {name: origin_easting, value: "$(var origin_easting)"}
    - {name: origin_northing, value: "$(var origin_northing)"}

- node:
    pkg: paddy_drivers
    exec: eps
    name: eps
    param:
    - {from: "$(find-pkg-share paddy_drivers)/config/eps.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: use_sim_time, value: "true"}
    - {name: can.interface, value: "udp_multicast"}
    - {name: can.channel, value: "$(var can_group)"}
    - {name: can.udp_port, value: "$(var can_udp_port)"}
    # the emulated board reports once per simulated period, in a burst, and the driver may
    # see it before or after that period's /clock: allow some periods
    - {name: eps.status_timeout_periods, value: "10.0"}

- node:
    pkg: paddy_drivers
    exec: throttle
    name: throttle
    param:
    - {from: "$(find-pkg-share paddy_drivers)/config/throttle.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: use_sim_time, value: "true"}
    - {name: bus.port, value: "$(var device_dir)/throttle"}
    # the emulated servo answers from the simulator's process, which shares the CPU with
    # the graph: a reply may come later than a real servo's
    - {name: bus.reply_timeout_ms, value: "200.0"}

- node:
    pkg: paddy_drivers
    exec: cmd_watchdog
    name: cmd_watchdog
    param:
    - {from: "$(find-pkg-share paddy_drivers)/config/cmd_watchdog.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: use_sim_time, value: "true"}

- node:
    pkg: paddy_tracker
    exec: tracker
    name: tracker
    param:
    - {from: "$(find-pkg-share paddy_tracker)/config/tracker.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: use_sim_time, value: "true"}

- node:
    pkg: paddy_bag
    exec: recorder
    name: recorder
    if: "$(var record)"
    param:
    - {from: "$(find-pkg-share paddy_bag)/config/recorder.yaml"}
    - {name: bag, value: "$(var bag)"}
    - {name: use_sim_time, value: "true"}  # messages logged at their simulated time
