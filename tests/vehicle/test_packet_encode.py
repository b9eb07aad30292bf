"""``mavsail.vehicle.packet.PacketEncoder``: the bytes ``msg.pack(codec)`` gives, and the state it leaves.

Every message type of the dialect is packed with random field values (hypothesis: integers over their
whole range and a little beyond, floats and doubles of any size, NaN and infinities included, strings
short, full and too long, arrays of their length and longer) by pymavlink and by the encoder, each on its
own copy of the message and its own codec with the same sequence number and ids. Where pymavlink packs,
the encoder must give the same bytes without calling pymavlink's pack, and leave the message's
attributes (its header, payload, buffer and CRC) and the codec as pack leaves them; where pymavlink
raises, the encoder raises the same exception. Then the cases chosen by hand: the all-zero payload cut
to one byte, the sequence number wrapping, values pymavlink refuses, what goes to pymavlink's own pack
(signing, MAVLink 1, a class that is not the dialect's own), a header something else refers to, and the
lockstep ground station and a live link packing with it.
"""

from __future__ import annotations

import copy
import inspect
import socket
import struct
from typing import Any

import pytest
from helpers.lockstep import STREAMING_TYPES, stream_for_30_s
from helpers.mavstate import attributes, same
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as M
from pymavlink.dialects.v20 import common as C

from mavsail.vehicle import packet
from mavsail.vehicle.harness import lockstep
from mavsail.vehicle.packet import PacketEncoder

_INT_RANGES = {"int8_t": 8, "int16_t": 16, "int32_t": 32, "int64_t": 64}


def _scalar(fieldtype: str, packable: bool) -> st.SearchStrategy[Any]:
    """A field's value: in its wire type's range (NaN and infinities for floats), or, unless ``packable``,
    also just beyond it (a double too big for a float, an integer one past either end)."""
    if fieldtype in ("float", "double"):
        values = st.floats(allow_nan=True, allow_infinity=True, width=32 if fieldtype == "float" else 64)
        if fieldtype == "float":
            values |= st.floats(-3.4e38, 3.4e38)  # doubles that pack rounded
        return values if packable else values | st.floats()
    bits = _INT_RANGES.get(fieldtype)
    if bits is not None:
        low, high = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    else:
        low, high = 0, (1 << int(fieldtype[4:-2])) - 1
    values = st.integers(low, high)
    return values if packable else values | st.sampled_from([low - 1, high + 1, 0.5, float("nan")])


def _field(fieldtype: str, array_length: int, packable: bool) -> st.SearchStrategy[Any]:
    if fieldtype == "char":
        return st.binary(max_size=array_length + 3)  # a string's bytes: short, full, or cut by pack
    if array_length:
        return st.lists(_scalar(fieldtype, packable), min_size=array_length, max_size=array_length + 2)
    return _scalar(fieldtype, packable)


def _arguments(cls: Any) -> st.SearchStrategy[dict[str, Any]]:
    """The keyword arguments of ``cls``: half the time all packable, else some perhaps not."""
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    return st.one_of(*(
        st.fixed_dictionaries({name: _field(fieldtype, lengths[name], packable)
                               for name, fieldtype in zip(cls.fieldnames, cls.fieldtypes, strict=True)})
        for packable in (True, False)))


def _codec_state(codec: Any) -> list[tuple[str, Any]]:
    """The values a codec (or its signing state) holds that pack could change: its numbers, flags, buffers
    and keys (its structs and streams aside, and the time it was made)."""
    plain = (int, float, str, bytes, bytearray, type(None))
    return [(name, _codec_state(value) if name == "signing" else same(value))
            for name, value in vars(codec).items()
            if name != "startup_time" and (name == "signing" or isinstance(value, plain))]


def _codec(seq: int, sysid: int, compid: int) -> M.MAVLink:
    codec = M.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    codec.seq = seq
    return codec


