"""The telemetry log: a standard MAVLink ``.tlog`` of every packet in both directions.

Format (what MAVProxy writes and ``mavlogdump.py``, MAVExplorer and ``mavutil.mavlink_connection`` read):
for each packet, an 8-byte big-endian unsigned count of microseconds since the UNIX epoch, then the raw
MAVLink packet. The timestamps are *simulated* time placed on the UNIX time line at the start of the run
(``epoch_unix_s + sim_s``), so a log recorded at ``--speedup 50`` plots with the boat's own time axis, and a
lockstep run with a fixed epoch gives a byte-identical log for the same inputs.

The log is written to ``FILE.part`` and renamed to ``FILE`` (``os.replace``) when closed, so ``FILE`` is
never a half-written log; the ``.part`` file is flushed about once a second so a crash still leaves data.
"""

from __future__ import annotations

import logging
import os
import struct
from pathlib import Path

logger = logging.getLogger(__name__)

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Append packets to a telemetry log; call :meth:`close` (or use ``with``) to publish it.

    Parameters
    ----------
    path
        The ``.tlog`` file to produce. Its directory must exist.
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
        self._part = self.path.with_name(self.path.name + ".part")
        self._file = open(self._part, "wb")  # noqa: SIM115 -- lives as long as the writer
        self.packets = 0
        self.bytes = 0
        self._last_flush_sim_s = 0.0

    def write(self, packet: bytes, sim_s: float) -> None:
        """Log one raw MAVLink packet seen at simulated time ``sim_s``."""
        stamp_us = int(round((self.epoch_unix_s + sim_s) * 1e6))
        self._file.write(_STAMP.pack(stamp_us))
        self._file.write(packet)
        self.packets += 1
        self.bytes += len(packet) + 8

    def flush(self) -> None:
        """Push what has been written so far to the ``.part`` file."""
        if not self._file.closed:
            self._file.flush()

    def close(self) -> None:
        """Flush, fsync and atomically rename the log into place. Safe to call twice."""
        if self._file.closed:
            return
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        os.replace(self._part, self.path)
        logger.info("tlog: %d packets written to %s", self.packets, self.path)

    def discard(self) -> None:
        """Close and delete the partial log without publishing it (a failed start). Safe to call twice."""
        if not self._file.closed:
            self._file.close()
        try:
            os.unlink(self._part)
        except FileNotFoundError:
            pass

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
