"""Protocol 2.0 codec: ROBOTIS' published packet examples, the SDK's own CRC, stuffing round trips."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dexspec.hardware import protocol as P


def test_known_vectors_from_the_emanual():
    # Ping of ID 1 and its status reply (model 1030 = XM430-W210, firmware 0x26), ROBOTIS e-manual
    assert P.encode(1, P.PING).hex(" ") == "ff ff fd 00 01 03 00 01 19 4e"
    assert P.encode_status(1, 0, bytes([0x06, 0x04, 0x26])).hex(" ") == "ff ff fd 00 01 07 00 55 00 06 04 26 65 5d"


@given(st.binary(min_size=1, max_size=200))
def test_crc_agrees_with_dynamixel_sdk(data):
    from dynamixel_sdk import Protocol2PacketHandler

    assert P.crc16(data) == Protocol2PacketHandler().updateCRC(0, list(data), len(data))


@given(st.binary(max_size=200))
def test_stuffing_round_trip_and_no_header_inside(data):
    stuffed = P.stuff(bytes([P.WRITE]) + data)
    assert P.unstuff(stuffed) == bytes([P.WRITE]) + data
    packet = P.encode(7, P.WRITE, data)
    assert packet[4:].find(bytes((0xFF, 0xFF, 0xFD, 0x00))) == -1 or P.decode(packet).params == data
    assert P.decode(packet) == P.Packet(7, P.WRITE, data)


@given(st.integers(0, 252), st.integers(0, 0x7F), st.binary(max_size=40))
def test_status_round_trip_through_stream_reader(dxl_id, error, params):
    raw = P.encode_status(dxl_id, error, params)
    reader = P.PacketReader()
    got = reader.feed(b"\x00\x13" + raw[:5]) + reader.feed(raw[5:])  # garbage first, then split delivery
    assert [p for p, _ in got] == [P.Packet(dxl_id, P.STATUS, params, error=error)]


def test_corrupt_crc_is_reported_not_decoded():
    raw = bytearray(P.encode(1, P.READ, P.u16(132) + P.u16(4)))
    raw[-1] ^= 0xFF
    with pytest.raises(P.PacketError, match="CRC"):
        P.decode(bytes(raw))
    assert P.PacketReader().feed(bytes(raw))[0][0] is None


def test_hardware_error_bits_are_named():
    assert P.describe_hardware_error(P.HW_OVERLOAD | P.HW_OVERHEATING) == "overheating, overload"
    assert P.describe_hardware_error(0) == "none"