def _pymavlink_pack_forbidden(*args: Any, **kwargs: Any) -> bytes:
    raise AssertionError("the encoder handed a message pymavlink packs to pymavlink's pack")


def _outcome(pack: Any) -> tuple[str, Any]:
    try:
        return "packed", pack()
    except Exception as exc:  # what pymavlink raises is the reference
        return "raised", (type(exc), str(exc))


def _check_same_as_pymavlink(cls: Any, kwargs: dict[str, Any], seq: int, sysid: int, compid: int) -> None:
    try:
        theirs = cls(**copy.deepcopy(kwargs))
    except Exception:  # a value the class itself refuses (not a pack question)
        return
    ours = cls(**copy.deepcopy(kwargs))
    their_codec, our_codec = _codec(seq, sysid, compid), _codec(seq, sysid, compid)
    expected = _outcome(lambda: theirs.pack(their_codec))
    if expected[0] == "packed":
        ours.pack = _pymavlink_pack_forbidden  # an instance attribute: what the encoder's fallback would call
    got = _outcome(lambda: PacketEncoder(our_codec).encode(ours))
    vars(ours).pop("pack", None)
    assert got == expected, cls.msgname
    assert attributes(ours) == attributes(theirs), cls.msgname
    assert _codec_state(our_codec) == _codec_state(their_codec)


