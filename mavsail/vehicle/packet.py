"""Pack and decode whole MAVLink 2 packets exactly as pymavlink does, for a fraction of its cost.

Every message the boat sends is packed into a MAVLink 2 packet, and in lockstep
(:mod:`mavsail.vehicle.harness`) decoded again into the message object a ground station's pymavlink would
make of it. pymavlink does both through generic steps: ``msg.pack(codec)`` packs the fields, then
``MAVLink_message._pack`` trims the payload byte by byte, makes and packs a header object and runs a CRC
object; ``MAVLink.parse_char`` buffers the bytes, finds the marker and the length, slices, then
``MAVLink.decode`` unpacks and calls the message class's ``__init__`` chain. Here each message type gets,
at its first use, one function made from its class's metadata (field order, array lengths, struct, CRC
extra) that does its whole packet at once. Both are compared with pymavlink, message type by message type
over the whole dialect (``tests/vehicle/test_packet_encode.py``, ``tests/vehicle/test_packet_decode.py``).

:class:`PacketEncoder` gives the bytes ``msg.pack(codec)`` gives, and leaves the message as pack leaves it
(a new header, its payload, buffer and CRC), for an unsigned MAVLink 2 codec and a message class of the
dialect.
Anything else (signing on, MAVLink 1, a class it does not know, a value the struct refuses) goes to
pymavlink's own pack, which answers (or raises) as it always did.

:class:`PacketDecoder` does the checks pymavlink does on an unsigned MAVLink 2 packet of a known message id
(marker, incompatibility flags, length, the CRC over the header and payload with the CRC extra) and builds
the message ``decode`` builds: the payload zero-padded or cut to the message's size, unpacked with the
message's own ``struct``, the fields in declaration order (arrays as fresh lists, strings cut at their
first NUL), header, buffer, payload and CRC set as pymavlink sets them. A message type whose ``__init__``
only stores its arguments is built without it, its attributes set in the order ``__init__`` sets them
(every other value it stores is the same for every message of the type); one that derives attributes
from its arguments (the text of a string field) is built by calling its class. A packet it does not take
(signed, MAVLink 1, unknown, short, corrupted or followed by more bytes, or a parser with a signing key, a
callback or bytes in its buffer) gives None and the caller hands it to pymavlink's parser.
"""

from __future__ import annotations

import operator
import struct
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

_HEADER_LEN = mavlink.HEADER_LEN_V2
_MIN_PACKET_LEN = _HEADER_LEN + 2  # header and CRC around an empty payload
_MARKER = mavlink.PROTOCOL_MARKER_V2
#: the MAVLink 2 header after its marker: length, incompatibility and compatibility flags, sequence, system,
#: component, the message id's low 16 and high 8 bits
_HEADER_TAIL = struct.Struct("<BBBBBBHB")
_CRC = struct.Struct("<H")


def _crc16(data: bytes, crc: int) -> int:
    """CRC-16/MCRF4XX of ``data`` continued from ``crc``, as pymavlink computes it."""
    accumulator = mavlink.x25crc()
    accumulator.crc = crc
    accumulator.accumulate(data)
    return int(accumulator.crc)


_crc = mavlink.mcrf4xx if mavlink.mcrf4xx is not None else _crc16

#: the header's attributes in the order its constructor sets them (the order ``vars`` shows them in)
_HEADER_ATTRIBUTES = tuple(vars(mavlink.MAVLink_header(0)))


def _header_source(values: dict[str, str]) -> str:
    """Source lines binding ``header`` to a new ``MAVLink_header`` whose attributes are ``values`` (their
    Python expressions), made as its constructor makes it but without the call."""
    if set(values) != set(_HEADER_ATTRIBUTES):  # a pymavlink whose header has other attributes
        keywords = ", ".join(f"{name}={value}" for name, value in values.items())
        return f"    header = MAVLink_header({keywords})\n"
    lines = ["    header = new(MAVLink_header)"]
    lines += [f"    header.{name} = {values[name]}" for name in _HEADER_ATTRIBUTES]
    return "\n".join(lines) + "\n"


def _compile(source: str, name: str, namespace: dict[str, Any]) -> Callable[..., Any]:
    """The function ``name`` that the generated ``source`` defines, its other names bound from ``namespace``
    (``new`` and ``MAVLink_header`` as well)."""
    scope = {"new": object.__new__, "MAVLink_header": mavlink.MAVLink_header, **namespace}
    code = compile(source, f"<mavsail.vehicle.packet {name} {namespace.get('msgname', '')}>", "exec")
    exec(code, scope)  # noqa: S102 - source made here from the dialect's identifiers and numbers
    return scope[name]


