"""`require_numbers`: the one check behind every config's positive / non-negative fields."""

import math
from dataclasses import dataclass

import pytest

from paddy.errors import ConfigError, require_numbers


@dataclass
class Limits:
    speed_mps: object = 1.0
    delay_s: object = 0.0


@pytest.mark.parametrize(
    ("speed", "delay", "message"),
    [
        (0.0, 0.0, "limits speed_mps must be a positive number, got 0.0"),
        (math.nan, 0.0, "speed_mps must be a positive number, got nan"),
        (math.inf, 0.0, "speed_mps must be a positive number, got inf"),
        ("1.0", 0.0, "speed_mps must be a positive number, got '1.0'"),
        (True, 0.0, "speed_mps must be a positive number, got True"),
        (1.0, -0.1, "limits delay_s must be >= 0, got -0.1"),
    ],
)
def test_a_field_that_is_not_a_finite_number_in_range_is_named_with_its_value(
    speed, delay, message
):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        require_numbers(Limits(speed, delay), "limits", positive=["speed_mps"],
                        non_negative=["delay_s"])


def test_numbers_in_range_pass_and_zero_is_allowed_where_non_negative():
    require_numbers(Limits(2, 0.0), "limits", positive=["speed_mps"], non_negative=["delay_s"])
