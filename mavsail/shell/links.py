"""Links: one object per ground-station connection, between the vehicle protocol and a socket.

A link owns its socket(s), a pymavlink ``MAVLink`` codec (parser state and its own outgoing sequence
numbers) and counters of what its client sent. Every datagram is parsed with the generated codec in
robust mode; a malformed, truncated or CRC-bad datagram is counted and dropped, never raised, and a
message whose id is not in the ardupilotmega dialect (its CRC cannot be checked) is counted and dropped.

Link URLs use pymavlink's spellings:

- ``udpout:HOST:PORT`` sends to the address (where QGroundControl and MAVProxy listen) and accepts
  the replies that come back to the sending socket;
- ``udpin:HOST:PORT`` listens, learns its peer from the first packet it accepts and sends nothing before;
- ``tcpin:HOST:PORT`` listens for TCP clients and serves every accepted client.

This project never talks off the machine: any host that is not a loopback address is refused.

MAVLink 2 signing (``set_signing_key``): every packet sent is signed, and unsigned or badly signed packets
are dropped and counted (``rx_bad_signature``), except RADIO_STATUS, which ArduPilot accepts unsigned.
Signatures are checked by a :class:`~mavsail.shell.signing.SigningState` (the replay rules), which the
links of one boat share (``share_signing``), not by pymavlink's ``check_signature``: that one records a
stream's timestamp before it checks the signature.

A ``udpin`` link answers the address that last sent a packet it accepted (good CRC, a known message and,
with signing on, a good signature): a stray or forged datagram from another socket does not move it.

A poor radio: what is sent and received passes the link's ``down`` and ``up`` fault pipelines
(:mod:`mavsail.shell.faults`), set by the URL's query (``udpout:127.0.0.1:14550?loss=20``), by
``mavsail run --loss/--latency/--jitter`` (every link), :meth:`Link.impair` or :meth:`Link.set_faults`
while the boat runs; delays run on ``wall_s``, outages on ``sim_s``, and what waits is let go by
:meth:`Link.release`.
``outbound_filter`` / ``inbound_filter`` (``bytes -> list[bytes]``) come first, a seam for tests.
"""

from __future__ import annotations

import errno
import logging
import math
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from mavsail.shell.faults import FaultError, FaultPipeline, Impairment, LinkFaults, parse_faults
from mavsail.shell.linkurl import LINK_KINDS, LinkAddress, LinkError, is_loopback, parse_link_url
from mavsail.shell.signing import (
    SIGNING_EPOCH_UNIX_S,
    SIGNING_KEY_BYTES,
    SigningState,
    VerifyingCodec,
    apply_signing,
    signing_key_from_passphrase,
    unix_to_ticks,
)
from mavsail.vehicle.packet import PacketEncoder

logger = logging.getLogger(__name__)

_MAX_DATAGRAM_BYTES = 65535
#: ``tcpin`` clients served at once by default (``mavsail run --tcp-clients``)
DEFAULT_TCP_CLIENTS = 8
#: when a ``tcpin`` link is full, a client that sent no packet for this long makes room for a newcomer
TCP_SILENT_S = 10.0
#: datagrams one ``read`` takes from a socket, so that a flood cannot starve the physics and telemetry
MAX_DATAGRAMS_PER_READ = 64
_MAX_TCP_BACKLOG_BYTES = 256 * 1024

DatagramFilter = Callable[[bytes], list[bytes]]

# re-exported: what links are opened with, their faults, and the signing constants
__all__ = ["LINK_KINDS", "FaultError", "Impairment", "LinkAddress", "LinkError", "parse_link_url",
           "SIGNING_EPOCH_UNIX_S", "SIGNING_KEY_BYTES", "signing_key_from_passphrase"]