@pytest.mark.parametrize("msg_id", sorted(M.mavlink_map))
def test_every_message_type_packs_to_pymavlinks_bytes_and_state(msg_id: int):
    cls = M.mavlink_map[msg_id]
    assert packet._encoder(cls) is not packet._by_pymavlink, f"{cls.msgname} is packed by pymavlink"

    @settings(max_examples=8, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(kwargs=_arguments(cls), seq=st.integers(0, 255), sysid=st.integers(0, 255),
           compid=st.integers(0, 255))
    def check(kwargs: dict[str, Any], seq: int, sysid: int, compid: int) -> None:
        _check_same_as_pymavlink(cls, kwargs, seq, sysid, compid)

    check()


def _zero_arguments(cls: Any) -> dict[str, Any]:
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    return {name: (b"" if fieldtype == "char" else [0] * lengths[name] if lengths[name] else 0)
            for name, fieldtype in zip(cls.fieldnames, cls.fieldtypes, strict=True)}


@pytest.mark.parametrize("msg_id", sorted(M.mavlink_map))
def test_the_all_zero_payload_is_cut_to_one_byte_as_pymavlink_cuts_it(msg_id: int):
    cls = M.mavlink_map[msg_id]
    theirs, ours = cls(**_zero_arguments(cls)), cls(**_zero_arguments(cls))
    data = PacketEncoder(_codec(9, 1, 1)).encode(ours)
    assert data == theirs.pack(_codec(9, 1, 1))
    assert data[1] == 1 and len(data) == 10 + 1 + 2 and data[10] == 0
    assert attributes(ours) == attributes(theirs)


def test_the_sequence_number_wraps_as_a_link_advances_it():
    ours, theirs = _codec(254, 7, 1), _codec(254, 7, 1)
    encode = PacketEncoder(ours).encode
    seqs = []
    for _ in range(4):
        msg = M.MAVLink_attitude_message(1000, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
        data = encode(msg)
        assert data == copy.copy(msg).pack(theirs)
        seqs.append(data[4])
        for codec in (ours, theirs):
            codec.seq = (codec.seq + 1) % 256  # as Link.send and MAVLink.send advance it
    assert seqs == [254, 255, 0, 1]
    assert ours.seq == theirs.seq == 2


def test_the_codecs_identity_is_read_at_each_call():
    codec = _codec(0, 1, 1)
    encode = PacketEncoder(codec).encode
    for sysid, compid in ((1, 1), (42, 1), (255, 190), (3, 0)):
        codec.srcSystem, codec.srcComponent = sysid, compid
        msg = M.MAVLink_heartbeat_message(1, 2, 3, 4, 5, 3)
        data = encode(msg)
        assert (data[5], data[6]) == (sysid, compid)
        assert (msg.get_srcSystem(), msg.get_srcComponent()) == (sysid, compid)
        assert data == copy.copy(msg).pack(_codec(0, sysid, compid))


_REFUSED = [
    (M.MAVLink_named_value_int_message, (0, b"BIG", 2**40)),  # int32 overflow
    (M.MAVLink_debug_message, (0, float("nan"), 1.0)),  # NaN in a uint8 field
    (M.MAVLink_debug_message, (0, 1.5, 1.0)),  # a float in an int field
    (M.MAVLink_debug_message, (0, -1, 1.0)),  # below uint8
    (M.MAVLink_debug_message, (0, "1", 1.0)),  # a str in an int field
    (M.MAVLink_debug_message, (0, None, 1.0)),
    (M.MAVLink_attitude_message, (1000, 1e300, 0.0, 0.0, 0.0, 0.0, 0.0)),  # too big for a float
    (M.MAVLink_attitude_message, (1000, "0.5", 0.0, 0.0, 0.0, 0.0, 0.0)),
    (M.MAVLink_servo_output_raw_message, (0, 0, *range(8), 70000)),  # above uint16
    (M.MAVLink_battery_status_message, (0, 0, 0, 0, [0] * 9, 0, 0, 0, 0)),  # an array one short
    (M.MAVLink_battery_status_message, (0, 0, 0, 0, None, 0, 0, 0, 0)),  # not an array
]


@pytest.mark.parametrize(("cls", "args"), _REFUSED, ids=lambda v: getattr(v, "msgname", ""))
def test_a_value_pymavlink_refuses_raises_what_it_raises_and_changes_nothing(cls: Any, args: tuple):
    theirs, ours = cls(*copy.deepcopy(args)), cls(*copy.deepcopy(args))
    before = attributes(ours)
    with pytest.raises(Exception) as expected:
        theirs.pack(_codec(0, 1, 1))
    with pytest.raises(type(expected.value)) as got:
        PacketEncoder(_codec(0, 1, 1)).encode(ours)
    assert str(got.value) == str(expected.value)
    assert isinstance(got.value, (struct.error, TypeError, OverflowError, IndexError))
    assert attributes(ours) == attributes(theirs) == before


def test_a_string_field_packs_its_bytes_as_pymavlink_does():
    for text in (b"", b"ok", b"x" * 49, b"y" * 50, b"z" * 60, "héllo".encode(), b"\xff\xfe\x00a"):
        theirs, ours = (M.MAVLink_statustext_message(6, text, 3, 1) for _ in range(2))
        assert PacketEncoder(_codec(5, 1, 1)).encode(ours) == theirs.pack(_codec(5, 1, 1)), text
        assert attributes(ours) == attributes(theirs)
    wrong = M.MAVLink_statustext_message(6, b"ok")
    wrong._text_raw = "a str where pack wants bytes"
    with pytest.raises(struct.error):
        PacketEncoder(_codec(0, 1, 1)).encode(wrong)


def test_arrays_of_any_sequence_type_pack_as_pymavlink_packs_them():
    for voltages in ([3700] * 10, tuple(range(10)), range(4000, 4012), [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]):
        theirs, ours = (M.MAVLink_battery_status_message(0, 0, 0, 0, voltages, 0, 0, 0, 0) for _ in range(2))
        assert PacketEncoder(_codec(0, 1, 1)).encode(ours) == theirs.pack(_codec(0, 1, 1))
        assert attributes(ours) == attributes(theirs)


def _signing_codec() -> M.MAVLink:
    codec = _codec(3, 1, 1)
    codec.signing.secret_key = b"k" * 32
    codec.signing.sign_outgoing = True
    codec.signing.link_id = 2
    codec.signing.timestamp = 123456
    return codec


def test_signing_mavlink1_and_classes_not_the_dialects_own_go_to_pymavlinks_pack():
    msg = M.MAVLink_attitude_message(1000, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    ours, theirs = _signing_codec(), _signing_codec()
    signed = PacketEncoder(ours).encode(copy.copy(msg))
    assert signed == copy.copy(msg).pack(theirs) and signed[2] == M.MAVLINK_IFLAG_SIGNED
    assert ours.signing.timestamp == theirs.signing.timestamp == 123457

    v1 = PacketEncoder(_codec(0, 1, 1)).encode(copy.copy(msg), force_mavlink1=True)
    assert v1 == copy.copy(msg).pack(_codec(0, 1, 1), force_mavlink1=True) and v1[0] == M.PROTOCOL_MARKER_V1

    class Subclass(M.MAVLink_attitude_message):
        pass

    other_dialect = C.MAVLink_attitude_message(1000, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    for foreign in (Subclass(1000, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6), other_dialect):
        assert packet._encoder(type(foreign)) is packet._by_pymavlink
        assert PacketEncoder(_codec(0, 1, 1)).encode(foreign) == msg.pack(_codec(0, 1, 1))


def test_a_header_something_else_refers_to_is_left_alone_as_pack_leaves_it():
    msg = M.MAVLink_attitude_message(1000, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    encode = PacketEncoder(_codec(0, 1, 1)).encode
    encode(msg)
    held = msg.get_header()
    twin = copy.copy(msg)  # shares the header, as copies do
    before = vars(held).copy()
    encode(msg)
    PacketEncoder(_codec(9, 5, 6)).encode(twin)
    assert vars(held) == before
    assert msg.get_header() is not held and twin.get_header() is not held
    assert msg.get_header() is not twin.get_header()
    assert (msg.get_seq(), msg.get_srcSystem(), twin.get_seq(), twin.get_srcSystem()) == (0, 1, 9, 5)


def test_the_lockstep_ground_station_packs_both_ways_without_pymavlinks_pack(monkeypatch):
    vehicle, gcs = lockstep()
    for cls in M.mavlink_map.values():
        packet._encoder(cls)  # made now: each is checked once against pymavlink's pack

    def no_pymavlink_pack(self: Any, *args: Any, **kwargs: Any) -> bytes:
        raise AssertionError(f"{self.get_type()} packed by pymavlink")

    monkeypatch.setattr(M.MAVLink_message, "_pack", no_pymavlink_pack)
    assert STREAMING_TYPES <= stream_for_30_s(gcs)


@pytest.mark.udp
def test_a_live_link_sends_what_pymavlink_packs_with_its_sequence_numbers():
    from mavsail.shell.links import open_link

    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.bind(("127.0.0.1", 0))
    listener.settimeout(2.0)
    link = open_link(f"udpout:127.0.0.1:{listener.getsockname()[1]}", 0)
    reference = _codec(0, 1, 1)
    try:
        for i in range(300):
            msg = M.MAVLink_attitude_message(i, 0.1 * i, 0.0, 0.0, 0.0, 0.0, 0.0)
            expected = copy.copy(msg).pack(reference)
            reference.seq = (reference.seq + 1) % 256
            assert link.send(msg) == expected
            assert listener.recv(65535) == expected
            assert bytes(msg.get_msgbuf()) == expected
    finally:
        link.close()
        listener.close()
    assert link.counters.tx_messages == 300


def test_the_generated_encoders_read_the_fields_pymavlinks_generated_pack_reads():
    """What the encoder packs is what pymavlink's own pack reads (``self.<name>`` or a string's raw bytes),
    seen in its source: a pymavlink that keeps a field elsewhere would fail here, not pack old values."""
    for cls in (M.MAVLink_statustext_message, M.MAVLink_param_value_message,
                M.MAVLink_battery_status_message):
        source = inspect.getsource(cls.pack)
        for expression in packet._pack_arguments(cls, packet._layout(cls).sample()).split(", "):
            assert expression.replace("msg.", "self.") in source, (cls.msgname, expression)
