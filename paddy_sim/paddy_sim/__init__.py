"""The Paddy simulator node."""
