"""Bags: rosbag2 folders with MCAP storage, written by the recorder (`paddy.bag.writer`),
read back without ROS (`paddy.bag.reader`), rebuilt after a crash (`paddy.bag.recover`).
Needs the `bag` extra (rosbags, mcap)."""