@dataclass
class LinkCounters:
    """What went through one link; ``rx_*`` counts what the client sent, ``tx_*`` what the vehicle sent."""

    rx_datagrams: int = 0
    rx_bytes: int = 0
    rx_messages: int = 0
    rx_malformed: int = 0
    rx_unknown: int = 0
    rx_bad_signature: int = 0
    tx_messages: int = 0
    tx_bytes: int = 0
    tx_no_peer: int = 0
    tx_errors: int = 0
    tx_unencodable: int = 0
    by_type: dict[str, int] = field(default_factory=dict)


def _identity(data: bytes) -> list[bytes]:
    return [data]


def _new_codec(src_system: int) -> VerifyingCodec:
    codec = VerifyingCodec(None, srcSystem=src_system, srcComponent=1)
    codec.robust_parsing = True
    return codec


def _reset_parser(codec: mavlink2.MAVLink) -> None:
    codec.buf = bytearray()
    codec.buf_index = 0
    codec.expected_length = mavlink2.HEADER_LEN_V1 + 2


class Link:
    """One ground-station connection: parse what arrives, pack and send what the vehicle says.

    Parameters
    ----------
    address
        Where to send or listen (loopback only).
    number
        The link number the vehicle sees (``Vehicle.receive(..., link=number)``).
    src_system
        The initial MAVLink system id packed into outgoing messages (``set_src_system`` follows
        ``SYSID_THISMAV``). The component id is always 1.
    """

    #: a byte stream (TCP): its faults keep order and lose nothing but what an outage cuts
    stream = False

    def __init__(self, address: LinkAddress, number: int, src_system: int = 1) -> None:
        self.address = address
        self.number = number
        self.counters = LinkCounters()
        self.outbound_filter: DatagramFilter = _identity
        self.inbound_filter: DatagramFilter = _identity
        #: the wall clock delays are measured on, and the clock outages are scheduled on (the boat's
        #: simulated seconds since boot): the loop hands over its own
        self.wall_s: Callable[[], float] = time.monotonic
        self.sim_s: Callable[[], float] = time.monotonic
        self.faults = LinkFaults()
        self._fault_seed = 0
        self._down = FaultPipeline(stream=self.stream)
        self._up = FaultPipeline(stream=self.stream)
        self._codec = _new_codec(src_system)
        self._encoder = PacketEncoder(self._codec)
        self._signing = SigningState()
        self._unencodable_logged: set[str] = set()

    def impair(self, impairment: Impairment) -> None:
        """Apply ``impairment`` to everything sent and received from now on, each way."""
        self.set_faults(impairment.faults(self.stream), seed=impairment.seed)

    def set_faults(self, faults: LinkFaults | str, seed: int | None = None) -> None:
        """Use ``faults`` from now on, also while the boat runs; what already waits keeps its time.

        A string is a URL query (``down.loss=50&up.loss=0``) over the current settings; a :class:`LinkFaults`
        replaces them. Draws are seeded by ``faults.seed``, else ``seed``, else the last seed (at first 0),
        with the link number and direction. Counters go on counting.

        Raises
        ------
        FaultError
            A bad setting, or one a TCP stream cannot have; nothing changes.
        """
        if isinstance(faults, str):  # the parser refuses what a stream cannot have, naming the key
            faults = parse_faults(faults, stream=self.stream, base=self.faults)
        elif self.stream and (problems := faults.stream_problems()):
            raise FaultError(f"a TCP stream cannot have {', '.join(problems)}")
        if seed is not None:
            self._fault_seed = seed
        link_seed = faults.seed if faults.seed is not None else self._fault_seed
        self._down.configure(faults.down, seed=f"{link_seed}:{self.number}:down", stream_checked=True)
        self._up.configure(faults.up, seed=f"{link_seed}:{self.number}:up", stream_checked=True)
        self.faults = faults

    def fault_report(self) -> dict[str, dict[str, Any]]:
        """Per direction, the settings (in the URL's spelling) and what the faults did to the datagrams."""
        return {"down": self._down.report(), "up": self._up.report()}

    def next_release_wall_s(self) -> float:
        """The wall time the next delayed datagram is due (``inf`` when none waits)."""
        return min(self._down.next_deadline(), self._up.next_deadline())

    def release(self, now_wall_s: float) -> list[mavlink2.MAVLink_message]:
        """Send the delayed datagrams due by ``now_wall_s``; decode and return the received ones due."""
        for datagram in self._down.due(now_wall_s):
            self._write(datagram)
        messages: list = []
        for data, (codec, whole, source) in self._up.due_tagged(now_wall_s):
            if self._codec_alive(codec):
                messages.extend(self._parse(codec, data, whole, source))
        return messages

    def _codec_alive(self, codec: Any) -> bool:
        return True

    def _receive(self, codec: mavlink2.MAVLink, data: bytes, whole_datagram: bool,
                 source: Any = None) -> list:
        """What arrived, through ``inbound_filter`` and the uplink's faults: decoded when it is due.

        ``source``: where it came from, handed to :meth:`_accepted_from` with what it held.
        """
        self.counters.rx_bytes += len(data)
        messages: list = []
        now_s = None
        for chunk in self.inbound_filter(data):
            if now_s is None and self._up.pass_through(chunk):  # no uplink fault, nothing waiting
                messages.extend(self._parse(codec, chunk, whole_datagram, source))
                continue
            if now_s is None:
                now_s = self.wall_s()
            self._up.submit(chunk, now_s, tag=(codec, whole_datagram, source), outage_s=self.sim_s())
        return messages if now_s is None else messages + self.release(now_s)

    def _emit(self, datagram: bytes) -> None:
        if self._down.pass_through(datagram):  # every datagram of a link without faults: no clock read
            self._write(datagram)
            return
        now_s = self.wall_s()
        self._down.submit(datagram, now_s, outage_s=self.sim_s())
        for due in self._down.due(now_s):
            self._write(due)

    @property
    def signing_key(self) -> bytes | None:
        """The MAVLink 2 signing key in use, or None when the link does not sign."""
        return self._signing.key

    @property
    def signing(self) -> SigningState:
        """The signing state (key, timestamp, replay table) this link uses, maybe shared with others."""
        return self._signing

    def share_signing(self, state: SigningState) -> None:
        """Use ``state`` (one per boat): its key, and one replay table for every link that shares it."""
        self._signing = state
        for codec in self._codecs():
            apply_signing(codec, state, self.number)

    def set_signing_key(self, key: bytes | None, now_unix_s: float) -> None:
        """Sign all sent from now on with ``key`` (32 bytes) and drop unsigned input; None stops signing.

        ``now_unix_s`` moves the signing timestamp up to at least that time (it follows the wall clock).
        """
        if key is not None and len(key) != SIGNING_KEY_BYTES:
            raise ValueError(f"a signing key is {SIGNING_KEY_BYTES} bytes, got {len(key)}")
        self._signing.set_key(key, unix_to_ticks(now_unix_s))
        for codec in self._codecs():
            apply_signing(codec, self._signing, self.number)

    def _codecs(self) -> list[mavlink2.MAVLink]:
        return [self._codec]

    # -- what the loop uses -----------------------------------------------------------------------------
    def sockets(self) -> list[socket.socket]:
        """The sockets to wait on for reading."""
        raise NotImplementedError

    def read(self, sock: socket.socket) -> list[mavlink2.MAVLink_message]:
        """Read what is waiting on ``sock`` (one of :meth:`sockets`) and return the decoded messages."""
        raise NotImplementedError

    def send(self, msg: mavlink2.MAVLink_message) -> bytes:
        """Pack ``msg`` as MAVLink 2 with this link's next sequence number and send it; return the bytes.

        A message that cannot be packed (a field out of its wire type's range, NaN in an integer field,
        a wrong type) is dropped and counted in ``counters.tx_unencodable``; the first failure of each
        message type is logged. Nothing is sent and ``b""`` is returned, so one bad value never stops
        the loop.
        """
        if self._signing.key is not None:
            self._codec.signing.timestamp = self._signing.next_outgoing()
        try:
            data = self._encoder.encode(msg)  # msg.pack(self._codec)'s bytes, for less
        except Exception as exc:  # struct.error, TypeError, OverflowError...: whatever pack raises
            self.counters.tx_unencodable += 1
            name = msg.get_type()
            if name not in self._unencodable_logged:
                self._unencodable_logged.add(name)
                logger.error("link %d: cannot encode %s (%s: %s); dropped (later %s failures are counted, "
                             "not logged)", self.number, name, type(exc).__name__, exc, name)
            return b""
        self._codec.seq = (self._codec.seq + 1) % 256
        self.counters.tx_messages += 1
        for datagram in self.outbound_filter(data):
            self._emit(datagram)
        return data

    def flush(self) -> None:
        """Push anything queued for a slow client (TCP); nothing to do for UDP."""

    def set_src_system(self, sysid: int) -> None:
        """Use ``sysid`` as the source system of messages packed from now on."""
        self._codec.srcSystem = sysid

    @property
    def local_port(self) -> int:
        """The local port of the main socket (the bound port of ``udpin:...:0`` and ``tcpin:...:0``)."""
        return self.sockets()[0].getsockname()[1]

    @property
    def connected(self) -> bool:
        """True when the link has somewhere to send."""
        raise NotImplementedError

    def close(self) -> None:
        """Close every socket of the link."""
        for sock in self.sockets():
            sock.close()

    # -- shared parsing ------------------------------------------------------------------------------
    def _write(self, datagram: bytes) -> None:
        raise NotImplementedError

    def _accepted_from(self, source: Any, messages: list) -> None:
        """``source`` sent ``messages``, all accepted (good CRC, known id, signature checked)."""

    def _parse(self, codec: mavlink2.MAVLink, data: bytes, whole_datagram: bool, source: Any = None) -> list:
        """Decode ``data``; count it as malformed if any part is bad (or, for a datagram, left over)."""
        messages: list = []
        bad = False
        try:
            decoded = codec.parse_buffer(data) or []
        except Exception as exc:  # the generated codec raises several kinds on hostile input
            logger.debug("link %d: undecodable data (%s)", self.number, exc)
            decoded = []
            bad = True
            _reset_parser(codec)
        for msg in decoded:
            if isinstance(msg, mavlink2.MAVLink_bad_data):
                if msg.reason == "Invalid signature":
                    self.counters.rx_bad_signature += 1
                else:
                    bad = True
                continue
            if isinstance(msg, mavlink2.MAVLink_unknown):
                # an id outside the dialect: its CRC cannot be checked, so nothing in it is trusted
                self.counters.rx_unknown += 1
                continue
            messages.append(msg)
        if whole_datagram and codec.buf_len() > 0:
            bad = True  # a truncated packet: a datagram never continues in the next one
            _reset_parser(codec)
        if bad:
            self.counters.rx_malformed += 1
            logger.debug("link %d: dropped malformed data (%d bytes)", self.number, len(data))
        self.counters.rx_messages += len(messages)
        by_type = self.counters.by_type
        for msg in messages:
            name = msg.get_type()
            by_type[name] = by_type.get(name, 0) + 1
        if messages:
            self._accepted_from(source, messages)
        return messages


