# The graph on the tractor: planner, the drivers of the real devices (SBG Ellipse-D on a
# serial port, the EPS control board on CAN, the Dynamixel MX-106R throttle servo on RS-485),
# the command watchdog and the tracker, on the wall clock. Each driver starts in its safe
# state and waits to be enabled (`/<driver>/enable`, std_srvs/Trigger) before it acts.
# Bring the CAN interface up first: ip link set can0 type can bitrate 500000 restart-ms 100
#                                   ip link set up can0
# Here:               install/paddy_bringup/lib/paddy_bringup/launch paddy_bringup tractor.launch.yaml
# On a Jazzy install: ros2 launch paddy_bringup tractor.launch.yaml ellipse_port:=/dev/ttyS4
launch:
- arg: {name: machine_file, default: "$(find-pkg-share paddy_bringup)/config/machine.yaml"}
- arg: {name: ellipse_port, default: "/dev/ttyUSB0"}
- arg: {name: ellipse_baud, default: "115200"}
- arg: {name: throttle_port, default: "/dev/ttyUSB1"}
- arg: {name: can_interface, default: "socketcan"}
- arg: {name: can_channel, default: "can0"}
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
    pkg: paddy_drivers
    exec: ellipse
    name: ellipse
    param:
    - {from: "$(find-pkg-share paddy_drivers)/config/ellipse.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: port, value: "$(var ellipse_port)"}
    - {name: baud, value: "$(var ellipse_baud)"}

- node:
    pkg: paddy_drivers
    exec: eps
    name: eps
    param:
    - {from: "$(find-pkg-share paddy_drivers)/config/eps.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: can.interface, value: "$(var can_interface)"}
    - {name: can.channel, value: "$(var can_channel)"}

- node:
    pkg: paddy_drivers
    exec: throttle
    name: throttle
    param:
    - {from: "$(find-pkg-share paddy_drivers)/config/throttle.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: bus.port, value: "$(var throttle_port)"}

- node:
    pkg: paddy_drivers
    exec: cmd_watchdog
    name: cmd_watchdog
    param:
    - {from: "$(find-pkg-share paddy_drivers)/config/cmd_watchdog.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}

- node:
    pkg: paddy_tracker
    exec: tracker
    name: tracker
    param:
    - {from: "$(find-pkg-share paddy_tracker)/config/tracker.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}

- node:
    pkg: paddy_bag
    exec: recorder
    name: recorder
    if: "$(var record)"
    param:
    - {from: "$(find-pkg-share paddy_bag)/config/recorder.yaml"}
    - {name: bag, value: "$(var bag)"}
