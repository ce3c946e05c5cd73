# cmd_watchdog: the actuator side's guard against stale vehicle commands.
cmd_watchdog:
  ros__parameters:
    timeout_s: 0.25   # a command older than this is stale -> safe state
    rate_hz: 20.0     # cmd_safe publishing rate
