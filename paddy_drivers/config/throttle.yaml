# throttle: the hand-throttle servo (Dynamixel MX-106R on RS-485, DEVICES.md 3).
# The throttle travel (idle and full positions) comes from the machine description.
throttle:
  ros__parameters:
    bus:
      port: /dev/ttyUSB0        # RS-485 adapter (better: its /dev/serial/by-id/ name)
      baud_bps: 57600           # factory default in both protocols
      servo_id: 1               # factory default
      protocol: 1               # 1 = as shipped (model 320); 2 = MX-106(2.0) firmware (321)
      reply_timeout_ms: 10.0    # wait for a reply beyond its transmission time
    retry_s: 1.0                # while down, reopen the servo this often
    lost_after: 3               # failed exchanges in a row before the servo counts as lost
    bus_watchdog_ms: 200        # Protocol 2.0: the servo stops by itself after this silence
    watchdog:
      timeout_s: 0.25           # no fresh cmd_safe for this long -> idle, latched
      rate_hz: 20.0             # goal writes (and reads) per second