class _Layout:
    """How one message type's payload becomes the arguments of its class, as ``MAVLink.decode`` does it."""

    __slots__ = ("cls", "unpack", "size", "crc_extra", "fields", "strings", "tips")

    def __init__(self, cls: Any) -> None:
        self.cls = cls
        self.unpack = cls.unpacker.unpack
        self.size: int = cls.unpacker.size
        self.crc_extra = bytes([cls.crc_extra])
        orders, lengths = list(cls.orders), list(cls.lengths)
        #: per declared field, where it starts in the unpacked tuple and how many items it takes there
        self.tips = [(sum(lengths[:order]), lengths[order]) for order in orders]
        self.fields = self._fields(orders, lengths)
        sample = self.fields(self.unpack(bytes(self.size)))
        #: which arguments are strings (cut at the first NUL); fixed by the message's struct format
        self.strings = tuple(i for i, value in enumerate(sample) if isinstance(value, bytes))

    def _fields(self, orders: list[int], lengths: list[int]) -> Callable[[tuple[Any, ...]], Any]:
        """The unpacked wire-order tuple to the arguments in declaration order."""
        if sum(lengths) == len(lengths):  # no arrays: a reordering
            if orders == list(range(len(orders))):
                return tuple
            if len(orders) == 1:
                return lambda unpacked: (unpacked[orders[0]],)
            return operator.itemgetter(*orders)
        plan = self.tips

        def with_arrays(unpacked: tuple[Any, ...]) -> list[Any]:
            out = []
            for tip, length in plan:
                field = unpacked[tip]
                out.append(field if length == 1 or isinstance(field, bytes)
                           else list(unpacked[tip:tip + length]))
            return out

        return with_arrays

    def arguments(self, payload: bytes) -> list[Any]:
        """The arguments of the class for ``payload`` (exactly the message's size), as decode passes them."""
        fields = list(self.fields(self.unpack(payload)))
        for i in self.strings:
            fields[i] = fields[i].rstrip(b"\x00")
        return fields

    def sample(self) -> Any:
        """A message of this type whose payload bytes are all non-zero (every string full), or None if the
        class refuses it."""
        try:
            return self.cls(*self.arguments(bytes(i % 251 + 1 for i in range(self.size))))
        except Exception:  # a class that validates its arguments: left to pymavlink
            return None


_LAYOUTS: dict[Any, _Layout] = {}


def _layout(cls: Any) -> _Layout:
    layout = _LAYOUTS.get(cls)
    if layout is None:
        layout = _LAYOUTS[cls] = _Layout(cls)
    return layout


# --- packing ---------------------------------------------------------------------------------------------

def _by_pymavlink(msg: Any, codec: mavlink.MAVLink) -> bytes:
    return msg.pack(codec)


#: what pack does after the generated per-type part packs the fields: the payload's trailing zeros dropped
#: (one byte always stays), the header, the CRC over header and payload continued with the CRC extra, the
#: message's header, payload, buffer and CRC replaced
_ENCODE_SOURCE = '''
def encode(msg, codec):
    payload = pack_payload({arguments})
    body = payload if payload[-1] else payload.rstrip(b"\\x00") or payload[:1]
    mlen = len(body)
    seq = codec.seq
    src_system = codec.srcSystem
    src_component = codec.srcComponent
    msg_id = msg._header.msgId
    tail = pack_tail(mlen, 0, 0, seq, src_system, src_component, msg_id & 0xFFFF, msg_id >> 16) + body
    crc = crc16(tail + crc_extra, 0xFFFF)
    packet = marker + tail + pack_crc(crc)
{header}    msg._payload = body
    msg._header = header
    msg._msgbuf = bytearray(packet)
    msg._crc = crc
    return packet
'''


def _pack_arguments(cls: Any, sample: Any) -> str:
    """The expressions pack packs, in wire order: each field (a string field's raw bytes where the class
    keeps them apart from its text), each item of an array."""
    expressions = []
    for name, length in zip(cls.ordered_fieldnames, cls.lengths, strict=True):
        if length > 1:
            expressions += [f"msg.{name}[{i}]" for i in range(length)]
        else:
            raw = f"_{name}_raw"
            expressions.append(f"msg.{raw if raw in vars(sample) else name}")
    return ", ".join(expressions)


