"""PacketDecoder leaves its pymavlink parser in the state the parser's own parse_char would leave it."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.vehicle.packet import PacketDecoder


def _feed(parser: mavlink.MAVLink, data: bytes, decoder: PacketDecoder | None) -> str | None:
    try:
        msg = decoder.decode(data) if decoder is not None else None
        if msg is None:
            msg = parser.parse_char(data)
    except mavlink.MAVError:
        return "MAVError"
    return None if msg is None else msg.get_type()


def test_a_bad_marker_after_a_decoded_packet_is_reported_as_the_parser_reports_it() -> None:
    """A strict parser raises on a bad marker, then stays quiet on the next one until a packet comes."""
    tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    packet = mavlink.MAVLink_heartbeat_message(1, 2, 3, 4, 5, 3).pack(tx)
    outcomes = []
    for use_decoder in (False, True):
        parser = mavlink.MAVLink(None)
        decoder = PacketDecoder(parser) if use_decoder else None
        got = [_feed(parser, data, decoder) for data in (b"\x00", packet, b"\x00")]
        outcomes.append((got, parser.total_receive_errors, parser.have_prefix_error, parser.expected_length,
                         parser.total_packets_received, parser.total_bytes_received))
    assert outcomes[0][0] == ["MAVError", "HEARTBEAT", "MAVError"]
    assert outcomes[1] == outcomes[0]
