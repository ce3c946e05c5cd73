"""Recording the graph to rosbag2 MCAP bags (`recorder`) and replaying them (`player`)."""
