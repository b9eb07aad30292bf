"""``mavsail.vehicle.packet.PacketDecoder`` gives the message pymavlink's parser gives, or leaves the packet.

Every message type of the dialect (so every one the boat sends) is packed with random payloads (of the full
size, trimmed as MAVLink 2 trims trailing zeros, shorter, and longer than the type knows) and decoded both
ways; the two messages must have the same class and the same attributes in the same order, with values of
the same types and the same bits (NaNs included), header and buffers too, and two messages decoded from one
packet share no header, buffer or list (they share only what pymavlink's share). Packets pymavlink would not
decode cleanly (corrupted, signed, MAVLink 1, unknown id, cut short or followed by more bytes) are left to
pymavlink. The lockstep ground station takes every packet of an armed, streaming boat on the fast path, and
each message it received is what pymavlink's parser makes of the same bytes.
"""

from __future__ import annotations

import random
import struct
from typing import Any

import pytest
from helpers.lockstep import STREAMING_TYPES, stream_for_30_s
from helpers.mavstate import attributes
from pymavlink.dialects.v20 import ardupilotmega as M

from mavsail.vehicle.harness import lockstep
from mavsail.vehicle.packet import PacketDecoder


def _packet(msg_id: int, payload: bytes, seq: int = 7, sysid: int = 3, compid: int = 1,
            compat: int = 0) -> bytes:
    header = struct.pack("<BBBBBBBHB", 253, len(payload), 0, compat, seq, sysid, compid, msg_id & 0xFFFF,
                         msg_id >> 16)
    crc = M.x25crc(header[1:] + payload)
    crc.accumulate(bytes([M.mavlink_map[msg_id].crc_extra]) if msg_id in M.mavlink_map else b"\x00")
    return header + payload + struct.pack("<H", crc.crc)


def _pymavlink(packet: bytes) -> Any:
    parser = M.MAVLink(None)
    parser.robust_parsing = True
    return parser.parse_char(packet)


