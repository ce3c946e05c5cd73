# The Paddy graph against the simulator: planner, simulator, command watchdog, tracker, all
# given the one machine description (config/machine.yaml, the core's paddy/data/machine.yaml).
# Here:               install/paddy_bringup/lib/paddy_bringup/launch paddy_bringup sim.launch.yaml
# On a Jazzy install: ros2 launch paddy_bringup sim.launch.yaml rate_factor:=10.0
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
    # wall time: the planner takes no part in the simulated loop, and /clock would wake it
    # 20 times per simulated second for nothing

- node:
    pkg: paddy_sim
    exec: simulator
    name: simulator
    param:
    - {from: "$(find-pkg-share paddy_sim)/config/simulator.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: rate_factor, value: "$(var rate_factor)"}
    - {name: publish_clock, value: "$(var use_sim_time)"}
    - {name: soil, value: "$(var soil)"}
    - {name: seed, value: "$(var seed)"}
    - {name: lockstep, value: "$(var use_sim_time)"}
    remap:
    - {from: cmd, to: cmd_safe}

- node:
    pkg: paddy_drivers
    exec: cmd_watchdog
    name: cmd_watchdog
    param:
    - {from: "$(find-pkg-share paddy_drivers)/config/cmd_watchdog.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: use_sim_time, value: "$(var use_sim_time)"}

- node:
    pkg: paddy_tracker
    exec: tracker
    name: tracker
    param:
    - {from: "$(find-pkg-share paddy_tracker)/config/tracker.yaml"}
    - {name: machine_file, value: "$(var machine_file)"}
    - {name: use_sim_time, value: "$(var use_sim_time)"}

- node:
    pkg: paddy_bag
    exec: recorder
    name: recorder
    if: "$(var record)"
    param:
    - {from: "$(find-pkg-share paddy_bag)/config/recorder.yaml"}
    - {name: bag, value: "$(var bag)"}
    - {name: use_sim_time, value: "$(var use_sim_time)"}  # messages logged at their simulated time
