"""sbgECom output logs (DEVICES.md sec. 2.4) and the stream that counts what it rejects."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from sbgecom_samples import SAMPLE_LOGS

from paddy.devices.sbgecom.commands import CMD_0, Ack, CommandId
from paddy.devices.sbgecom.frame import Frame
from paddy.devices.sbgecom.logs import (
    LOG_ECOM_0,
    LOG_TYPES,
    GnssPosType,
    GnssStatus,
    Gps1Pos,
    ImuShort,
    LogId,
    ShortPayloadError,
    UnknownLogError,
    decode_log,
)
from paddy.devices.sbgecom.stream import SbgStream

# minimum sizes from DEVICES.md sec. 2.4 (GPS1_POS: the 52-byte base, GPS1_HDT 26, STATUS 22)
MINIMUM_SIZES = {LogId.STATUS: 22, LogId.UTC_TIME: 21, LogId.IMU_DATA: 58, LogId.IMU_SHORT: 32,
                 LogId.EKF_EULER: 40, LogId.EKF_QUAT: 44, LogId.EKF_NAV: 72, LogId.GPS1_VEL: 44,
                 LogId.GPS1_POS: 52, LogId.GPS1_HDT: 26}
IDS = [log.LOG_ID.name for log in SAMPLE_LOGS]


def test_every_log_id_has_its_documented_minimum_size():
    assert {LogId(i): cls.LAYOUT.size for i, cls in LOG_TYPES.items()} == MINIMUM_SIZES
    assert {log.LOG_ID for log in SAMPLE_LOGS} == set(LogId)


@pytest.mark.parametrize("log", SAMPLE_LOGS, ids=IDS)
def test_every_log_round_trips_through_its_frame(log):
    frame = Frame(log.LOG_ID, LOG_ECOM_0, log.encode_payload())
    decoded = decode_log(frame)
    assert type(decoded) is type(log)
    assert decoded.encode() == log.encode() == frame.encode()
    for name, value in dataclasses.asdict(log).items():
        assert getattr(decoded, name) == pytest.approx(value, rel=1e-6), name  # f32 fields


@pytest.mark.parametrize("log", SAMPLE_LOGS, ids=IDS)
def test_a_newer_firmwares_longer_payload_is_read_up_to_the_minimum(log):
    payload = log.encode_payload()
    longer = decode_log(Frame(log.LOG_ID, LOG_ECOM_0, payload + b"\x01\x02\x03\x04\x05"))
    assert longer == decode_log(Frame(log.LOG_ID, LOG_ECOM_0, payload))


@pytest.mark.parametrize("log", SAMPLE_LOGS, ids=IDS)
def test_a_payload_shorter_than_the_minimum_is_refused_and_counted(log):
    payload = log.encode_payload()[:-1]
    with pytest.raises(ShortPayloadError, match=f"{log.LOG_ID.name} payload of {len(payload)}"):
        decode_log(Frame(log.LOG_ID, LOG_ECOM_0, payload))
    stream = SbgStream()
    assert stream.feed(Frame(log.LOG_ID, LOG_ECOM_0, payload).encode()) == []
    assert stream.counts()["short_payload"] == 1 and stream.rejected == 1


def test_an_unknown_log_id_or_class_is_counted_not_decoded():
    stream = SbgStream()
    wire = Frame(48, LOG_ECOM_0, bytes(20)).encode() + Frame(0, 0x02, b"$GPGGA").encode()
    assert stream.feed(wire) == []
    assert stream.counts()["unknown_log"] == 2 and stream.counts()["frames_ok"] == 2
    with pytest.raises(UnknownLogError, match="log id 48"):
        decode_log(Frame(48, LOG_ECOM_0, bytes(20)))


def test_the_stream_returns_logs_and_acks_and_counts_each_rejection_reason():
    good = b"".join(log.encode() for log in SAMPLE_LOGS)
    ack = Ack(30, CMD_0, 0).frame().encode()
    bad_crc = bytearray(SAMPLE_LOGS[6].encode())
    bad_crc[20] ^= 0x01
    bad_etx = SAMPLE_LOGS[6].encode()[:-1] + b"\x00"
    oversize = b"\xff\x5a\x08\x00\xff\xff"
    short = Frame(LogId.EKF_NAV, LOG_ECOM_0, bytes(40)).encode()
    bad_ack = Frame(CommandId.ACK, CMD_0, b"\x1e").encode()
    stream = SbgStream()
    out = stream.feed(bytes(bad_crc) + good + bad_etx + oversize + ack + short + bad_ack)
    out += stream.feed(SAMPLE_LOGS[0].encode()[:10]) + stream.flush()
    assert [item.encode() for item in out[:-1]] == [log.encode() for log in SAMPLE_LOGS]
    assert out[-1] == Ack(30, CMD_0, 0)
    counts = stream.counts()
    reasons = ("bad_crc", "bad_etx", "oversize", "truncated", "short_payload", "bad_ack")
    assert {k: counts[k] for k in reasons} == dict.fromkeys(reasons, 1)
    assert counts["unknown_log"] == 0 and stream.rejected == len(reasons)
    assert counts["logs_ok"] == len(SAMPLE_LOGS) and counts["acks"] == 1


def test_imu_short_scales_its_integers_to_si_units():
    imu = ImuShort.of(0, 0x3FF, (0.1, -0.2, -9.80665), (0.01, -0.02, 0.03), 35.5)
    assert imu.accel == pytest.approx((0.1, -0.2, -9.80665), abs=1e-6)  # LSB 1/1048576 m/s2
    assert imu.gyro == pytest.approx((0.01, -0.02, 0.03), abs=2e-8)  # LSB 1/67108864 rad/s
    assert imu.temperature_c == 35.5
    high = ImuShort.of(0, 0x3FF | 1 << 10, (0, 0, 0), (3.0, 0, 0), 20.0)
    assert high.gyro_x_lsb == round(3.0 * 12304174) and high.gyro[0] == pytest.approx(3.0)


def test_gps1_pos_splits_its_status_and_type():
    fix = Gps1Pos(0, GnssStatus.INSUFFICIENT_OBS | GnssPosType.RTK_FLOAT << 6 | 1 << 12, 0,
                  0, 0, 0, 0, 0, 0, 0)
    assert fix.status == GnssStatus.INSUFFICIENT_OBS and fix.pos_type == GnssPosType.RTK_FLOAT


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(sorted(LOG_TYPES)), st.data())
def test_any_minimum_payload_reencodes_to_its_bytes(log_id, data):
    size = LOG_TYPES[log_id].LAYOUT.size
    payload = data.draw(st.binary(min_size=size, max_size=size))
    log = decode_log(Frame(log_id, LOG_ECOM_0, payload))
    assume(not any(isinstance(v, float) and math.isnan(v) for v in dataclasses.astuple(log)))
    assert log.encode_payload() == payload


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([*LOG_TYPES, 0, 48, 255]), st.sampled_from([0, 1, 16]),
                          st.binary(max_size=100)), max_size=12))
def test_any_valid_frames_are_decoded_or_counted_never_raised(frames):
    stream = SbgStream()
    out = stream.feed(b"".join(Frame(i, c, p).encode() for i, c, p in frames))
    assert len(out) + stream.rejected == len(frames)
