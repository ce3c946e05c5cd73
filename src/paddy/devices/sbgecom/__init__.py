"""sbgECom, the binary protocol of the SBG Ellipse-D GNSS/INS (DEVICES.md sec. 2).

`frame`: the frame (sec. 2.2), its CRC and a streaming decoder; `logs`: the output logs read
by minimum length (secs. 2.3-2.4); `commands`: the configuration commands and their ACK
(sec. 2.5); `stream`: bytes to logs with every rejection counted; `navigation`: the logs as
one navigation solution in ROS conventions (REP 103/105, the field's `map` frame).
"""
