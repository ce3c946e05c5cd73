# recorder: records the graph to a rosbag2 bag with MCAP storage (paddy.bag.recording.RecorderConfig).
recorder:
  ros__parameters:
    # topics: [/a, /b]       # topics to record (default: all, including those that appear later)
    exclude: ""              # regular expression: topics in whose name it is found are left out
    bag: ""                  # output folder (must not exist); "": rosbag2_YYYY_MM_DD-HH_MM_SS
    split_size_mb: 0.0       # new file after this many MiB, 0 .. 1e6 (0: never)
    split_duration_s: 0.0    # new file after this long (log time), 0 .. 1e6 s (0: never)
    chunk_kb: 1024           # chunk size, 1 .. 1048576 KiB: a crash loses at most one chunk
    chunk_s: 1.0             # a chunk goes to disk at most this long after its first message, 0.01 .. 3600 s
    compression: zstd        # chunk compression: zstd, lz4 or none
    discovery_period_s: 0.1  # search the graph for new topics this often (rosbag2's polling interval), 0.05 .. 3600 s
    progress_period_s: 5.0   # progress line period, 0.1 .. 3600 s
