"""Simulation and evaluation of field work: coverage and traffic-intensity rasters (ch. 4)."""
