"""The MAVLink mission transfer protocol for one list, as ArduPilot's MissionItemProtocol (sans-I/O).

One :class:`ItemTransfer` per list type (mission, fence, rally) runs the upload and download of that list
(https://mavlink.io/en/services/mission.html; where ArduPilot differs, ArduPilot):

- upload: ``MISSION_COUNT`` -> ``MISSION_REQUEST_INT`` (seq) ... ``MISSION_ITEM_INT`` -> ``MISSION_ACK``;
  the legacy float ``MISSION_ITEM`` is accepted too. A request unanswered for :data:`REQUEST_RETRY_S` is sent
  again, as the other kind: ArduPilot itself asks with the float ``MISSION_REQUEST`` (MissionItemProtocol's
  queued_request_send), and scripts written against it wait for that one, while the MAVLink spec and
  PX4-style scripts use ``MISSION_REQUEST_INT``. The kind the ground station answered is kept for the rest of
  the upload when it is plain: only one kind was asked for that item, or the answer is a float
  ``MISSION_ITEM`` (a script of ArduPilot's examples); a ``MISSION_ITEM_INT`` when both were asked for could
  be the late answer to either, so the boat goes on asking INT first. A ``MISSION_ACK UNSUPPORTED``
  answering a float request (older MAVSDK's "use INT") switches to INT instead of ending the upload. An
  upload idle for :data:`UPLOAD_TIMEOUT_S` is cancelled (``MAV_MISSION_OPERATION_CANCELLED``). These
  windows wait on the ground station, whose own timeouts and retries run on the wall clock: they are
  seconds of its clock, ``link_time_scale`` (``mavsail run``'s ``--speedup``) simulated seconds each;
- a refused, cancelled or abandoned upload leaves the previous list whole: items are buffered and the
  list is replaced only when the last item has arrived and the whole list has been checked. A refusal is
  answered with the MISSION_ACK naming the fault and a STATUSTEXT naming the item, the field and its value;
- partial write (``MISSION_WRITE_PARTIAL_LIST``, MAVProxy's ``wp param`` / ``wp changealt``): the items in
  the range are requested and replace the stored ones, the rest of the list stays;
- download: ``MISSION_REQUEST_LIST`` -> ``MISSION_COUNT``; ``MISSION_REQUEST_INT`` / ``MISSION_REQUEST``
  -> ``MISSION_ITEM_INT`` / ``MISSION_ITEM``; the ground station's final ``MISSION_ACK`` needs no answer.

Errors are answered with the matching ``MISSION_ACK`` type: an item ahead of the one requested
``INVALID_SEQUENCE`` (a repeated earlier item just re-requests the expected one), more than
:data:`MISSION_ITEMS_MAX` items ``NO_SPACE``, an item :func:`check_item` refuses the result it gives.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.vehicle.faults import Faults
from mavsail.vehicle.mission.items import (
    ACK,
    MISSION_ITEMS_MAX,
    MISSION_TYPE_MISSION,
    TYPE_NAMES,
    MissionError,
    MissionItem,
    check_item,
    check_list_at,
    command_name,
    refusal_reason,
    result_name,
)
from mavsail.vehicle.mission.store import MissionStore
from mavsail.vehicle.outbox import Outgoing, StatusText

logger = logging.getLogger("mavsail.vehicle.mission")

REQUEST_RETRY_S = 1.0
"""An upload request unanswered this long (ground-station seconds) is sent again (ArduPilot: 1 s)."""

UPLOAD_TIMEOUT_S = 8.0
"""An upload with no item received for this long (ground-station seconds) is cancelled (ArduPilot: 8 s)."""

_REACK_WINDOW_S = UPLOAD_TIMEOUT_S
"""How long (ground-station seconds) after a completed upload a repeated last item is acknowledged again."""

Peer = tuple[int, int, int]
"""(link, sysid, compid) of a ground station."""


def sender(msg: mavlink.MAVLink_message) -> tuple[int, int]:
    """The (sysid, compid) a message came from."""
    return msg.get_srcSystem(), msg.get_srcComponent()


def ack_to(link: int, sysid: int, compid: int, mission_type: int, result: int) -> Outgoing:
    """A MISSION_ACK of ``result`` for ``mission_type`` to one ground station."""
    return link, mavlink.MAVLink_mission_ack_message(sysid, compid, result, mission_type)


def ack(msg: mavlink.MAVLink_message, link: int, mission_type: int, result: int) -> Outgoing:
    """A MISSION_ACK of ``result`` answering ``msg`` on the link it came on."""
    return ack_to(link, *sender(msg), mission_type, result)


@dataclass
class _Upload:
    """An upload in progress: who sends it, and the items received so far."""

    peer: Peer
    count: int
    last_receive_s: float
    last_request_s: float
    items: list[MissionItem] = field(default_factory=list)
    #: first seq asked for: 0 for a whole upload, ``start_index`` of a MISSION_WRITE_PARTIAL_LIST
    start: int = 0
    #: a partial write replaces items ``start .. count - 1`` of the stored list, the rest stays
    partial: bool = False
    #: ask with the float MISSION_REQUEST (ArduPilot's) rather than MISSION_REQUEST_INT
    float_requests: bool = False
    #: the kind of request this ground station answers is known: keep asking with it
    answered: bool = False
    #: the kinds (True = float) asked for the item now wanted
    asked: set[bool] = field(default_factory=set)

    @property
    def next_seq(self) -> int:
        return self.start + len(self.items)


@dataclass
class _Done:
    """The last completed upload, so a repeated last item (our ACK was lost) gets the ACK again."""

    peer: Peer
    count: int
    done_s: float


class ItemTransfer:
    """Upload and download of one stored list (``mission_type``), fed messages and the time.

    ``on_commit(mission_type, items)`` stores a checked list (the manager's, which also keeps the current
    item valid); ``statustext`` builds the refusal texts, the vehicle's, so long texts' chunk ids are unique.
    ``faults``: the upload faults of the catalogue (:mod:`mavsail.vehicle.faults`) act on the mission list.
    ``link_time_scale``: simulated seconds per second of the ground station's clock (the timers' unit).
    """

    def __init__(
        self,
        mission_type: int,
        store: MissionStore,
        on_commit: Callable[[int, list[MissionItem]], None],
        statustext: StatusText,
        faults: Faults | None = None,
        link_time_scale: float = 1.0,
    ) -> None:
        self.mission_type = mission_type
        self.name = TYPE_NAMES[mission_type]
        self._store = store
        self._on_commit = on_commit
        self._statustext = statustext
        self._upload: _Upload | None = None
        self.done: _Done | None = None
        self._faults = faults if faults is not None and mission_type == MISSION_TYPE_MISSION else Faults()
        f = self._faults
        self._nacks = f.get("mission.nack")
        self._ack_missing = f.first("mission.final_ack_missing")
        self._ack_early = f.first("mission.final_ack_early")
        self._ack_wrong = f.first("mission.final_ack_wrong")
        self._count_unanswered = f.first("mission.count_unanswered")
        #: any upload fault chosen: checked once per item, so a boat without one does as before
        self._upload_faults = bool(self._nacks or self._ack_early)
        self._retry_s = REQUEST_RETRY_S * link_time_scale
        self._timeout_s = UPLOAD_TIMEOUT_S * link_time_scale
        self._reack_s = _REACK_WINDOW_S * link_time_scale

    # ------------------------------------------------------------------ state
    @property
    def receiving(self) -> bool:
        """True while an upload (or partial write) of this list is being received."""
        return self._upload is not None

    @property
    def peer(self) -> Peer | None:
        """The ground station whose upload is being received."""
        return None if self._upload is None else self._upload.peer

    def cancel(self) -> None:
        """Drop the upload in progress (the previous list stays)."""
        self._upload = None

    def next_deadline(self) -> float:
        """The next time :meth:`poll` has something to do; ``math.inf`` when no upload is in progress."""
        up = self._upload
        if up is None:
            return math.inf
        return min(up.last_request_s + self._retry_s, up.last_receive_s + self._timeout_s)

    def poll(self, now_s: float) -> list[Outgoing]:
        """Run the upload timers: re-request after REQUEST_RETRY_S, cancel after UPLOAD_TIMEOUT_S."""
        up = self._upload
        if up is None:
            return []
        if now_s - up.last_receive_s >= self._timeout_s:
            self._upload = None
            logger.info(
                "%s upload from %d/%d timed out after %d of %d items; previous list kept",
                self.name, up.peer[1], up.peer[2], up.next_seq, up.count,
            )
            return [ack_to(*up.peer, self.mission_type, mavlink.MAV_MISSION_OPERATION_CANCELLED)]
        if now_s - up.last_request_s >= self._retry_s:
            if not up.answered:  # a script may wait for only one kind of request: offer the other
                up.float_requests = not up.float_requests
            return [self._request(up, now_s)]
        return []

    # ------------------------------------------------------------------ upload
    def start_upload(self, peer: Peer, count: int, now_s: float) -> Outgoing:
        """MISSION_COUNT: request item 0 of ``count`` (an empty list is stored and acknowledged at once)."""
        if count > MISSION_ITEMS_MAX[self.mission_type]:
            return ack_to(*peer, self.mission_type, mavlink.MAV_MISSION_NO_SPACE)
        if self._nacks:
            refusal = self._fault_nack(peer, -1)
            if refusal is not None:
                return refusal
        if count == 0:
            self._on_commit(self.mission_type, [])
            self.done = _Done(peer, 0, now_s)
            return ack_to(*peer, self.mission_type, ACK)
        self._upload = _Upload(peer, count, now_s, now_s)
        return self._request(self._upload, now_s)

    def start_partial(self, peer: Peer, start: int, end: int, now_s: float) -> Outgoing:
        """MISSION_WRITE_PARTIAL_LIST: request items ``start .. end`` to replace the stored ones.

        MAVProxy edits a mission this way (``wp param``, ``wp changealt``, ``wp update FILE N``, moving a
        point on the map). ``end`` -1 means "to the last item". A range outside the stored list is refused
        with MAV_MISSION_ERROR, as ArduPilot does.
        """
        count = self._store.count(self.mission_type)
        last = count - 1 if end == -1 else end
        if not 0 <= start <= last < count:
            logger.info("partial %s write %d..%d from %d/%d refused: the list has %d items",
                        self.name, start, end, peer[1], peer[2], count)
            return ack_to(*peer, self.mission_type, mavlink.MAV_MISSION_ERROR)
        self._upload = _Upload(peer, last + 1, now_s, now_s, start=start, partial=True)
        return self._request(self._upload, now_s)

    def receive_item(self, msg: mavlink.MAVLink_message, peer: Peer, now_s: float) -> list[Outgoing]:
        """MISSION_ITEM(_INT) of this list's type: store it and ask for the next, or finish the upload."""
        up = self._upload
        if up is None:
            return self._item_after_upload(msg, peer, now_s)
        if up.peer != peer:
            return [ack_to(*peer, self.mission_type, mavlink.MAV_MISSION_DENIED)]
        if msg.seq < up.next_seq:
            # a repeat: the ground station did not see our request for the next one; unless that request
            # has only just gone (two requests were in flight, and each would be answered twice from here on)
            up.last_receive_s = now_s
            if now_s - up.last_request_s < self._retry_s / 2:
                return []
            return [self._request(up, now_s)]
        if msg.seq > up.next_seq:
            return [ack_to(*peer, self.mission_type, mavlink.MAV_MISSION_INVALID_SEQUENCE)]
        try:
            item = MissionItem.from_message(msg)
        except MissionError as exc:
            return self._refuse(up, exc.result, msg.seq, msg.command, str(exc))
        if not (self.mission_type == MISSION_TYPE_MISSION and msg.seq == 0):  # seq 0 is home: replaced
            result = check_item(item, self.mission_type)
            if result != ACK:
                return self._refuse(up, result, msg.seq, item.command, refusal_reason(item, result))
        if self._upload_faults:
            faulted = self._upload_fault(up, msg.seq)
            if faulted is not None:
                return [faulted]
        self._learn_request_kind(up, msg)
        up.items.append(item)
        up.last_receive_s = now_s
        if up.next_seq < up.count:
            return [self._request(up, now_s)]
        return self._finish(up, now_s)

    # ------------------------------------------------------------------ the catalogue's upload faults
    def count_unanswered(self) -> bool:
        """True when the ``mission.count_unanswered`` fault swallows this MISSION_COUNT."""
        fault = self._count_unanswered
        return fault is not None and self._faults.take(fault)

    def _fault_nack(self, peer: Peer, seq: int) -> Outgoing | None:
        """The MISSION_ACK of a ``mission.nack`` fault at item ``seq`` (-1: the MISSION_COUNT), or None."""
        for fault in self._nacks:
            if fault["seq"] == seq and self._faults.take(fault):
                logger.info("fault %s: mission upload refused at %s", fault, seq)
                return ack_to(*peer, self.mission_type, fault["result"])
        return None

    def _upload_fault(self, up: _Upload, seq: int) -> Outgoing | None:
        """A refusal of item ``seq`` (``mission.nack``) or an ACCEPTED sent early in place of the request
        for the last item (``mission.final_ack_early``); either ends the upload, the old list kept."""
        faulted = self._fault_nack(up.peer, seq)
        early = self._ack_early
        if faulted is None and early is not None and seq + 2 == up.count and self._faults.take(early):
            logger.info("fault %s: mission upload acknowledged before its last item", early)
            faulted = ack_to(*up.peer, self.mission_type, ACK)
        if faulted is not None:
            self._upload = None
        return faulted

    def _final_ack(self, peer: Peer) -> list[Outgoing]:
        """The ACCEPTED at the end of an upload, unless ``mission.final_ack_missing`` or ``_wrong`` acts."""
        missing, wrong = self._ack_missing, self._ack_wrong
        if missing is not None and self._faults.take(missing):
            return []
        if wrong is not None and self._faults.take(wrong):
            return [ack_to(*peer, self.mission_type, wrong["result"])]
        return [ack_to(*peer, self.mission_type, ACK)]

    def _item_after_upload(self, msg: mavlink.MAVLink_message, peer: Peer, now_s: float) -> list[Outgoing]:
        done = self.done
        if (
            done is not None
            and done.peer == peer
            and msg.seq == done.count - 1
            and now_s - done.done_s <= self._reack_s
        ):
            return self._final_ack(peer)
        logger.debug("mission item %d from %d/%d with no upload in progress", msg.seq, peer[1], peer[2])
        return []

    @staticmethod
    def _learn_request_kind(up: _Upload, msg: mavlink.MAVLink_message) -> None:
        if not up.answered:
            if len(up.asked) == 1:  # one kind asked for this item: the station answers that kind
                up.answered, up.float_requests = True, next(iter(up.asked))
            elif msg.get_type() == "MISSION_ITEM":  # both asked; a float item: an ArduPilot-style script
                up.answered, up.float_requests = True, True
            else:  # both asked, an INT item: the late answer to either; ask INT first again
                up.float_requests = False
        up.asked = set()

    def _finish(self, up: _Upload, now_s: float) -> list[Outgoing]:
        new_items = up.items
        if up.partial:
            new_items = list(self._store.items(self.mission_type))
            new_items[up.start : up.count] = up.items
        result, seq = check_list_at(new_items, self.mission_type)
        if result != ACK:
            if seq is None:
                return self._refuse(up, result, None)
            item = new_items[seq]
            return self._refuse(up, result, seq, item.command, refusal_reason(item, result))
        self._upload = None
        self._on_commit(self.mission_type, new_items)
        self.done = _Done(up.peer, up.count, now_s)
        _, sysid, compid = up.peer
        if up.partial:
            logger.info("%s items %d..%d replaced by %d/%d", self.name, up.start, up.count - 1, sysid, compid)
        else:
            logger.info("%s of %d items received from %d/%d", self.name, up.count, sysid, compid)
        return self._final_ack(up.peer)

    def _refuse(
        self, up: _Upload, result: int, seq: int | None, command: int = 0, reason: str = ""
    ) -> list[Outgoing]:
        """End the upload with ``result``: the MISSION_ACK, and a STATUSTEXT naming the item (``seq``, its
        ``command``) and the ``reason``, since the ack's code alone names neither (None: the whole list)."""
        self._upload = None
        code = result_name(result).removeprefix("MAV_MISSION_")
        where = "the list" if seq is None else f"item {seq} ({command_name(command)}): {reason}"
        text = f"{self.name.capitalize()} upload refused at {where} [{code}]; previous {self.name} kept"
        logger.debug("%s upload from %d/%d refused", self.name, up.peer[1], up.peer[2])
        link = up.peer[0]
        # the reason first: a ground station reports the failed upload when the ack arrives
        return [
            *((link, m) for m in self._statustext.messages(mavlink.MAV_SEVERITY_WARNING, text)),
            ack_to(*up.peer, self.mission_type, result),
        ]

    def _request(self, up: _Upload, now_s: float) -> Outgoing:
        up.last_request_s = now_s
        up.asked.add(up.float_requests)
        kind = mavlink.MAVLink_mission_request_message if up.float_requests else (
            mavlink.MAVLink_mission_request_int_message)
        link, sysid, compid = up.peer
        return link, kind(sysid, compid, up.next_seq, self.mission_type)

    def handle_ack(self, msg: mavlink.MAVLink_message, peer: Peer, now_s: float) -> list[Outgoing]:
        """MISSION_ACK: the end of a download needs no answer; one from the uploader cancels its upload."""
        up = self._upload
        if up is None or up.peer != peer:
            return []
        if msg.type == mavlink.MAV_MISSION_UNSUPPORTED and up.float_requests:
            # "ask me with MISSION_REQUEST_INT" (older MAVSDK's answer to a float request): do so
            up.float_requests, up.answered = False, True
            up.asked = set()
            return [self._request(up, now_s)]
        self._upload = None
        logger.info("%s upload cancelled by %d/%d; previous list kept", self.name, peer[1], peer[2])
        return []

    # ------------------------------------------------------------------ download
    def send_count(self, msg: mavlink.MAVLink_message, link: int) -> Outgoing:
        """MISSION_REQUEST_LIST: the list's length (refused while this list is being uploaded)."""
        if self._upload is not None:
            # as ArduPilot's MissionItemProtocol: no download of a list while it is being received
            return ack(msg, link, self.mission_type, mavlink.MAV_MISSION_DENIED)
        sysid, compid = sender(msg)
        count = self._store.count(self.mission_type)
        return link, mavlink.MAVLink_mission_count_message(sysid, compid, count, self.mission_type)

    def send_item(
        self, msg: mavlink.MAVLink_message, link: int, current_seq: int, seq: int | None = None
    ) -> Outgoing:
        """MISSION_REQUEST(_INT): the item asked for (or item ``seq``, a fault's), in the kind asked for."""
        items = self._store.items(self.mission_type)
        seq = msg.seq if seq is None else seq
        if not 0 <= msg.seq < len(items) or not 0 <= seq < len(items):
            return ack(msg, link, self.mission_type, mavlink.MAV_MISSION_INVALID_SEQUENCE)
        sysid, compid = sender(msg)
        item = items[seq]
        current = int(self.mission_type == MISSION_TYPE_MISSION and seq == current_seq)
        if msg.get_type() == "MISSION_REQUEST":
            return link, item.to_message_float(seq, sysid, compid, current)
        return link, item.to_message_int(seq, sysid, compid, current)
