"""The telemetry log: a standard MAVLink ``.tlog`` of every packet in both directions.

Format (what MAVProxy writes and ``mavlogdump.py``, MAVExplorer and ``mavutil.mavlink_connection`` read):
for each packet, an 8-byte big-endian unsigned count of microseconds since the UNIX epoch, then the raw
MAVLink packet. The timestamps are *simulated* time placed on the UNIX time line at the start of the run
(``epoch_unix_s + sim_s``), so a log recorded at ``--speedup 50`` plots with the boat's own time axis, and a
lockstep run with a fixed epoch gives a byte-identical log for the same inputs.

A tlog is an append-only log, written under its real name from the start (as ArduPilot SITL and MAVProxy
write theirs) so that ``mavlogdump.py FILE`` reads it while the boat runs and a crash (even SIGKILL) leaves
everything up to the last flush. Records are gathered in memory and written whole on :meth:`TlogWriter.flush`
(the live loop calls it about once a second), so the file always ends on a record boundary.

An existing ``FILE`` is appended to, never truncated (MAVProxy's ``--append-log``): a second run adds its
packets after the first's. Its time line continues after the earlier log's last record: a run at ``--speedup``
leaves stamps ahead of the wall clock, and a log whose time went backwards confuses the tools that plot it.
:meth:`TlogWriter.discard` (a start that failed) cuts the file back to the length it had, or removes it if it
did not exist, so an older log is left exactly as it was.
"""

from __future__ import annotations

import logging
import os
import struct
import time
from pathlib import Path

logger = logging.getLogger(__name__)

_STAMP = struct.Struct(">Q")
#: buffered bytes that trigger a write before the next flush (bounds memory at a high speedup)
_FLUSH_BYTES = 256 * 1024


#: how much of the end of an earlier log :func:`last_stamp_us` reads to find its last records
_TAIL_BYTES = 64 * 1024
#: stamps before 2000 or more than a day ahead of now are not a tlog's (a misparse): ignored
_STAMP_MIN_US = 946_684_800 * 1_000_000
_STAMP_AHEAD_US = 86_400 * 1_000_000


def _walk(data: bytes, pos: int) -> tuple[list[int], bool]:
    """Stamps of the records from ``pos``, and whether the walk reached the end (exactly, or at a torn last
    record, which a writer killed mid-write leaves). A byte that does not start a packet ends it early."""
    stamps: list[int] = []
    end = len(data)
    while pos < end:
        if pos + 10 > end:
            return stamps, True  # a torn record's beginning
        magic, payload = data[pos + 8], data[pos + 9]
        if magic == 0xFE:
            size = 6 + payload + 2
        elif magic == 0xFD:
            if pos + 11 > end:
                return stamps, True
            size = 10 + payload + 2 + (13 if data[pos + 10] & 0x01 else 0)
        else:
            return stamps, False
        if pos + 8 + size > end:
            return stamps, True
        stamps.append(_STAMP.unpack_from(data, pos)[0])
        pos += 8 + size
    return stamps, True


def last_stamp_us(path: str | os.PathLike[str], length: int | None = None, now_unix_s: float | None = None,
                  ) -> int | None:
    """The latest timestamp of the records at the end of the first ``length`` bytes of a tlog, or None.

    A tlog has no index: records are an 8-byte stamp, then a MAVLink 1 (0xFE) or 2 (0xFD, signed when
    incompat_flags bit 0 is set) packet whose length its header gives. Only the last :data:`_TAIL_BYTES` are
    read: the records are found from the first place in them where a plausible stamp starts a chain of
    records that runs to the end (a small log is walked from its start). Stamps before 2000 or more than a
    day after ``now_unix_s`` (default: now) are ignored, and None is returned when nothing chains.
    """
    try:
        with open(path, "rb") as f:
            size = os.fstat(f.fileno()).st_size if length is None else length
            start = max(0, size - _TAIL_BYTES)
            f.seek(start)
            data = f.read(size - start)
    except OSError:
        return None
    limit_us = int((time.time() if now_unix_s is None else now_unix_s) * 1e6) + _STAMP_AHEAD_US
    offsets = range(1) if start == 0 else range(max(0, len(data) - 10))
    for pos in offsets:
        if start and data[pos + 8] not in (0xFD, 0xFE):
            continue
        if start and not _STAMP_MIN_US <= _STAMP.unpack_from(data, pos)[0] <= limit_us:
            continue
        stamps, to_end = _walk(data, pos)
        good = [t for t in stamps if _STAMP_MIN_US <= t <= limit_us]
        if good and (to_end or start == 0):
            return max(good)
    return None