class UdpLink(Link):
    """``udpout`` (send to a fixed address) or ``udpin`` (send to whoever sent last)."""

    def __init__(self, address: LinkAddress, number: int, src_system: int = 1) -> None:
        super().__init__(address, number, src_system)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setblocking(False)
        try:
            if address.kind == "udpin":
                self._sock.bind((address.host, address.port))
                self._peer: tuple[str, int] | None = None
            else:
                self._sock.bind(("127.0.0.1", 0))
                self._peer = (address.host, address.port)
        except OSError as exc:
            self._sock.close()
            raise LinkError(f"cannot open {address.url}: {exc.strerror or exc}") from None

    def sockets(self) -> list[socket.socket]:
        return [self._sock]

    @property
    def connected(self) -> bool:
        return self._peer is not None

    @property
    def peer(self) -> tuple[str, int] | None:
        """The address datagrams go to (learned from the client for ``udpin``)."""
        return self._peer

    def read(self, sock: socket.socket) -> list[mavlink2.MAVLink_message]:
        messages: list = []
        for _ in range(MAX_DATAGRAMS_PER_READ):
            try:
                data, sender = sock.recvfrom(_MAX_DATAGRAM_BYTES)
            except (BlockingIOError, InterruptedError):
                return messages
            except OSError as exc:  # e.g. ECONNREFUSED reported for an earlier send
                logger.debug("link %d: receive error %s", self.number, exc)
                return messages
            self.counters.rx_datagrams += 1
            if self.counters.rx_datagrams == 1 and self.address.kind == "udpout":
                logger.info("link %d (%s): a ground station answers from %s:%d",
                            self.number, self.address.url, *sender)
            if self.address.kind == "udpin" and not is_loopback(sender[0]):
                continue
            messages.extend(self._receive(self._codec, data, True, sender))
        return messages  # more may be waiting: the loop's next select sees them at once

    def _accepted_from(self, source: Any, messages: list) -> None:
        if self.address.kind != "udpin" or source == self._peer or source is None:
            return
        if self._signing.key is not None and not any(msg.get_signed() for msg in messages):
            return  # an unsigned RADIO_STATUS is let in, but does not take the telemetry
        if self._peer is None:
            logger.info("link %d (%s): ground station at %s:%d", self.number, self.address.url, *source)
        self._peer = source

    def _write(self, datagram: bytes) -> None:
        if self._peer is None:
            self.counters.tx_no_peer += 1
            return
        try:
            self._sock.sendto(datagram, self._peer)
            self.counters.tx_bytes += len(datagram)
        except OSError as exc:  # a full buffer or nobody listening: telemetry is best effort
            self.counters.tx_errors += 1
            if exc.errno not in (errno.EAGAIN, errno.ECONNREFUSED, errno.ENOBUFS):
                logger.warning("link %d: send failed: %s", self.number, exc)