def _make_encoder(cls: Any) -> Callable[[Any, mavlink.MAVLink], bytes]:
    """The generated encoder of ``cls``, checked once against pymavlink's pack; pymavlink's pack for a class
    that is not the dialect's own or that the generated one does not pack as pymavlink does."""
    if mavlink.mavlink_map.get(getattr(cls, "id", None)) is not cls:  # a subclass, another dialect's
        return _by_pymavlink
    layout = _layout(cls)
    sample = layout.sample()
    if sample is None:
        return _by_pymavlink
    header = _header_source({"mlen": "mlen", "seq": "seq", "srcSystem": "src_system",
                             "srcComponent": "src_component", "msgId": "msg_id", "incompat_flags": "0",
                             "compat_flags": "0"})
    source = _ENCODE_SOURCE.format(arguments=_pack_arguments(cls, sample), header=header)
    encode = _compile(source, "encode", {
        "msgname": cls.msgname, "pack_payload": cls.unpacker.pack, "pack_tail": _HEADER_TAIL.pack,
        "crc16": _crc, "crc_extra": bytes([cls.crc_extra]), "pack_crc": _CRC.pack,
        "marker": bytes([_MARKER])})
    probe = mavlink.MAVLink(None, srcSystem=2, srcComponent=3)
    probe.seq = 1
    try:
        same = encode(layout.sample(), probe) == sample.pack(probe)
    except Exception:
        same = False
    return encode if same else _by_pymavlink


_ENCODERS: dict[Any, Callable[[Any, mavlink.MAVLink], bytes]] = {}


def _encoder(cls: Any) -> Callable[[Any, mavlink.MAVLink], bytes]:
    encoder = _ENCODERS.get(cls)
    if encoder is None:
        encoder = _ENCODERS[cls] = _make_encoder(cls)
    return encoder


class PacketEncoder:
    """Packs messages as ``msg.pack(codec)`` would for ``codec`` (a pymavlink ``MAVLink``), reading its seq,
    srcSystem, srcComponent and signing at each call; like pack, it does not advance the seq."""

    def __init__(self, codec: mavlink.MAVLink) -> None:
        self.codec = codec

    def encode(self, msg: Any, force_mavlink1: bool = False) -> bytes:
        """The bytes of ``msg`` packed for the codec, exactly ``msg.pack(codec, force_mavlink1)``; raises
        what that raises for a value it cannot pack (struct.error, OverflowError, TypeError, IndexError)."""
        codec = self.codec
        if force_mavlink1 or codec.signing.sign_outgoing:
            return msg.pack(codec, force_mavlink1=force_mavlink1)
        encode = _ENCODERS.get(type(msg)) or _encoder(type(msg))
        try:
            return encode(msg, codec)
        except Exception:  # a value the struct refuses: pymavlink's pack raises it, leaving what it leaves
            return msg.pack(codec)


# --- decoding --------------------------------------------------------------------------------------------

#: the checks and construction decode does, for one message type whose ``__init__`` only stores
_DECODE_SOURCE = '''
def decode(packet, n):
    covered = packet[1:n - 2]  # what the CRC covers: the header after its marker, and the payload
    crc = packet[n - 2] | packet[n - 1] << 8
    if crc16(covered + crc_extra, 0xFFFF) != crc:
        return None
    # the payload zero-padded (or cut) to the message's size
    unpacked = unpack_from(covered if n >= untrimmed else covered + padding, 9)
    msgbuf = bytearray(packet)
{header}    msg = new(cls)
{attributes}
    return msg
'''


def _attributes(layout: _Layout) -> tuple[dict[str, str], dict[str, Any]] | None:
    """Each attribute a message of the layout's class has after decode, in the order its ``__init__`` sets
    them, with the expression of its value in ``_DECODE_SOURCE``, and the values that are the same for every
    message of the class (named ``constant_N`` there); None if ``__init__`` does more than store its
    arguments and such values (then the class must be called)."""
    cls = layout.cls
    arguments = [object() for _ in cls.fieldnames]
    try:
        made = vars(cls(*arguments))
    except Exception:  # an __init__ that works on its arguments
        return None
    zeros = layout.fields(layout.unpack(bytes(layout.size)))
    fields: dict[int, str] = {}  # by the id of the argument the field's value was passed as
    for i, (tip, length) in enumerate(layout.tips):
        if length == 1 or isinstance(zeros[i], bytes):
            cut = ".rstrip(b'\\x00')" if i in layout.strings else ""
            fields[id(arguments[i])] = f"unpacked[{tip}]{cut}"
        else:
            fields[id(arguments[i])] = f"list(unpacked[{tip}:{tip + length}])"
    decoded = {"_header": "header", "_msgbuf": "msgbuf", "_crc": "crc", "_signed": "False",
               "_payload": "msgbuf[6:n - 2]"}  # sic: pymavlink's decode takes the payload from byte 6
    values: dict[str, str] = {}
    constants: dict[str, Any] = {}
    for name, value in made.items():
        if not name.isidentifier():
            return None
        if name in decoded:
            values[name] = decoded[name]
        elif id(value) in fields:  # the arguments are alive, so no other object has their ids
            values[name] = fields.pop(id(value))
        elif value is None or type(value) in (bool, int, str) or value is cls.fieldnames:
            values[name] = f"constant_{len(constants)}"
            constants[values[name]] = value
        else:
            return None
    return (values, constants) if not fields else None


