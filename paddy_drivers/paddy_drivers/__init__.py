"""Hardware-facing Paddy nodes."""
