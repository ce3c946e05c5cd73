"""The Dynamixel packet codec: the protocols' own test vectors (DEVICES.md 3.2, 3.3), byte
stuffing, the stream reader's resynchronisation, and properties over arbitrary bytes."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from paddy.devices.dynamixel.fuzz import fuzz
from paddy.devices.dynamixel.packet import (
    Command,
    PacketReader,
    Protocol,
    Reply,
    crc16,
    encode,
    stuff,
    unstuff,
)

ONE, TWO = Protocol.ONE, Protocol.TWO


@pytest.mark.parametrize(("packet", "protocol", "wire"), [
    # Protocol 2.0 (e-Manual vectors, CRC-16/BUYPASS)
    (Command(1, 0x01), TWO, "FF FF FD 00 01 03 00 01 19 4E"),
    (Command(1, 0x02, bytes([132, 0, 4, 0])), TWO, "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"),
    (Command(1, 0x03, bytes([116, 0, 0, 2, 0, 0])), TWO,
     "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"),
    (Command(0xFE, 0x83, bytes([116, 0, 4, 0, 1, 150, 0, 0, 0, 2, 170, 0, 0, 0])), TWO,
     "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87"),
    (Reply(1, 0x00), TWO, "FF FF FD 00 01 04 00 55 00 A1 0C"),
    # Protocol 1.0 (checksum = ~(ID + LEN + INST + params))
    (Command(1, 0x03, bytes([0x0C, 0x64, 0xAA])), ONE, "FF FF 01 05 03 0C 64 AA DC"),
    (Command(1, 0x01), ONE, "FF FF 01 02 01 FB"),
])
def test_encode_matches_the_protocol_vectors(packet, protocol, wire):
    raw = bytes.fromhex(wire)
    assert encode(packet, protocol) == raw
    reader = PacketReader(protocol, replies=isinstance(packet, Reply))
    assert reader.feed(raw) == [(packet, raw)]


def test_crc16_is_crc16_buypass():
    assert crc16(b"123456789") == 0xFEE8  # the catalogue's check value of CRC-16/BUYPASS


def test_stuffing_inserts_fd_after_each_ff_ff_fd_and_length_counts_it():
    body = bytes.fromhex("03 FF FF FD 00 FF FF FD")
    assert stuff(body) == bytes.fromhex("03 FF FF FD FD 00 FF FF FD FD")
    raw = encode(Command(1, 0x03, body[1:]), TWO)
    assert raw[5] == len(stuff(body)) + 2  # LEN over the stuffed body, plus the CRC
    assert PacketReader(TWO, replies=False).feed(raw)[0][0] == Command(1, 0x03, body[1:])


def test_reader_rejects_unstuffed_ff_ff_fd_in_the_body():
    body = bytes.fromhex("03 FF FF FD 01")  # a sender would have stuffed this
    head = bytes.fromhex("FF FF FD 00 01") + bytes((len(body) + 2, 0))
    crc = crc16(head + body)
    reader = PacketReader(TWO, replies=False)
    assert reader.feed(head + body + bytes((crc & 0xFF, crc >> 8))) == []
    assert reader.counts.reasons == {"stuffing": 1}


@pytest.mark.parametrize("protocol", [ONE, TWO])
def test_reader_resyncs_after_garbage_and_a_corrupt_packet(protocol):
    good = encode(Reply(1, 0, bytes([0x10, 0x08])), protocol)
    bad = bytearray(good)
    bad[-1] ^= 0x01  # checksum / CRC
    reader = PacketReader(protocol, replies=True)
    found = reader.feed(b"\x00\xff\x13" + bytes(bad) + b"\xfe" + good)
    assert found == [(Reply(1, 0, bytes([0x10, 0x08])), good)]
    assert reader.counts.rejected == 1


@pytest.mark.parametrize("protocol", [ONE, TWO])
def test_reader_waits_for_a_packet_split_across_reads(protocol):
    raw = encode(Command(7, 0x02, bytes([36, 0, 2, 0])), protocol)
    reader = PacketReader(protocol, replies=False)
    assert [reader.feed(raw[i : i + 1]) for i in range(len(raw) - 1)] == [[]] * (len(raw) - 1)
    assert reader.feed(raw[-1:]) == [(Command(7, 0x02, bytes([36, 0, 2, 0])), raw)]


@pytest.mark.parametrize("protocol", [ONE, TWO])
def test_reader_rejects_an_oversized_length_and_goes_on(protocol):
    good = encode(Command(1, 0x01), protocol)
    if protocol is TWO:
        oversized = bytes.fromhex("FF FF FD 00 01 FF 7F 02")  # LEN 32767 > 1024
    else:
        oversized = bytes.fromhex("FF FF 01 01")  # LEN 1 < 2 (no instruction)
    reader = PacketReader(protocol, replies=False)
    assert reader.feed(oversized + good) == [(Command(1, 0x01), good)]
    assert reader.counts.rejected == 1


def test_p2_status_reader_refuses_an_instruction_and_vice_versa():
    status, ping = encode(Reply(1, 0), TWO), encode(Command(1, 0x01), TWO)
    assert PacketReader(TWO, replies=False).feed(status) == []
    assert PacketReader(TWO, replies=True).feed(ping) == []


servo_ids = st.integers(0, 252) | st.just(0xFE)  # 253 and 255 are no IDs (P2), 254 broadcast
packets = st.builds(
    Command, servo_ids, st.integers(0, 0x54), st.binary(max_size=20)
) | st.builds(Reply, st.integers(0, 252), st.integers(0, 0x7F), st.binary(max_size=20))


@settings(max_examples=300, deadline=None)
@given(st.sampled_from([ONE, TWO]), packets)
def test_every_packet_decodes_to_itself(protocol, packet):
    raw = encode(packet, protocol)
    assert PacketReader(protocol, replies=isinstance(packet, Reply)).feed(raw) == [
        (packet, raw)]


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=60))
def test_unstuff_undoes_stuff(body):
    assert unstuff(stuff(body)) == body


@settings(max_examples=400, deadline=None)
@given(st.sampled_from([ONE, TWO]), st.booleans(),
       st.lists(st.binary(max_size=40) | packets, max_size=12),
       st.integers(1, 30))
def test_arbitrary_bytes_never_raise_and_accepted_packets_reencode_to_their_bytes(
        protocol, replies, pieces, chunk):
    stream = b"".join(p if isinstance(p, bytes) else encode(p, protocol) for p in pieces)
    reader = PacketReader(protocol, replies=replies)
    found = []
    for i in range(0, len(stream), chunk):
        found += reader.feed(stream[i : i + chunk])
    assert all(encode(packet, protocol) == raw for packet, raw in found)
    assert reader.counts.bytes_in == len(stream)


def test_fuzz_tries_a_megabyte_per_reader_without_a_crash_or_a_mismatch():
    figures = fuzz(1 << 20, seed=1)
    assert figures.bytes_tried >= 4 << 20  # four readers: P1/P2, instructions/statuses
    assert figures.crashes == 0 and figures.mismatches == 0
    assert figures.packets_rejected > 0 and figures.packets_accepted > 0
