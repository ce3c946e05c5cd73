"""Emulated devices that speak the real wire protocols, for tests and hardware-in-the-loop runs."""
