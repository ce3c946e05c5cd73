"""The Paddy path-tracker node."""
