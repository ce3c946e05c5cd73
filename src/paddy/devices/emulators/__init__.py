"""Device emulators: the tractor's devices answering with their real bytes, for tests and
hardware-in-the-loop runs without the hardware."""
