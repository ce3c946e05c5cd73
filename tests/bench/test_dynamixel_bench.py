"""The throttle servo's figures of `paddy bench drivers`: fuzz counts and a round trip over a
pty against the emulated servo in its own process (no timings asserted)."""

from __future__ import annotations

import pytest

from paddy.bench.dynamixel import codec_fuzz, servo_round_trip


def test_a_fuzz_run_tries_the_bytes_asked_and_never_crashes_or_mismatches():
    figures = codec_fuzz(n_bytes=50_000, seed=2)
    assert figures["dxl_fuzz_bytes"] >= 4 * 50_000  # four readers
    assert figures["dxl_fuzz_crashes"] == 0 and figures["dxl_fuzz_mismatches"] == 0
    assert figures["dxl_fuzz_rejected_frames"] > 0 and figures["dxl_fuzz_accepted_packets"] > 0
    assert codec_fuzz(n_bytes=50_000, seed=2) == figures  # reproducible from its seed


@pytest.mark.parametrize("protocol", [1, 2])
def test_the_round_trip_runs_every_cycle_against_the_emulated_servo(protocol):
    figures = servo_round_trip(cycles=50, protocol=protocol)
    assert figures["dxl_protocol"] == protocol
    assert figures["dxl_exchanges"] >= 2 * 50  # a goal write and a state read per cycle
    assert figures["dxl_timeouts"] == 0 and figures["dxl_corrupt_replies"] == 0
    assert 0 < figures["dxl_cycle_p50_ms"] <= figures["dxl_cycle_p99_ms"]
