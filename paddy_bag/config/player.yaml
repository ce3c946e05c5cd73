# player: replays a bag onto the graph (paddy.bag.playback.PlayerConfig).
player:
  ros__parameters:
    bag: ""                  # the bag's folder (required)
    # topics: [/a, /b]       # topics to replay (default: all of the bag's)
    rate: 1.0                # times real time, 0.01 .. 1000
    clock: false             # publish /clock from the bag's log times (for use_sim_time)
    clock_hz: 40.0           # /clock rate, 1 .. 1000 Hz (wall clock)
    start_delay_s: 0.0       # before the first message, 0 .. 3600 s, for subscribers to connect
    progress_period_s: 5.0   # progress line period, 0.1 .. 3600 s