class TlogWriter:
    """Append packets to a telemetry log; :meth:`flush` makes them readable, :meth:`close` ends the log.

    Parameters
    ----------
    path
        The ``.tlog`` file to write (appended to if it exists). Its directory must exist.
    epoch_unix_s
        UNIX time, in seconds, that simulated time 0 corresponds to.
    """

    def __init__(self, path: str | os.PathLike[str], epoch_unix_s: float) -> None:
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise FileNotFoundError(f"tlog directory {str(self.path.parent)!r} does not exist")
        if self.path.is_dir():
            raise IsADirectoryError(f"tlog path {str(self.path)!r} is a directory")
        if not epoch_unix_s >= 0:
            raise ValueError(f"epoch_unix_s must be >= 0, got {epoch_unix_s!r}")
        self.epoch_unix_s = float(epoch_unix_s)
        self.existed = self.path.exists()
        self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        #: the length of the log this run appends to (0 for a new file); discard() cuts back to it
        self.start_bytes = os.fstat(self._fd).st_size
        #: how far this run's time line was moved on to start after the earlier log's last record
        self.shifted_s = 0.0
        if self.start_bytes:
            last_us = last_stamp_us(self.path, self.start_bytes)
            if last_us is not None and last_us / 1e6 >= self.epoch_unix_s:
                shifted = last_us / 1e6 + 1e-3
                self.shifted_s = shifted - self.epoch_unix_s
                self.epoch_unix_s = shifted
        self._buffer = bytearray()
        self.packets = 0
        self.bytes = 0
        self.dropped_packets = 0
        self._buffered_packets = 0
        self._last_error = ""

    def write(self, packet: bytes, sim_s: float) -> None:
        """Log one raw MAVLink packet seen at simulated time ``sim_s``."""
        if self._fd is None:
            return
        stamp_us = int(round((self.epoch_unix_s + sim_s) * 1e6))
        self._buffer += _STAMP.pack(stamp_us)
        self._buffer += packet
        self.packets += 1
        self._buffered_packets += 1
        self.bytes += len(packet) + 8
        if len(self._buffer) >= _FLUSH_BYTES:
            self.flush()

    def flush(self) -> None:
        """Write the whole records gathered so far to the file (readable by others from then on).

        A write that fails (a full disk) is logged once per kind of failure and its records dropped
        (counted in ``dropped_packets``): the boat keeps going.
        """
        if self._fd is None or not self._buffer:
            return
        view = memoryview(self._buffer)
        written = 0
        try:
            while written < len(view):
                written += os.write(self._fd, view[written:])
        except OSError as exc:
            self.dropped_packets += self._buffered_packets
            if str(exc) != self._last_error:
                self._last_error = str(exc)
                logger.error("tlog %s: cannot write (%s); packets are dropped until it can", self.path, exc)
        finally:
            view.release()
            self._buffer.clear()
            self._buffered_packets = 0

    def close(self) -> None:
        """Flush, fsync and close the log. Safe to call twice."""
        if self._fd is None:
            return
        self.flush()
        fd, self._fd = self._fd, None
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        logger.info("tlog: %d packets written to %s", self.packets, self.path)

    def discard(self) -> None:
        """Undo this run's log (a failed start): cut the file back to its old length, or remove a new one.

        Safe to call twice; an older log is left byte for byte as it was.
        """
        self._buffer.clear()
        if self._fd is not None:
            fd, self._fd = self._fd, None
            try:
                if self.existed:
                    os.ftruncate(fd, self.start_bytes)
            finally:
                os.close(fd)
            if not self.existed:
                try:
                    os.unlink(self.path)
                except FileNotFoundError:
                    pass

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
