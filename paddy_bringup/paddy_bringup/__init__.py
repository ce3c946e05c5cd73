"""Bring-up of the Paddy node graph: launch files, launcher, demo."""
