"""What every part of the vehicle sends through: one message type, one STATUSTEXT service, one COMMAND_ACK.

A part answers a message by returning ``Outgoing`` pairs ``(link, message)``: ``link`` is the number of the
link the message goes out on, or :data:`ALL_LINKS` (None) for every link. A reply goes to the link its
request came on, which every handler is given; there is no "sender's link" placeholder to resolve later.

Messages a part raises on its own (a mode change's STATUSTEXT, a failsafe) go into the vehicle's
:class:`Outbox`, which the vehicle drains into whatever it returns next, so they reach the ground stations on
the next ``receive`` or ``poll`` in the order they were raised.
"""

from __future__ import annotations

import logging

from pymavlink.dialects.v20 import ardupilotmega as mavlink

log = logging.getLogger("mavsail.vehicle")

#: the ``link`` of an Outgoing that goes to every link
ALL_LINKS = None

Outgoing = tuple[int | None, mavlink.MAVLink_message]

#: the STATUSTEXT text field's size; a longer text goes in chunks (MAVLink 2's id / chunk_seq)
STATUSTEXT_CHARS = 50
#: at most this many chunks: ground stations join them, and a text that long is a bug, not a message
STATUSTEXT_MAX_CHUNKS = 4

_LOG_LEVEL_OF_SEVERITY = {
    mavlink.MAV_SEVERITY_EMERGENCY: logging.CRITICAL,
    mavlink.MAV_SEVERITY_ALERT: logging.CRITICAL,
    mavlink.MAV_SEVERITY_CRITICAL: logging.CRITICAL,
    mavlink.MAV_SEVERITY_ERROR: logging.ERROR,
    mavlink.MAV_SEVERITY_WARNING: logging.WARNING,
    mavlink.MAV_SEVERITY_NOTICE: logging.INFO,
    mavlink.MAV_SEVERITY_INFO: logging.INFO,
    mavlink.MAV_SEVERITY_DEBUG: logging.DEBUG,
}


def command_ack(
    command: int, result: int, request: mavlink.MAVLink_message
) -> mavlink.MAVLink_command_ack_message:
    """The COMMAND_ACK for ``request`` (a COMMAND_LONG, COMMAND_INT or SET_MODE), addressed to its sender."""
    return mavlink.MAVLink_command_ack_message(
        command, result, 0, 0, request.get_srcSystem(), request.get_srcComponent()
    )


class StatusText:
    """Builds STATUSTEXT messages, chunking long texts, and logs each at the level its severity names.

    One per vehicle: the chunk ``id`` (1..65535) must not repeat between two long texts in flight, whichever
    part raised them.
    """

    def __init__(self) -> None:
        self._last_id = 0

    def messages(self, severity: int, text: str) -> list[mavlink.MAVLink_statustext_message]:
        """STATUSTEXT for ``text``: one message up to 50 characters, else MAVLink 2 chunks.

        Chunks share a non-zero ``id`` and count ``chunk_seq`` 0, 1, ...; the last is shorter than 50
        characters (an empty one if needed), as the STATUSTEXT definition says, so MAVProxy and
        QGroundControl join them. A long refusal cut at 50 characters would lose its reason.
        """
        log.log(_LOG_LEVEL_OF_SEVERITY.get(severity, logging.INFO), "STATUSTEXT %s", text)
        raw = text.encode("ascii", errors="replace")
        if len(raw) <= STATUSTEXT_CHARS:
            return [mavlink.MAVLink_statustext_message(severity, raw)]
        raw = raw[: STATUSTEXT_CHARS * STATUSTEXT_MAX_CHUNKS - 1]
        self._last_id = self._last_id % 65535 + 1
        chunks = [raw[i : i + STATUSTEXT_CHARS] for i in range(0, len(raw), STATUSTEXT_CHARS)]
        if len(chunks[-1]) == STATUSTEXT_CHARS:
            chunks.append(b"")
        return [
            mavlink.MAVLink_statustext_message(severity, chunk, self._last_id, seq)
            for seq, chunk in enumerate(chunks)
        ]


class Outbox:
    """Messages raised between two calls of the vehicle, drained into the next thing it returns."""

    def __init__(self, statustext: StatusText | None = None) -> None:
        self.statustext_builder = statustext if statustext is not None else StatusText()
        #: what is queued, oldest first: read it (the vehicle looks before every drain), add to it with
        #: :meth:`send` and :meth:`statustext`, take it with :meth:`drain_into`
        self.pending: list[Outgoing] = []

    def send(self, msg: mavlink.MAVLink_message, link: int | None = ALL_LINKS) -> None:
        """Queue ``msg`` for ``link`` (default: every link)."""
        self.pending.append((link, msg))

    def statustext(self, severity: int, text: str, link: int | None = ALL_LINKS) -> None:
        """Queue ``text`` as STATUSTEXT (chunked when long) for ``link`` (default: every link)."""
        self.pending.extend((link, m) for m in self.statustext_builder.messages(severity, text))

    def __bool__(self) -> bool:
        return bool(self.pending)

    def drain_into(self, out: list[Outgoing]) -> None:
        """Move every queued message to the end of ``out``."""
        if self.pending:
            out.extend(self.pending)
            self.pending.clear()
