"""The tractor's devices without ROS: wire protocols, transports, emulators, watchdogs."""
