"""Link URLs (``udpout:HOST:PORT``, ``udpin:HOST:PORT``, ``tcpin:HOST:PORT``, an optional ``?faults``
query), loopback only."""

from __future__ import annotations

import ipaddress
from dataclasses import dataclass, field

from mavsail.shell.faults import FaultError, FaultQuery, LinkFaults

LINK_KINDS = ("udpout", "udpin", "tcpin")


class LinkError(ValueError):
    """A link URL that cannot be used: bad syntax, a port out of range, or a non-loopback address."""


@dataclass(frozen=True)
class LinkAddress:
    """A parsed link URL: ``kind`` is one of ``udpout``, ``udpin``, ``tcpin``; ``host`` is loopback.

    ``query``: the link faults after ``?`` (``loss=20&down.latency_ms=300``), parsed and checked here, once.
    """

    kind: str
    host: str
    port: int
    query: str = ""
    _faults: FaultQuery = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.kind not in LINK_KINDS:
            raise LinkError(f"link kind must be one of {', '.join(LINK_KINDS)}, got {self.kind!r}")
        if not 0 <= self.port <= 65535:
            raise LinkError(f"port must be within 0..65535, got {self.port}")
        if self.kind == "udpout" and self.port == 0:
            raise LinkError("udpout needs a destination port other than 0")
        if not is_loopback(self.host):
            raise LinkError(
                f"{self.host!r} is not an IPv4 loopback address: mavsail only talks to this machine "
                "(use 127.0.0.1)"
            )
        try:
            object.__setattr__(self, "_faults", FaultQuery.parse(self.query, stream=self.kind == "tcpin"))
        except FaultError as exc:
            raise LinkError(f"{self.url}?{self.query}: {exc}") from None

    def faults(self, base: LinkFaults | None = None) -> LinkFaults:
        """The link faults of the query over ``base`` (the ``--loss/--latency/--jitter`` defaults)."""
        return self._faults.over(base)

    @property
    def url(self) -> str:
        """The URL in pymavlink's spelling, e.g. ``udpout:127.0.0.1:14550``."""
        return f"{self.kind}:{self.host}:{self.port}"


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and IPv4 loopback addresses (127.0.0.0/8)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback and ipaddress.ip_address(host).version == 4
    except ValueError:
        return False


def parse_link_url(url: str) -> LinkAddress:
    """Parse ``udpout:HOST:PORT``, ``udpin:HOST:PORT`` or ``tcpin:HOST:PORT`` into a :class:`LinkAddress`.

    A query after ``?`` sets the link's faults (:func:`mavsail.shell.faults.parse_faults`).

    Raises
    ------
    LinkError
        On bad syntax, an unknown kind, a bad port, a non-loopback host or a bad fault (naming it).
    """
    where, _, query = url.strip().partition("?")
    parts = where.split(":")
    if len(parts) != 3:
        raise LinkError(f"link URL must look like udpout:127.0.0.1:14550, got {url!r}")
    kind, host, port_text = parts
    try:
        port = int(port_text)
    except ValueError:
        raise LinkError(f"port in {url!r} is not an integer") from None
    return LinkAddress(kind.lower(), "127.0.0.1" if host == "localhost" else host, port, query)
