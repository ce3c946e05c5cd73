# ellipse: the SBG Ellipse-D GNSS/INS on a serial port (sbgECom binary protocol).
ellipse:
  ros__parameters:
    port: /dev/ttyUSB0        # the Ellipse's PORT A (MXE-5501 COM port or USB adapter)
    baud: 115200              # 8N1; the Ellipse's default (sbgCenter may have set 921600)
    retry_s: 1.0              # reopen a vanished port this often
    frame_timeout_s: 0.45     # a frame left incomplete this long is dropped as truncated
    stale_s: 0.5              # attitude / IMU / GNSS fix older than this is not used
    configure_outputs: true   # send OUTPUT_CONF for the logs read here on each connect
    output_port: A
    nav_rate_hz: 20.0         # EKF_NAV, EKF_QUAT, EKF_EULER (SPEC: navigation at 20 Hz)
    imu_rate_hz: 20.0         # IMU_SHORT
    crs: ""                   # map frame until a route gives it ("" = wait for the route)
    origin_easting: 0.0
    origin_northing: 0.0
    time_reference: ros       # stamps: ros (reception) or ins_utc (the epoch's UTC from the INS)
    map_frame: map
    fix_frame: gnss
