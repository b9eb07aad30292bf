"""MAVLink 2 signing for one boat: the key, the boat's timestamp, and one replay table for all its links.

A signed packet carries a link id, a 48-bit timestamp (10 microsecond units since 2015-01-01) and the first
6 bytes of SHA-256(key + packet). :meth:`SigningState.verify` accepts a packet only when

1. its signature is right (checked first: nothing about a packet with a wrong signature is remembered, so
   a forged packet with a far-future timestamp cannot lock a real station out);
2. its timestamp is newer than the last one accepted from its *stream* (link id, system id, component id),
   whichever socket it came in on: a packet captured on one link and replayed on another is refused;
3. for a stream not seen before: its timestamp is no more than one minute behind the boat's own (the
   signing specification's window).

The boat's timestamp follows the wall clock, never goes back, and moves up to the newest timestamp
accepted; every packet the boat signs carries it.

Across restarts, as ArduPilot keeps its signing timestamp in storage: with a store (``--params FILE``
gives ``FILE.signing``) the boat's timestamp and, for each stream, a *bound* are kept there and read back
at the next start, which refuses anything of a stream at or below its bound. A bound is written ahead of
what was accepted: when a stream's timestamp passes its stored bound, the bound becomes that timestamp
plus :data:`STORE_AHEAD_TICKS` (one second) and is written *before* the packet is accepted (a temporary
file, fsynced, renamed over the store by :mod:`mavsail.shell.atomicfile`, so a ``kill -9`` or a power cut at
any moment leaves the old table or the new one, and a write that fails leaves no temporary file). Every
accepted packet is thus at or below a stored bound, and the store is written at most about once a second
per stream (a station's timestamps move with its clock), not once a packet. A clean stop (SIGTERM,
Ctrl-C) writes the exact newest timestamps instead (:meth:`SigningState.save`).

The price of writing ahead is paid only after a ``kill -9`` (or a crash): a stream is refused until its
timestamps pass the bound, at most one second of timestamps past the last packet the boat accepted from
it. A station that hears the restarted boat first (the boat sends to it: ``udpout``) moves its timestamp
up to the boat's, which starts above every bound, as the specification says a receiver should, and is
answered at once. One that speaks first (a ``udpin`` link) is answered once its timestamp, which the
specification has follow its clock (10 us units of real time), is past the bound: at most a second after
the last packet it got through. A station whose timestamp only counts packets (a bare pymavlink codec)
stays refused there until it sets its timestamp from its clock again (MAVProxy does every 10 s).

If the store cannot be written, a signed packet that needs a new bound is refused (and the error logged
once) rather than accepted unrecorded; one under its stream's stored bound is still accepted, as the file
on disk already refuses it after a restart. A write, fsync included, takes about half a millisecond on a
local disk, at most about once a second per stream.

Without a store the table lives as long as the process: an in-process reboot (PREFLIGHT_REBOOT_SHUTDOWN)
keeps it, but after the process restarts only the one-minute window stands between a captured packet and
the boat, so a packet captured in the minute before a restart is accepted once after it. Give
``--params`` to close that.
"""

from __future__ import annotations

import hashlib
import hmac
import logging
import os
import struct
import time
from collections.abc import Callable
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from mavsail.shell.atomicfile import atomic_write_text

logger = logging.getLogger(__name__)

#: MAVLink signing timestamps count 10 microsecond units from 2015-01-01T00:00:00Z
SIGNING_EPOCH_UNIX_S = 1_420_070_400
TICKS_PER_S = 100_000
#: the specification's window: a new stream may be at most this far behind the boat's timestamp
NEW_STREAM_WINDOW_TICKS = 60 * TICKS_PER_S
#: how far ahead of a stream's accepted timestamp its bound is stored: at most one write a second per stream,
#: and after a kill the stream is refused until its timestamps pass the bound (see the module)
STORE_AHEAD_TICKS = TICKS_PER_S
SIGNING_KEY_BYTES = 32
_SIGNATURE_BYTES = 6
_MAX_TIMESTAMP = 2**48 - 1

