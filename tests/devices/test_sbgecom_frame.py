"""sbgECom frames (DEVICES.md sec. 2.2): CRC, layout, and the streaming decoder."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from paddy.devices.sbgecom.frame import MAX_PAYLOAD, Frame, FrameDecoder, Rejection, crc16

FRAME = Frame(8, 0x00, bytes(range(20)))
OTHER = Frame(44, 0x00, b"\x5a\xff\x33" * 5)


def test_crc_is_kermit_with_its_check_value():
    assert crc16(b"123456789") == 0x2189
    assert crc16(b"") == 0


def test_a_frame_is_sync_header_data_crc_and_etx():
    wire = Frame(2, 0x10, b"\x01\x02").encode()
    body = bytes([2, 0x10, 2, 0, 1, 2])  # MSG, CLASS, LENGTH 2 (LE), DATA
    assert wire == b"\xff\x5a" + body + crc16(body).to_bytes(2, "little") + b"\x33"


def test_a_payload_over_the_limit_is_not_encoded():
    with pytest.raises(ValueError, match="4087 bytes exceeds 4086"):
        Frame(1, 0, bytes(MAX_PAYLOAD + 1)).encode()


def test_frames_back_to_back_are_decoded_in_order():
    decoder = FrameDecoder()
    assert decoder.feed(FRAME.encode() + OTHER.encode() + FRAME.encode()) == [FRAME, OTHER, FRAME]
    assert decoder.frames == 3 and not decoder.rejected and decoder.pending == 0


def test_the_largest_frame_is_accepted():
    big = Frame(1, 0, bytes(range(256)) * 15 + bytes(MAX_PAYLOAD - 3840))
    assert FrameDecoder().feed(big.encode()) == [big]


@pytest.mark.parametrize("split", range(1, len(FRAME.encode())))
def test_a_frame_split_across_two_reads_is_reassembled(split):
    wire = FRAME.encode()
    decoder = FrameDecoder()
    assert decoder.feed(wire[:split]) == []
    assert decoder.feed(wire[split:]) == [FRAME]


def test_a_frame_fed_byte_by_byte_is_reassembled():
    decoder = FrameDecoder()
    frames = [f for byte in FRAME.encode() + OTHER.encode() for f in decoder.feed(bytes([byte]))]
    assert frames == [FRAME, OTHER]


def test_garbage_before_and_between_frames_is_skipped_and_counted():
    garbage = b"\x00\x33\xff\x12\x5a"  # holds no FF 5A pair
    decoder = FrameDecoder()
    assert decoder.feed(garbage + FRAME.encode() + garbage + OTHER.encode()) == [FRAME, OTHER]
    assert decoder.skipped_bytes == 2 * len(garbage)
    assert not decoder.rejected


def test_a_trailing_ff_waits_for_the_sync_byte_after_it():
    decoder = FrameDecoder()
    wire = FRAME.encode()
    assert decoder.feed(b"\x01" + wire[:1]) == []
    assert decoder.pending == 1
    assert decoder.feed(wire[1:]) == [FRAME]


# --- rejections, each counted by its reason ----------------------------------------------

def _with(wire: bytes, index: int, value: int) -> bytes:
    out = bytearray(wire)
    out[index] = value
    return bytes(out)


@pytest.mark.parametrize(("name", "wire", "reason"), [
    ("a flipped DATA bit", _with(FRAME.encode(), 10, FRAME.encode()[10] ^ 0x04), Rejection.BAD_CRC),
    ("a wrong CRC byte", _with(FRAME.encode(), -3, FRAME.encode()[-3] ^ 0xFF), Rejection.BAD_CRC),
    ("a wrong ETX", _with(FRAME.encode(), -1, 0x34), Rejection.BAD_ETX),
    ("a length over 4086", b"\xff\x5a\x08\x00" + (4087).to_bytes(2, "little"), Rejection.OVERSIZE),
])
def test_a_bad_frame_is_rejected_counted_and_the_next_one_found(name, wire, reason):
    decoder = FrameDecoder()
    assert decoder.feed(wire + OTHER.encode()) == [OTHER], name
    assert decoder.rejected == {reason: 1}


def test_a_frame_cut_short_is_counted_as_truncated_when_the_stream_stops():
    decoder = FrameDecoder()
    assert decoder.feed(FRAME.encode()[:-4]) == []
    assert decoder.flush() == []
    assert decoder.rejected == {Rejection.TRUNCATED: 1}
    assert decoder.pending == 0
    assert decoder.feed(OTHER.encode()) == [OTHER]


def test_a_good_frame_behind_a_false_sync_is_found_on_flush():
    # a false sync whose length swallows the real frame: only a flush gives it up
    false_sync = b"\xff\x5a\x01\x00" + (2000).to_bytes(2, "little")
    decoder = FrameDecoder()
    assert decoder.feed(false_sync + FRAME.encode()) == []
    assert decoder.flush() == [FRAME]
    assert decoder.rejected == {Rejection.TRUNCATED: 1}


def test_a_false_sync_inside_a_rejected_frame_does_not_hide_the_next_frame():
    outer = Frame(1, 0, OTHER.encode()).encode()  # a frame carrying a whole frame
    corrupt = _with(outer, -3, outer[-3] ^ 0xFF)  # the outer frame's CRC fails
    decoder = FrameDecoder()
    assert decoder.feed(corrupt + FRAME.encode()) == [OTHER, FRAME]
    assert decoder.rejected == {Rejection.BAD_CRC: 1}


# --- properties --------------------------------------------------------------------------

@settings(max_examples=300, deadline=None)
@given(st.lists(st.binary(max_size=300), max_size=20))
def test_arbitrary_bytes_never_raise_and_accepted_frames_reencode_to_their_bytes(chunks):
    decoder = FrameDecoder()
    stream = b"".join(chunks)
    frames = [f for chunk in chunks for f in decoder.feed(chunk)] + decoder.flush()
    for frame in frames:
        assert frame.encode() in stream
    assert decoder.bytes_in == len(stream)


frames_strategy = st.builds(Frame, st.integers(0, 255), st.integers(0, 255),
                            st.binary(max_size=200))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.binary(max_size=40).filter(lambda b: b"\xff" not in b),
                          frames_strategy), max_size=10),
       st.lists(st.integers(1, 64), min_size=1, max_size=8))
def test_frames_amid_garbage_in_any_read_sizes_are_all_recovered(items, sizes):
    stream = b"".join(garbage + frame.encode() for garbage, frame in items)
    decoder = FrameDecoder()
    got, pos, k = [], 0, 0
    while pos < len(stream):
        size = sizes[k % len(sizes)]
        got += decoder.feed(stream[pos:pos + size])
        pos, k = pos + size, k + 1
    assert got == [frame for _, frame in items]
    assert not decoder.rejected
