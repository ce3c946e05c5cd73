"""Device emulators: the tractor's devices in software, speaking their real wire protocols."""
