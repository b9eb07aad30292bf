"""Names in Linux's abstract Unix socket namespace, a lock that cannot be left behind.

A socket bound to an abstract name holds it while it is open; the kernel frees it when the socket is closed
or the process ends in any way (``kill -9`` too), and no file exists that someone could delete. Two uses:
one boat per params file (:mod:`mavsail.shell.paramfile`), and noticing two boats sending with one system
id to one ground station (:mod:`mavsail.shell.sysid`).
"""

from __future__ import annotations

import socket
import sys

#: only Linux has the abstract namespace
AVAILABLE = sys.platform.startswith("linux")


def hold_name(name: str, kind: int = socket.SOCK_DGRAM) -> socket.socket:
    """A socket of ``kind`` bound to the abstract ``name``: closing it frees the name.

    Raises
    ------
    OSError
        ``errno.EADDRINUSE`` when another socket holds the name; the new socket is closed.
    """
    sock = socket.socket(socket.AF_UNIX, kind)
    try:
        sock.bind(b"\0" + name.encode())
    except OSError:
        sock.close()
        raise
    return sock