StreamKey = tuple[int, int, int]


def unix_to_ticks(unix_s: float) -> int:
    """A UNIX time as a signing timestamp (10 us units since 2015-01-01; 0 before)."""
    return max(0, int((unix_s - SIGNING_EPOCH_UNIX_S) * TICKS_PER_S))


def signing_store_path(params_path: str | os.PathLike[str]) -> Path:
    """Where the signing timestamp and replay table of a ``--params`` file are kept: ``FILE.signing``."""
    p = Path(params_path)
    return p.with_name(p.name + ".signing")


def _read_store(path: Path) -> tuple[int, dict[StreamKey, int]]:
    """The timestamp and table in ``path``; (0, {}) if there is none. A bad line is skipped and logged."""
    try:
        lines = path.read_text(encoding="ascii").splitlines()
    except FileNotFoundError:
        return 0, {}
    except (OSError, UnicodeDecodeError) as exc:
        logger.warning("signing: cannot read %s (%s); replays from before this start are held only to the "
                       "one-minute window", path, exc)
        return 0, {}
    timestamp, streams = 0, {}
    for number, line in enumerate(lines, 1):
        fields = line.split()
        try:
            values = [int(f) for f in fields[1:]]
            if fields[0] == "timestamp" and len(values) == 1:
                timestamp = min(max(values[0], 0), _MAX_TIMESTAMP)
            elif fields[0] == "stream" and len(values) == 4:
                streams[(values[0], values[1], values[2])] = values[3]
            else:
                raise ValueError(line)
        except (IndexError, ValueError):
            logger.warning("signing: %s line %d is not 'timestamp N' or 'stream LINK SYS COMP N'; skipped",
                           path, number)
    return timestamp, streams


