# simulator: kinematic-slip TX853 and Ellipse-D GNSS/INS (paddy.sim).
simulator:
  ros__parameters:
    rate_factor: 1.0        # simulated seconds per wall-clock second
    publish_clock: false    # true: publish /clock; the other nodes then use_sim_time
    soil: wet               # dry | wet | flooded
    seed: 0
    start_at_route: true    # place the tractor at each new route's first waypoint
    gnss:
      rate_hz: 20.0
      position_noise_m: 0.015   # RTK, per axis, 1 sigma
      heading_noise_rad: 0.001745  # 0.1 deg
      latency_s: 0.02
