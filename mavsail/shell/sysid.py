"""Two boats with one system id at one ground station: what the shell can see of it, and the warning.

A ground station shown two vehicles with the same system id shows one vehicle jumping between two places.
Two ways to notice it from here, both on this machine only:

- a ``udpin`` link hears another vehicle's HEARTBEAT (an autopilot, not a ground station) carrying our
  system id: :func:`is_other_vehicle_with` tells;
- two ``mavsail run`` sending to the same ``udpout`` address: a ``udpout`` link hears only what the ground
  station answers, never the other boat, so each boat claims an abstract Unix socket name (Linux) for each
  (destination, system id) it sends to, and the second to claim one learns the first is there
  (:class:`SysidClaims`). A vehicle of another program (ArduPilot's SITL) sending there is not seen.
"""

from __future__ import annotations

import socket
from collections.abc import Iterable

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from mavsail.shell import abstractname
from mavsail.shell.linkurl import LinkAddress

_MAX_SYSID = 255


def is_other_vehicle_with(msg: object, sysid: int) -> bool:
    """True when ``msg`` is a vehicle's HEARTBEAT (not a ground station's) from system ``sysid``."""
    get_type = getattr(msg, "get_type", None)
    if get_type is None or get_type() != "HEARTBEAT":
        return False
    if msg.get_srcSystem() != sysid:  # type: ignore[attr-defined]
        return False
    return (msg.type != mavlink2.MAV_TYPE_GCS  # type: ignore[attr-defined]
            and msg.autopilot != mavlink2.MAV_AUTOPILOT_INVALID)  # type: ignore[attr-defined]


def _claim(address: LinkAddress, sysid: int) -> socket.socket | None:
    """The bound name, or None if another process holds it."""
    try:
        return abstractname.hold_name(f"mavsail-udpout-{address.host}:{address.port}-sysid-{sysid}")
    except OSError:
        return None


def _is_free(address: LinkAddress, sysid: int) -> bool:
    sock = _claim(address, sysid)
    if sock is None:
        return False
    sock.close()
    return True


class SysidClaims:
    """The names one boat holds for its ``udpout`` destinations and its current system id (see the module)."""

    def __init__(self, addresses: Iterable[LinkAddress]) -> None:
        self._addresses = [a for a in addresses if a.kind == "udpout"] if abstractname.AVAILABLE else []
        self._held: list[socket.socket] = []

    def claim(self, sysid: int) -> list[str]:
        """Hold the names for ``sysid`` (releasing those of an earlier id); one warning per destination
        where another mavsail boat already sends with ``sysid``, naming a free ``--sysid``."""
        self.release()
        warnings = []
        for address in self._addresses:
            sock = _claim(address, sysid)
            if sock is not None:
                self._held.append(sock)
                continue
            free = next((n for n in range(1, _MAX_SYSID + 1) if n != sysid and _is_free(address, n)), None)
            hint = f"start this one with --sysid {free}" if free is not None else "give each its own --sysid"
            warnings.append(f"another mavsail boat already sends to {address.url} as system {sysid}: a "
                            f"ground station there sees one vehicle jumping between two places; {hint}")
        return warnings

    def release(self) -> None:
        """Free the names (on close, or before claiming another id)."""
        for sock in self._held:
            sock.close()
        self._held = []
