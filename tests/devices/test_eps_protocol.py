"""The EPS message set: the packaged DBC, encode/decode round trips, and the rolling counter and
CRC-8 checksum that every received frame must pass before it yields a value."""

from __future__ import annotations

import math
from pathlib import Path

import can
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from paddy.devices.eps.fuzz import fuzz_eps
from paddy.devices.eps.protocol import (
    EpsCommand,
    EpsFault,
    EpsProtocol,
    EpsState,
    EpsStatus,
    Reject,
    RejectedFrameError,
    crc8_sae_j1850,
    packaged_dbc,
)
from paddy.errors import ConfigError


def frame(frame_id: int, data: bytes, **flags: bool) -> can.Message:
    return can.Message(arbitration_id=frame_id, is_extended_id=False, data=data, **flags)


def status(**changes: object) -> EpsStatus:
    values: dict = dict(state=EpsState.ACTIVE, angle_rad=math.radians(12.5), sensor_volts=1.6875,
                        motor_current_a=-2.25, faults=EpsFault.NONE)
    values.update(changes)
    return EpsStatus(**values)


def command(angle_deg: float = -7.5, enable: bool = True) -> EpsCommand:
    return EpsCommand(enable=enable, angle_rad=math.radians(angle_deg),
                      max_rate_rad_s=math.radians(40.0))


@pytest.fixture
def host_and_board() -> tuple[EpsProtocol, EpsProtocol]:
    """Both ends of the bus, the host's status sequence already started by one frame."""
    host, board = EpsProtocol(), EpsProtocol()
    with pytest.raises(RejectedFrameError, match="starts the sequence"):
        host.decode_status(board.encode_status(status()))
    return host, board


# -- the DBC ---------------------------------------------------------------------------------


def test_packaged_dbc_defines_the_two_11_bit_messages_of_8_bytes():
    protocol = EpsProtocol()
    assert packaged_dbc().is_file()
    assert (protocol.command.name, protocol.command.frame_id) == ("EPS_CMD", 0x310)
    assert (protocol.status.name, protocol.status.frame_id) == ("EPS_STATUS", 0x311)
    for message in (protocol.command, protocol.status):
        assert not message.message.is_extended_frame
        assert message.message.length == 8
        assert message.counter_modulo == 16


