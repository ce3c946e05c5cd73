# eps: the electric power steering on CAN (EPS control board, 500 kbit/s).
eps:
  ros__parameters:
    can.interface: socketcan   # hil: virtual (one process) or udp_multicast (processes)
    can.channel: can0
    can.bitrate_bps: -1        # -1: the machine's eps.can_bitrate_bps (socketcan: set by ip link)
    can.udp_port: -1           # udp_multicast only; -1: python-can's 43113
    can.retry_s: 1.0           # reopen a failed bus this often
    eps.dbc_file: ""           # "": the packaged paddy/data/eps.dbc
    eps.command_id: -1         # -1: the DBC's EPS_CMD id (0x310)
    eps.status_id: -1          # -1: the DBC's EPS_STATUS id (0x311)
    eps.status_rate_hz: 50.0   # the board's EPS_STATUS rate
    eps.status_timeout_periods: 3.0  # status older than this many periods: stale
    eps.safe_state: hold       # hold (keep the last angle) or release (driver steers)
    eps.sensor_min_v: 0.1      # wheel-angle sensor plausible range
    eps.sensor_max_v: 4.9
    watchdog.timeout_s: 0.25   # no fresh cmd_safe for this long: safe state, latched
    watchdog.rate_hz: 20.0     # EPS_CMD sending rate (and one on each cmd_safe)