def _make_decoder(layout: _Layout) -> Callable[[bytes, int], Any]:
    """The whole-packet decoder of the layout's message type: ``(packet, its length)`` to the message, or
    None if its CRC is wrong (or, for a class that must be called, pymavlink would refuse the payload)."""
    attributes = _attributes(layout)
    if attributes is None:
        return _calling_decoder(layout)
    values, constants = attributes
    cls = layout.cls
    header = _header_source({"mlen": "packet[1]", "seq": "packet[4]", "srcSystem": "packet[5]",
                             "srcComponent": "packet[6]", "msgId": str(cls.id), "incompat_flags": "packet[2]",
                             "compat_flags": "packet[3]"})
    assignments = "\n".join(f"    msg.{name} = {value}" for name, value in values.items())
    source = _DECODE_SOURCE.format(header=header, attributes=assignments)
    return _compile(source, "decode", {"msgname": cls.msgname, "cls": cls, "crc16": _crc,
                                       "crc_extra": layout.crc_extra, "unpack_from": cls.unpacker.unpack_from,
                                       "padding": bytes(layout.size),
                                       "untrimmed": _MIN_PACKET_LEN + layout.size, **constants})


def _calling_decoder(layout: _Layout) -> Callable[[bytes, int], Any]:
    """A decoder that calls the message class with the fields, then sets what decode sets after."""
    size = layout.size

    def decode(packet: bytes, n: int) -> Any:
        crc = packet[n - 2] | packet[n - 1] << 8
        if _crc(layout.crc_extra, _crc(packet[1:n - 2], 0xFFFF)) != crc:
            return None
        try:
            msg = layout.cls(*layout.arguments((packet[_HEADER_LEN:n - 2] + bytes(size))[:size]))
        except Exception:  # what pymavlink reports as bad data: let it
            return None
        msgbuf = bytearray(packet)
        msg._signed = False
        msg._msgbuf = msgbuf
        msg._payload = msgbuf[6:n - 2]  # sic: pymavlink's decode takes the payload from byte 6
        msg._crc = crc
        msg._header = mavlink.MAVLink_header(layout.cls.id, packet[2], packet[3], packet[1], packet[4],
                                             packet[5], packet[6])
        return msg

    return decode


_DECODERS: dict[int, Callable[[bytes, int], Any]] = {}


def _decoder(msg_id: int) -> Callable[[bytes, int], Any] | None:
    decoder = _DECODERS.get(msg_id)
    if decoder is None:
        cls = mavlink.mavlink_map.get(msg_id)
        if cls is None:
            return None
        decoder = _DECODERS[msg_id] = _make_decoder(_layout(cls))
    return decoder


class PacketDecoder:
    """Decodes whole packets for ``parser`` (a pymavlink ``MAVLink``), counting them in its totals as its
    own ``parse_char`` would; what it does not decode is left to ``parser``."""

    def __init__(self, parser: mavlink.MAVLink) -> None:
        self.parser = parser

    def decode(self, packet: bytes) -> Any:
        """The message in ``packet`` (one whole unsigned MAVLink 2 packet), or None to leave it to the
        parser (see the module's docstring for which packets those are)."""
        n = len(packet)
        if n < _MIN_PACKET_LEN or packet[0] != _MARKER or packet[2] != 0 or packet[1] + _MIN_PACKET_LEN != n:
            return None
        parser = self.parser
        if parser.signing.secret_key is not None or parser.callback is not None or (
                len(parser.buf) != parser.buf_index):  # its buf_len(), inline: bytes it holds
            return None
        msg_id = packet[7] | packet[8] << 8 | packet[9] << 16
        decode = _DECODERS.get(msg_id) or _decoder(msg_id)
        if decode is None:
            return None
        msg = decode(packet, n)
        if msg is not None:
            parser.total_bytes_received += n
            parser.total_packets_received += 1
            # the parser's state after a whole packet: a later bad marker is reported again, not swallowed
            parser.have_prefix_error = False
            parser.expected_length = _MIN_PACKET_LEN
        return msg
