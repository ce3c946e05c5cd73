"""Paddy: autonomous paddy-field tillage and puddling/leveling (ROS-free core).

Built from Jeon (2022), "Development of complete path planning and tracking control
technologies for autonomous paddy field tillage and puddling-leveling operations",
Seoul National University. Units inside the core are SI (metres, radians, seconds);
frames follow REP 103 (ENU, x east, y north, yaw counter-clockwise from east).
"""

__version__ = "0.1.0"
