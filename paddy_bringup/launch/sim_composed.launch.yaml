# The graph of sim.launch.yaml with its lockstep loop composed: the planner as a process of
# its own (it spins a multi-threaded executor), the simulator, command watchdog and tracker,
# with the names, parameters and remaps sim.launch.yaml gives them, as three nodes of one
# process (paddy_bringup's container, one executor; their messages still go through the rmw);
# with record:=true the recorder as a process of its own, on the other core (composed, its
# callbacks would lengthen each lockstep period: 15.8x against 19.7x real time, measured).
# Here:               install/paddy_bringup/lib/paddy_bringup/launch paddy_bringup sim_composed.launch.yaml
# On a Jazzy install: ros2 launch paddy_bringup sim_composed.launch.yaml rate_factor:=10.0
launch:
- arg: {name: rate_factor, default: "1.0"}
- arg: {name: use_sim_time, default: "true"}
- arg: {name: soil, default: "wet"}
- arg: {name: seed, default: "0"}
- arg: {name: machine_file, default: "$(find-pkg-share paddy_bringup)/config/machine.yaml"}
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
    pkg: paddy_bringup
    exec: container
    name: lockstep
    args: >-
      $(find-pkg-share paddy_bringup)/launch/sim.launch.yaml
      rate_factor:=$(var rate_factor) use_sim_time:=$(var use_sim_time) soil:=$(var soil)
      seed:=$(var seed) machine_file:=$(var machine_file)
      --nodes simulator cmd_watchdog tracker

- node:
    pkg: paddy_bag
    exec: recorder
    name: recorder
    if: "$(var record)"
    param:
    - {from: "$(find-pkg-share paddy_bag)/config/recorder.yaml"}
    - {name: bag, value: "$(var bag)"}
    - {name: use_sim_time, value: "$(var use_sim_time)"}  # logged at their simulated time