def _payloads(cls: Any, rng: random.Random) -> list[bytes]:
    size = cls.unpacker.size
    full = bytes(rng.getrandbits(8) for _ in range(size))
    zeros_at_end = full[: max(1, size // 2)] + bytes(size - max(1, size // 2))
    trimmed = zeros_at_end.rstrip(b"\x00") or b"\x00"
    short = full[: rng.randrange(1, size + 1)]
    longer = (full + bytes(rng.getrandbits(8) for _ in range(3)))[:255]  # a MAVLink 2 payload's most
    return [full, trimmed, short, longer, bytes(size)]


@pytest.mark.parametrize("msg_id", sorted(M.mavlink_map))
def test_every_message_type_decodes_to_the_same_object_as_pymavlinks(msg_id: int):
    cls = M.mavlink_map[msg_id]
    rng = random.Random(msg_id)
    for payload in _payloads(cls, rng) + _payloads(cls, rng):
        packet = _packet(msg_id, payload, seq=rng.randrange(256), sysid=rng.randrange(1, 256),
                         compid=rng.randrange(256), compat=rng.randrange(2))
        expected = _pymavlink(packet)
        decoder = PacketDecoder(M.MAVLink(None))
        got = decoder.decode(packet)
        if isinstance(expected, M.MAVLink_bad_data):  # a payload pymavlink refuses: left to it
            assert got is None
            continue
        assert type(got) is type(expected)
        assert attributes(got) == attributes(expected), cls.msgname
        assert decoder.parser.total_packets_received == 1
        assert decoder.parser.total_bytes_received == len(packet)


def test_packets_pymavlink_would_not_decode_cleanly_are_left_to_it():
    tx = M.MAVLink(None, srcSystem=1, srcComponent=1)
    good = M.MAVLink_attitude_message(1000, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6).pack(tx)
    corrupted = bytearray(good)
    corrupted[12] ^= 0x01
    signed_tx = M.MAVLink(None, srcSystem=1, srcComponent=1)
    signed_tx.signing.secret_key = b"k" * 32
    signed_tx.signing.sign_outgoing = True
    signed = M.MAVLink_attitude_message(1000, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6).pack(signed_tx)
    v1 = M.MAVLink_heartbeat_message(1, 2, 3, 4, 5, 3).pack(tx, force_mavlink1=True)
    unknown = _packet(0xABCDE, b"\x01\x02")
    decoder = PacketDecoder(M.MAVLink(None))
    left = (bytes(corrupted), signed, v1, unknown, good[:-1], good + b"\x00", good + good, b"", b"\xfd")
    for packet in left:
        assert decoder.decode(packet) is None
    assert decoder.parser.total_packets_received == 0
    assert decoder.decode(good) is not None


def test_a_parser_with_a_key_a_callback_or_buffered_bytes_is_left_to_decode_itself():
    good = M.MAVLink_attitude_message(1000, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6).pack(M.MAVLink(None))
    keyed = M.MAVLink(None)
    keyed.signing.secret_key = b"k" * 32
    called = M.MAVLink(None)
    called.set_callback(lambda msg: None)
    buffered = M.MAVLink(None)
    buffered.parse_char(good[:5])
    for parser in (keyed, called, buffered):
        assert PacketDecoder(parser).decode(good) is None


def test_the_lockstep_ground_station_decodes_every_packet_of_a_streaming_boat_on_the_fast_path(monkeypatch):
    vehicle, gcs = lockstep()

    def byte_parser(data: bytes) -> None:
        raise AssertionError(f"left to pymavlink's byte parser: {bytes(data)!r}")

    monkeypatch.setattr(gcs._gcs_codec, "parse_char", byte_parser)
    assert STREAMING_TYPES <= stream_for_30_s(gcs)
    assert gcs._gcs_codec.total_packets_received == len(gcs.received)


def test_what_a_lockstep_session_receives_is_what_pymavlinks_parser_makes_of_the_same_bytes():
    vehicle, gcs = lockstep()
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 15)
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    gcs.command_long(M.MAV_CMD_CONDITION_YAW, 90, 0, 0, 0)
    gcs.send(M.MAVLink_param_request_list_message(1, 1))
    gcs.run_until(20.0)
    assert len({m.get_type() for _, m in gcs.received}) >= 15
    for _, msg in gcs.received:
        expected = _pymavlink(bytes(msg.get_msgbuf()))
        assert type(msg) is type(expected)
        assert attributes(msg) == attributes(expected), msg.get_type()


def test_the_crc_without_fastcrc_is_pymavlinks_own():
    from mavsail.vehicle.packet import _crc16

    data = bytes(range(200))
    expected = M.x25crc(data).crc
    assert _crc16(data, 0xFFFF) == expected
    assert _crc16(data[100:], _crc16(data[:100], 0xFFFF)) == expected


_MUTABLE = (list, bytearray, dict, M.MAVLink_header)


@pytest.mark.parametrize("msg_id", sorted(M.mavlink_map))
def test_two_decoded_messages_share_only_what_pymavlinks_share(msg_id: int):
    """Built without the class's __init__, each message still has its own header, buffers and array
    lists; what pymavlink's messages share (the class's field names) is shared the same way."""
    cls = M.mavlink_map[msg_id]
    rng = random.Random(msg_id)
    packet = _packet(msg_id, bytes(rng.getrandbits(8) for _ in range(cls.unpacker.size)))
    theirs = [_pymavlink(packet), _pymavlink(packet)]
    if isinstance(theirs[0], M.MAVLink_bad_data):
        return
    decoder = PacketDecoder(M.MAVLink(None))
    ours = [decoder.decode(packet), decoder.decode(packet)]
    for name, value in vars(theirs[0]).items():
        if isinstance(value, _MUTABLE):
            shared = value is getattr(theirs[1], name)
            assert (getattr(ours[0], name) is getattr(ours[1], name)) == shared, (cls.msgname, name)
            if not shared and isinstance(value, list):
                getattr(ours[0], name).append("changed")
                assert getattr(ours[1], name) == value, (cls.msgname, name)
    ours[0].get_header().seq += 1
    assert ours[1].get_header().seq == theirs[1].get_header().seq
    assert attributes(ours[1]) == attributes(theirs[1])
