"""The sbgECom figures of `paddy bench drivers`: checked streams, fuzz counts (no timings)."""

from __future__ import annotations

from paddy.bench.sbgecom import decoder_fuzz, decoder_throughput, ellipse_stream
from paddy.devices.sbgecom.stream import SbgStream


def test_the_bench_stream_is_the_ellipse_at_200_hz_and_decodes_whole():
    data, frames = ellipse_stream(1.0)
    stream = SbgStream()
    stream.feed(data)
    # 4 logs at 200 Hz, 3 GNSS logs at 5 Hz, STATUS and UTC_TIME at 1 Hz
    assert frames == 4 * 200 + 3 * 5 + 2 == stream.logs
    assert stream.rejected == 0


def test_throughput_reports_frames_and_megabytes_per_second_and_the_need():
    figures = decoder_throughput(seconds=1.0, repeats=1)
    assert figures["sbg_needed_frames_per_s"] == 817  # one second's frames (above)
    assert figures["sbg_frames_per_s"] > 0 and figures["sbg_mb_per_s"] > 0
    margin = figures["sbg_frames_per_s"] / figures["sbg_needed_frames_per_s"]
    assert figures["sbg_margin"] == round(margin, 1)


def test_a_fuzz_run_tries_the_bytes_asked_rejects_frames_and_never_crashes():
    figures = decoder_fuzz(n_bytes=100_000, seed=1)
    assert figures["fuzz_bytes"] >= 100_000
    assert figures["fuzz_crashes"] == 0
    assert figures["fuzz_rejected_frames"] > 0 and figures["fuzz_logs_ok"] > 0
    assert decoder_fuzz(n_bytes=100_000, seed=1) == figures  # reproducible from its seed
