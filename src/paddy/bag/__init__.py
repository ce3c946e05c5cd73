"""Bags: rosbag2 folders with MCAP storage, as `ros2 bag record -s mcap` writes them.

`writer` writes one (the recorder's), `types` gives each message type's definition and hash,
`reader` reads one without ROS (rosbags), `recover` rebuilds one cut off by a crash,
`recording` and `playback` are the recorder's and the player's rules, `run` reads a field
run from a bag as `paddy simulate`'s `SimResult`, `report` writes `paddy report`'s files.
Needs the `bag` extra (rosbags, mcap)."""
