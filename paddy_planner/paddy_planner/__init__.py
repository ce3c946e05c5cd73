"""The Paddy planner node."""
