"""Glue between ROS 2 and the ROS-free `paddy` core, shared by every Paddy node."""