def test_encoded_frames_are_11_bit_frames_on_the_configured_ids():
    protocol = EpsProtocol(command_id=0x123, status_id=0x124)
    sent = protocol.encode_command(command())
    assert (sent.arbitration_id, sent.is_extended_id, sent.dlc) == (0x123, False, 8)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"command_id": 0x800}, "not an 11-bit id"),
    ({"command_id": 0x311}, "share frame id 0x311"),
    ({"dbc_file": "/nonexistent/eps.dbc"}, "cannot read the EPS DBC file"),
])
def test_unusable_settings_are_refused_with_the_value(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        EpsProtocol(**kwargs)


def test_a_dbc_without_the_counter_is_refused(tmp_path: Path):
    text = packaged_dbc().read_text().replace(" SG_ Counter : 48|4@1+ (1,0) [0|15] \"\" EPS\n", "")
    path = tmp_path / "eps.dbc"
    path.write_text(text)
    with pytest.raises(ConfigError, match="EPS_CMD has no Counter signal"):
        EpsProtocol(dbc_file=path)


def test_a_malformed_dbc_is_refused_with_the_parsers_reason(tmp_path: Path):
    path = tmp_path / "eps.dbc"
    path.write_text("garbage here\n")
    with pytest.raises(ConfigError, match=r"cannot read the EPS DBC file .*Invalid syntax"):
        EpsProtocol(dbc_file=path)


# -- checksum and counter --------------------------------------------------------------------


def test_crc8_is_sae_j1850_by_its_check_value():
    assert crc8_sae_j1850(b"123456789") == 0x4B


def test_checksum_covers_the_frame_id():
    board = EpsProtocol()
    other = EpsProtocol(status_id=0x320)
    sent = board.encode_status(status())
    assert other.status.checksum(bytes(sent.data)) != sent.data[7]


def test_counter_rolls_over_after_15():
    board = EpsProtocol()
    counters = [board.encode_status(status()).data[6] & 0x0F for _ in range(18)]
    assert counters == [*range(16), 0, 1]


def test_a_repeated_or_skipped_counter_is_rejected_and_the_next_in_sequence_accepted(
    host_and_board,
):
    host, board = host_and_board
    one = board.encode_status(status())
    host.decode_status(one)
    with pytest.raises(RejectedFrameError, match="counter 1 after 1") as repeated:
        host.decode_status(one)
    assert repeated.value.reason is Reject.COUNTER
    board.encode_status(status())  # lost on the way
    with pytest.raises(RejectedFrameError, match="counter 3 after 1"):
        host.decode_status(board.encode_status(status()))
    assert host.decode_status(board.encode_status(status())) == status()  # counter 4 after 3


@pytest.mark.parametrize(("mangle", "reason"), [
    (lambda f: frame(f.arbitration_id, bytes(f.data[:7])), Reject.LENGTH),
    (lambda f: frame(f.arbitration_id, bytes(f.data) + b"\0"), Reject.LENGTH),
    (lambda f: frame(f.arbitration_id, bytes([f.data[0] ^ 0x04]) + bytes(f.data[1:])),
     Reject.CHECKSUM),
    (lambda f: can.Message(arbitration_id=f.arbitration_id, data=f.data, is_extended_id=True),
     Reject.FRAME_TYPE),
    (lambda f: frame(f.arbitration_id, b"", is_remote_frame=True), Reject.FRAME_TYPE),
])
def test_a_bad_frame_is_rejected_by_reason(host_and_board, mangle, reason):
    host, board = host_and_board
    with pytest.raises(RejectedFrameError) as rejected:
        host.decode_status(mangle(board.encode_status(status())))
    assert rejected.value.reason is reason


def test_resync_takes_no_frame_on_trust(host_and_board):
    host, board = host_and_board
    host.decode_status(board.encode_status(status()))
    host.status.resync()
    with pytest.raises(RejectedFrameError) as rejected:
        host.decode_status(board.encode_status(status()))
    assert rejected.value.reason is Reject.SYNC


# -- round trips -----------------------------------------------------------------------------


@pytest.mark.parametrize("state", [*EpsState])
@pytest.mark.parametrize("fault", [EpsFault.NONE, *EpsFault])
def test_status_round_trips_every_state_and_fault(host_and_board, state, fault):
    host, board = host_and_board
    sent = status(state=state, faults=fault)
    decoded = host.decode_status(board.encode_status(sent))
    assert (decoded.state, decoded.faults) == (state, fault)
    assert decoded.angle_rad == pytest.approx(sent.angle_rad, abs=math.radians(0.005))
    assert decoded.sensor_volts == pytest.approx(sent.sensor_volts, abs=0.000625)
    assert decoded.motor_current_a == pytest.approx(sent.motor_current_a, abs=0.005)


@given(angle_deg=st.floats(-100.0, 100.0), enable=st.booleans())
def test_command_round_trips_to_the_wire_resolution(angle_deg, enable):
    host, board = EpsProtocol(), EpsProtocol()
    with pytest.raises(RejectedFrameError):
        board.decode_command(host.encode_command(command(0.0)))
    decoded = board.decode_command(host.encode_command(command(angle_deg, enable)))
    assert decoded.enable is enable
    assert math.degrees(decoded.angle_rad) == pytest.approx(angle_deg, abs=0.005 + 1e-9)
    assert math.degrees(decoded.max_rate_rad_s) == pytest.approx(40.0)


def encoder_at(counter: int) -> EpsProtocol:
    """A sending protocol whose next frame carries `counter`."""
    protocol = EpsProtocol()
    for _ in range(counter):
        protocol.encode_status(status())
    return protocol


def test_every_accepted_frame_reencodes_to_the_same_bytes(host_and_board):
    host, board = host_and_board
    for volts in (0.0, 0.1, 2.5, 4.9, 5.11875):
        sent = board.encode_status(status(sensor_volts=volts, faults=EpsFault.OVER_CURRENT))
        decoded = host.decode_status(sent)
        again = encoder_at(sent.data[6] & 0x0F).encode_status(decoded)
        assert bytes(again.data) == bytes(sent.data)


def test_values_beyond_a_signal_are_clamped_to_its_range(host_and_board):
    host, board = host_and_board
    assert host.decode_status(board.encode_status(status(sensor_volts=7.0))).sensor_volts \
        == pytest.approx(5.11875)


# -- arbitrary payloads ----------------------------------------------------------------------


@settings(max_examples=300)
@given(frames=st.lists(
    st.tuples(st.sampled_from(["status", "command"]), st.binary(max_size=8), st.booleans()),
    max_size=40,
))
def test_arbitrary_payloads_never_raise_and_yield_only_what_passes_both_checks(frames):
    """Payloads of 0-8 bytes on both ids, some with their checksum byte made right: a value
    comes out only when the checksum is right, the counter follows the last good one and the
    frame is one the encoder makes (it round-trips: no reserved bit set, no value out of
    range); a frame refused for its layout does not move the counter on."""
    receiver = EpsProtocol()
    last_counter: dict[str, int | None] = {"status": None, "command": None}
    for which, payload, fix_checksum in frames:
        message = receiver.status if which == "status" else receiver.command
        decode = receiver.decode_status if which == "status" else receiver.decode_command
        data = bytearray(payload)
        if fix_checksum and len(data) == 8:
            data[7] = message.checksum(bytes(data))
        checksum_right = len(data) == 8 and message.checksum(bytes(data)) == data[7]
        counter = data[6] & 0x0F if checksum_right else None
        previous = last_counter[which]
        in_sequence = checksum_right and previous is not None and counter == (previous + 1) % 16
        try:
            decode(frame(message.frame_id, bytes(data)))
        except RejectedFrameError as exc:
            assert not in_sequence or exc.reason is Reject.LAYOUT
            if exc.reason is Reject.LAYOUT:
                continue
        else:
            assert in_sequence
            signals = message.message.decode(bytes(data), decode_choices=False)
            assert message.payload(signals, counter) == bytes(data)  # round trip
        if checksum_right:
            last_counter[which] = counter


def test_fuzzing_a_stream_of_frames_never_crashes_nor_yields_a_corrupted_frame():
    figures = fuzz_eps(60_000, seed=3)
    assert figures.bytes >= 60_000
    assert figures.crashes == 0
    assert figures.corrupted_accepted == 0
    assert figures.accepted + figures.rejected_frames == figures.frames
    assert {"checksum", "length", "counter", "frame_type"} <= set(figures.rejected)

