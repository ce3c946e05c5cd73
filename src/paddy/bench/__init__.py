"""Benchmarks run by `paddy bench NAME`: each module checks its results, then returns figures."""

from __future__ import annotations

import argparse

from paddy.errors import ConfigError


def require_positive(args: argparse.Namespace, *names: str) -> None:
    """ConfigError naming the first of the options `names` (attribute names of `args`) that
    is given and not positive."""
    for name in names:
        value = getattr(args, name)
        if value is not None and not value > 0:
            raise ConfigError(f"--{name.replace('_', '-')} must be positive, got {value}")
