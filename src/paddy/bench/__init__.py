"""Benchmarks run by `paddy bench NAME`: each module checks its results, then returns figures."""
