# tracker: pure pursuit on the extended kinematic bicycle (dissertation eq. 5.2) with the
# sideslip observer (eqs. 5.3-5.5), controlling the implement centre. Tractor, implement and
# hitch delays are the machine's (machine_file, paddy_bringup/config/machine.yaml).
tracker:
  ros__parameters:
    gain_p: 0.8             # K_P of eq. 5.2
    gain_d: 0.3             # K_D of eq. 5.2
    lookahead_m: 5.0        # fixed look-ahead from the implement centre, forward
    reverse_lookahead_m: 3.0  # the same when reversing
    pose_timeout_s: 0.3     # older pose -> SAFE_STOP
    require_rtk: true       # no RTK fix -> SAFE_STOP
    max_lateral_error_m: 2.5
    safe_hitch: hold        # hold | raise | lower in the safe state
    implement: rotary       # the machine's implement the routes follow (read only)