class SigningState:
    """The signing key, timestamp and replay table one boat shares between all its links.

    ``store``: the file that keeps the timestamp and the streams' bounds across restarts, or None (see
    the module). ``wall_unix_s``: the clock the timestamp follows. ``store_writes`` counts the store's
    successful writes.
    """

    def __init__(self, store: Path | None = None, wall_unix_s: Callable[[], float] = time.time) -> None:
        self._wall_unix_s = wall_unix_s
        self._store = store
        self.key: bytes | None = None
        stored, self._streams = _read_store(store) if store is not None else (0, {})
        self._bounds = dict(self._streams)  # what the store holds for each stream
        self._timestamp = max(stored, *self._streams.values(), unix_to_ticks(wall_unix_s()))
        self._store_error = ""
        self.store_writes = 0
        self.accepted = 0
        self.refused_signature = 0
        self.refused_replay = 0
        self.refused_old_stream = 0

    def set_key(self, key: bytes | None, initial_timestamp: int = 0) -> None:
        """Use ``key`` (None: no signing); ``initial_timestamp`` (SETUP_SIGNING's) may move the clock up."""
        self.key = key
        self._timestamp = max(self._timestamp, min(int(initial_timestamp), _MAX_TIMESTAMP))

    @property
    def timestamp(self) -> int:
        """The boat's signing timestamp now (wall clock, never back, up to the newest accepted)."""
        self._timestamp = max(self._timestamp, unix_to_ticks(self._wall_unix_s()))
        return self._timestamp

    def next_outgoing(self) -> int:
        """The timestamp for the next packet the boat signs (one tick later than the last)."""
        self._timestamp = max(self.timestamp, self._timestamp + 1)
        return self._timestamp

    def last_timestamp(self, stream: StreamKey) -> int | None:
        """The newest timestamp accepted from ``stream`` (link id, system id, component id), if any; after
        a restart, until the stream is heard again, the bound the store held for it."""
        return self._streams.get(stream)

    def stored_bound(self, stream: StreamKey) -> int | None:
        """The bound the store holds for ``stream``: after a restart, nothing at or below it is accepted."""
        return self._bounds.get(stream)

    def verify(self, msgbuf: bytes | bytearray, src_system: int, src_component: int) -> bool:
        """Whether the signed packet ``msgbuf`` (header to signature) is to be accepted; see the module."""
        key = self.key
        if key is None or len(msgbuf) < 13 + _SIGNATURE_BYTES:
            return False
        digest = hashlib.sha256(key + bytes(msgbuf[:-_SIGNATURE_BYTES])).digest()[:_SIGNATURE_BYTES]
        if not hmac.compare_digest(digest, bytes(msgbuf[-_SIGNATURE_BYTES:])):
            self.refused_signature += 1
            return False
        low, high = struct.unpack("<IH", bytes(msgbuf[-12:-6]))
        stamp = low + (high << 32)
        stream = (msgbuf[-13], src_system, src_component)
        last = self._streams.get(stream)
        if last is not None and stamp <= last:
            self.refused_replay += 1
            return False
        if last is None and stamp + NEW_STREAM_WINDOW_TICKS < self.timestamp:
            self.refused_old_stream += 1
            return False
        if self._store is not None and stamp > self._bounds.get(stream, -1):
            bounds = {**self._bounds, stream: min(stamp + STORE_AHEAD_TICKS, _MAX_TIMESTAMP)}
            if not self._write_store(max(self._timestamp, stamp), bounds):
                return False
        self._streams[stream] = stamp
        self._timestamp = max(self._timestamp, stamp)
        self.accepted += 1
        return True

    def save(self) -> bool:
        """Store the newest timestamps accepted themselves, not the bounds ahead of them (a clean stop:
        nothing is accepted after it), so a station that only counts is answered at once after a restart.
        False if the store cannot be written (the bounds it holds still refuse every replay)."""
        if self._store is None or self._bounds == self._streams:
            return True
        return self._write_store(self.timestamp, dict(self._streams))

    def _write_store(self, timestamp: int, bounds: dict[StreamKey, int]) -> bool:
        """Replace the store with ``timestamp`` and ``bounds``, then hold them; False if it cannot."""
        assert self._store is not None
        lines = [f"timestamp {timestamp}"]
        lines.extend(f"stream {link} {sysid} {compid} {stamp}"
                     for (link, sysid, compid), stamp in sorted(bounds.items()))
        try:
            atomic_write_text(self._store, "\n".join(lines) + "\n", encoding="ascii")
        except OSError as exc:
            if str(exc) != self._store_error:
                self._store_error = str(exc)
                logger.error("signing: cannot record the replay table in %s (%s); signed packets are "
                             "refused until it can be written", self._store, exc)
            return False
        self._store_error = ""
        self._bounds = bounds
        self.store_writes += 1
        return True


def signing_key_from_passphrase(passphrase: str) -> bytes:
    """The 32-byte signing key of a passphrase: its SHA-256, as MAVProxy's ``signing key`` makes it."""
    if not passphrase:
        raise ValueError("the signing passphrase must not be empty")
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def _allow_unsigned(codec: mavlink2.MAVLink, msg_id: int) -> bool:
    return msg_id == mavlink2.MAVLINK_MSG_ID_RADIO_STATUS


class VerifyingCodec(mavlink2.MAVLink):
    """pymavlink's codec with signatures checked by a :class:`SigningState` (see the module)."""

    signing_state: SigningState | None = None

    def check_signature(self, msgbuf: bytearray, srcSystem: int, srcComponent: int) -> bool:  # noqa: N803
        state = self.signing_state
        return state is not None and state.verify(msgbuf, srcSystem, srcComponent)


def apply_signing(codec: VerifyingCodec, state: SigningState, link_number: int) -> None:
    """Sign what ``codec`` packs with ``state``'s key and check what it parses with ``state``."""
    signing = codec.signing
    key = state.key
    codec.signing_state = state
    signing.secret_key = key
    signing.sign_outgoing = key is not None
    signing.allow_unsigned_callback = _allow_unsigned if key is not None else None
    signing.link_id = link_number % 256
