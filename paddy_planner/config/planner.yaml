# planner: defaults for request fields left 0/NaN/empty (dissertation chapters 3-5). The
# tractor and implement geometry is the machine's (machine_file).
planner:
  ros__parameters:
    operation: tillage          # tillage | puddling
    pattern: C                  # X | C headland turns (tillage)
    implement: ""               # '': the operation's (tillage: rotary, puddling: harrow)
    overlap_init_m: 0.1
    overlap_min_m: 0.07
    work_speed_mps: 1.1111      # 4 km/h
    turn_speed_mps: 0.5556      # 2 km/h
    lbo_m: 0.1
    # the node's own limits (PlannerLimits)
    plan_time_budget_s: 60.0    # longest one plan may take; then "planning exceeded its time budget"
    max_parallel_plans: 2       # plans at once, one worker process each (read only)