class TcpInLink(Link):
    """``tcpin``: listen for TCP ground stations and serve every accepted client (a byte stream each).

    At most ``max_clients`` at once. When full, a newcomer takes the place of the client that has sent
    no packet for longest, if that is :data:`TCP_SILENT_S` or more (a station that went away without
    closing); otherwise the newcomer is closed at once.
    """

    stream = True

    def __init__(self, address: LinkAddress, number: int, src_system: int = 1,
                 max_clients: int = DEFAULT_TCP_CLIENTS) -> None:
        super().__init__(address, number, src_system)
        if max_clients < 1:
            raise LinkError(f"a tcpin link serves at least 1 client, got {max_clients}")
        self.max_clients = max_clients
        self._heard_wall_s: dict[socket.socket, float] = {}  # the last accepted packet of each client
        self._refused = 0
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._listener.bind((address.host, address.port))
            self._listener.listen(4)
        except OSError as exc:
            self._listener.close()
            raise LinkError(f"cannot open {address.url}: {exc.strerror or exc}") from None
        self._listener.setblocking(False)
        self._clients: dict[socket.socket, mavlink2.MAVLink] = {}
        # bytes accepted for a client but not yet taken by its socket: only whole packets are queued,
        # so a slow client loses packets, never the framing of the stream
        self._backlog: dict[socket.socket, bytearray] = {}

    def sockets(self) -> list[socket.socket]:
        return [self._listener, *self._clients]

    @property
    def connected(self) -> bool:
        return bool(self._clients)

    def read(self, sock: socket.socket) -> list[mavlink2.MAVLink_message]:
        if sock is self._listener:
            try:
                client, peer = self._listener.accept()
            except OSError:
                return []
            if not is_loopback(peer[0]) or not self._room_for(peer):
                client.close()
                return []
            client.setblocking(False)
            client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            codec = _new_codec(self._codec.srcSystem)
            apply_signing(codec, self._signing, self.number)
            self._clients[client] = codec
            self._backlog[client] = bytearray()
            self._heard_wall_s[client] = self.wall_s()
            logger.info("link %d (%s): ground station at %s:%d", self.number, self.address.url, *peer)
            return []
        codec = self._clients.get(sock)
        if codec is None:
            return []
        try:
            data = sock.recv(_MAX_DATAGRAM_BYTES)
        except (BlockingIOError, InterruptedError):
            return []
        except OSError:
            data = b""
        if not data:
            self._drop_client(sock)
            return []
        self.counters.rx_datagrams += 1
        return self._receive(codec, data, False, sock)

    def _accepted_from(self, source: Any, messages: list) -> None:
        if source in self._heard_wall_s:
            self._heard_wall_s[source] = self.wall_s()

    def _room_for(self, peer: tuple[str, int]) -> bool:
        """True if a newcomer can be served: a place is free, or the client silent longest gave it up."""
        if len(self._clients) < self.max_clients:
            return True
        silent = min(self._clients, key=lambda c: self._heard_wall_s.get(c, -math.inf))
        silent_s = self.wall_s() - self._heard_wall_s.get(silent, -math.inf)
        if silent_s >= TCP_SILENT_S:
            logger.info("link %d: %d clients (--tcp-clients): the one silent for %.0f s makes room for %s:%d",
                        self.number, len(self._clients), silent_s, *peer)
            self._drop_client(silent)
            return True
        self._refused += 1
        if self._refused in (1, 10, 100, 1000):  # a client retrying in a loop does not fill the log
            logger.warning("link %d: %d clients, all heard within %.0f s (--tcp-clients): %s:%d refused "
                           "(%d so far)", self.number, len(self._clients), TCP_SILENT_S, *peer, self._refused)
        return False

    def _codecs(self) -> list[mavlink2.MAVLink]:
        return [self._codec, *self._clients.values()]

    def _codec_alive(self, codec: Any) -> bool:
        return any(c is codec for c in self._clients.values())  # a client gone: its late bytes too

    def _drop_client(self, sock: socket.socket) -> None:
        self._clients.pop(sock, None)
        self._backlog.pop(sock, None)
        self._heard_wall_s.pop(sock, None)
        sock.close()
        logger.info("link %d (%s): a ground station disconnected", self.number, self.address.url)

    def flush(self) -> None:
        for client in list(self._clients):
            if self._backlog[client]:
                self._push(client)

    def _write(self, datagram: bytes) -> None:
        if not self._clients:
            self.counters.tx_no_peer += 1
            return
        for client in list(self._clients):
            backlog = self._backlog[client]
            if len(backlog) + len(datagram) > _MAX_TCP_BACKLOG_BYTES:
                self.counters.tx_errors += 1  # a slow client loses telemetry rather than stalling the boat
                continue
            backlog += datagram
            self._push(client)

    def _push(self, client: socket.socket) -> None:
        backlog = self._backlog[client]
        try:
            sent = client.send(backlog)
        except (BlockingIOError, InterruptedError):
            sent = 0
        except OSError:
            self._drop_client(client)
            return
        del backlog[:sent]
        self.counters.tx_bytes += sent

    def close(self) -> None:
        for client in list(self._clients):
            client.close()
        self._clients.clear()
        self._listener.close()


def open_link(url: str | LinkAddress, number: int, src_system: int = 1,
              tcp_clients: int = DEFAULT_TCP_CLIENTS) -> Link:
    """Open the link a URL names (``udpout:``, ``udpin:``, ``tcpin:``) with its faults, or raise LinkError.

    ``tcp_clients``: how many clients a ``tcpin`` link serves at once (see :class:`TcpInLink`).
    """
    address = url if isinstance(url, LinkAddress) else parse_link_url(url)
    if address.kind == "tcpin":
        link: Link = TcpInLink(address, number, src_system, tcp_clients)
    else:
        link = UdpLink(address, number, src_system)
    link.set_faults(address.faults())  # the URL's own; ``mavsail run`` adds its defaults and seed
    return link
