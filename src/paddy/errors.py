"""The errors Paddy raises, one small family per area.

Each message names the offending value, so that a user reading a one-line CLI error or a
service response knows what to fix.
"""


class PaddyError(Exception):
    """Base of every error the core raises on purpose."""


class FieldError(PaddyError):
    """The field boundary or entrance is unusable.

    Example scenarios: fewer than 3 vertices, a self-intersecting boundary, degrees given
    where metres are expected, an entrance that is not on the levee.
    """


class ConfigError(PaddyError):
    """A configuration is impossible, e.g. an implement wider than the field allows."""


class PlanningError(PaddyError):
    """A planner could not produce a route that passes its diagnostics."""


class RouteError(PaddyError):
    """A route file or message is malformed."""


class DeviceError(PaddyError):
    """A device transport or protocol failed."""


class FrameError(DeviceError):
    """A wire frame is malformed (bad length, bad sync, unknown id)."""


class ChecksumError(FrameError):
    """A wire frame failed its checksum or CRC."""


class BagError(PaddyError):
    """A bag cannot be read or written."""
