"""The vehicle's mission part: the stored lists and one transfer protocol per list, behind one contract.

:class:`MissionManager` is fed decoded ``MISSION_*`` messages and the current time and hands back the
messages to send, as ``(link, message)`` pairs (``handle(msg, now_s, link)``, ``poll(now_s)``,
``next_deadline()``); it never touches a socket or reads a clock. It keeps three independent lists,
``mission_type`` 0 (mission), 1 (fence), 2 (rally), and routes each message to the
:class:`~mavsail.vehicle.mission.transfer.ItemTransfer` of its list. One upload runs at a time, whatever its
list: a second ground station starting one while another runs is answered ``DENIED``, and the same ground
station starting again drops what it sent so far (ArduPilot does the same).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.vehicle.faults import Faults
from mavsail.vehicle.mission.items import (
    ACK,
    MISSION_ITEMS_MAX,
    MISSION_TYPE_MISSION,
    MISSION_TYPES,
    MissionError,
    MissionItem,
    check_item,
)
from mavsail.vehicle.mission.store import MissionStore
from mavsail.vehicle.mission.transfer import ItemTransfer, Peer, ack, sender
from mavsail.vehicle.outbox import ALL_LINKS, Outgoing, StatusText

logger = logging.getLogger("mavsail.vehicle.mission")

_Handler = Callable[["MissionManager", Any, float, int], list[Outgoing]]


class MissionManager:
    """Stored mission/fence/rally lists plus the MAVLink mission transfer protocol, fed messages and time.

    Parameters
    ----------
    sysid, compid
        This vehicle's MAVLink identity; messages addressed elsewhere are ignored (0 = broadcast is ours).
        ``sysid`` may be changed later (SYSID_THISMAV).
    statustext
        The vehicle's STATUSTEXT service, so that the chunk ids of long texts are shared with the rest of
        the vehicle (a manager of its own builds one).
    link_time_scale
        Simulated seconds per second of the ground station's clock: the upload timers wait on the station,
        whose retries run on the wall clock (``mavsail run`` gives its ``--speedup``; 1 in lockstep).

    Notes
    -----
    Call :meth:`handle` for every message of :data:`MISSION_MESSAGE_TYPES`, :meth:`poll` whenever
    :meth:`next_deadline` has passed, and read :meth:`items` when :meth:`version` of a type changed
    (``serial`` grows with any change of any list or of home).
    ``on_set_current`` (``seq -> bool``) is called for MISSION_SET_CURRENT and :meth:`set_current`; when it is
    set it decides whether the change is accepted (the navigator owns execution). ``on_guided_target``
    (``(lat_deg, lon_deg) -> bool``) receives ArduPilot's "guided waypoint" (a MISSION_ITEM_INT with
    ``current == 2``, MAVProxy's ``guided`` command); without it such items are refused.
    ``mission_state_source`` gives MISSION_CURRENT's mission_state (the navigator's) and
    ``mission_mode_source`` its mission_mode: 1 while the vehicle's mode runs the mission (ArduPilot's
    current_mode_requires_mission).
    """

    def __init__(
        self,
        sysid: int = 1,
        compid: int = 1,
        statustext: StatusText | None = None,
        faults: Faults | None = None,
        link_time_scale: float = 1.0,
    ) -> None:
        self.sysid = sysid
        self.compid = compid
        self.statustext = StatusText() if statustext is None else statustext
        self.store = MissionStore()
        self.faults = Faults() if faults is None else faults
        self._transfers = {
            t: ItemTransfer(t, self.store, self._commit, self.statustext, self.faults, link_time_scale)
            for t in MISSION_TYPES
        }
        self._uploading: tuple[ItemTransfer, ...] = ()
        self._list_unanswered = self.faults.first("mission.list_unanswered")
        self._download_faults = [
            *self.faults.get("mission.item_unanswered"), *self.faults.get("mission.wrong_seq")
        ]
        self.current_seq = 0
        self.mission_state_source: Callable[[], int] = lambda: 0
        self.mission_mode_source: Callable[[], int] = lambda: 0
        self.on_set_current: Callable[[int], bool] | None = None
        self.on_guided_target: Callable[[float, float], bool] | None = None

    # ------------------------------------------------------------------ stored lists
    @property
    def serial(self) -> int:
        """Grows with every change of any list or of home."""
        return self.store.serial

    def items(self, mission_type: int = MISSION_TYPE_MISSION) -> tuple[MissionItem, ...]:
        """The stored list of ``mission_type``; for the mission, item 0 is home when home is set."""
        return self.store.items(mission_type)

    def count(self, mission_type: int = MISSION_TYPE_MISSION) -> int:
        """Number of items a download of ``mission_type`` reports (home included for the mission)."""
        return self.store.count(mission_type)

    def version(self, mission_type: int = MISSION_TYPE_MISSION) -> int:
        """A counter that grows whenever the stored list of ``mission_type`` changes (upload, clear, load)."""
        return self.store.version(mission_type)

    @property
    def home(self) -> tuple[float, float, float] | None:
        """Home as (lat_deg, lon_deg, alt_m), or None before :meth:`set_home`."""
        return self.store.home

    def set_home(self, lat_deg: float, lon_deg: float, alt_m: float = 0.0) -> None:
        """Set home, reported as seq 0 of the mission (ArduPilot). Raises MissionError for bad coordinates."""
        self.store.set_home(lat_deg, lon_deg, alt_m)

    def replace(self, mission_type: int, items: Sequence[MissionItem]) -> None:
        """Replace a stored list directly (loading a file, tests); checked like an upload (MissionError)."""
        self.store.replace(mission_type, items)
        self._keep_current_valid(mission_type)

    def clear(self, mission_type: int) -> None:
        """Clear one stored list (home stays)."""
        self.store.clear(mission_type)
        self._keep_current_valid(mission_type)

    def set_current(self, seq: int) -> bool:
        """Make mission item ``seq`` current (MISSION_SET_CURRENT, DO_SET_MISSION_CURRENT); False if invalid.

        Valid seqs are 1 .. count-1 (0 is home; ArduPilot also starts from 1 when asked for 0), so 0 is
        taken as 1. With ``on_set_current`` set, its answer decides.
        """
        count = self.count(MISSION_TYPE_MISSION)
        if isinstance(seq, bool) or not isinstance(seq, int):
            return False
        if seq == 0 and count > 1:
            seq = 1
        if not 1 <= seq < count:
            return False
        if self.on_set_current is not None and not self.on_set_current(seq):
            return False
        self.current_seq = seq
        return True

    def _commit(self, mission_type: int, items: list[MissionItem]) -> None:
        self.store.commit(mission_type, items)
        self._keep_current_valid(mission_type)

    def _keep_current_valid(self, mission_type: int) -> None:
        if mission_type == MISSION_TYPE_MISSION and self.current_seq >= max(1, self.count(mission_type)):
            self.current_seq = 0

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict[str, Any]:
        """JSON-able state: the three lists and home (not transfers in progress)."""
        return self.store.to_dict()

    @classmethod
    def from_dict(
        cls,
        data: Mapping[str, Any],
        sysid: int = 1,
        compid: int = 1,
        problems: list[str] | None = None,
        statustext: StatusText | None = None,
        faults: Faults | None = None,
        link_time_scale: float = 1.0,
    ) -> MissionManager:
        """Rebuild a manager from :meth:`to_dict` output (see :meth:`MissionStore.restore`)."""
        manager = cls(sysid=sysid, compid=compid, statustext=statustext, faults=faults,
                      link_time_scale=link_time_scale)
        manager.store.restore(data, problems)
        return manager

    # ------------------------------------------------------------------ the contract
    def handle(self, msg: mavlink.MAVLink_message, now_s: float, link: int) -> list[Outgoing]:
        """Handle one decoded MISSION_* message received on ``link`` at ``now_s``; return messages to send.

        Messages addressed to another system or component, and non-mission messages, return ``[]``.
        """
        handler = _HANDLERS.get(msg.get_type())
        if handler is None or not self._for_me(msg):
            return []
        try:
            return handler(self, msg, now_s, link)
        finally:
            self._uploading = self._receivers()

    def poll(self, now_s: float) -> list[Outgoing]:
        """Run the upload timers: re-request after REQUEST_RETRY_S, cancel after UPLOAD_TIMEOUT_S."""
        if not self._uploading:  # the vehicle polls at every deadline; an upload is rare
            return []
        out: list[Outgoing] = []
        try:
            for transfer in self._uploading:
                out.extend(transfer.poll(now_s))
        finally:
            self._uploading = self._receivers()
        return out

    def next_deadline(self) -> float:
        """The next time :meth:`poll` has something to do; ``math.inf`` when no upload is in progress."""
        deadline = math.inf
        for transfer in self._uploading:  # asked at every poll: a loop, no list
            d = transfer.next_deadline()
            if d < deadline:
                deadline = d
        return deadline

    def _receivers(self) -> tuple[ItemTransfer, ...]:
        """The transfers receiving an upload (one at most: :meth:`_start`); they change only in
        :meth:`handle` and :meth:`poll`, which keep ``_uploading`` up to date with this."""
        return tuple(t for t in self._transfers.values() if t.receiving)

    @property
    def upload_in_progress(self) -> bool:
        """True while an upload is being received."""
        return self._receiving() is not None

    def _receiving(self) -> ItemTransfer | None:
        return next((t for t in self._transfers.values() if t.receiving), None)

    def _for_me(self, msg: mavlink.MAVLink_message) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.sysid) and tc in (0, self.compid)

    def _start(self, msg: mavlink.MAVLink_message, link: int) -> tuple[Peer, Outgoing | None]:
        """Before an upload or partial write: DENIED while another station uploads; the same station's
        unfinished upload is dropped, and no earlier upload's last item is re-acknowledged any more."""
        peer = (link, *sender(msg))
        running = self._receiving()
        if running is not None:
            if running.peer != peer:
                logger.info("upload from %d/%d refused: another upload is in progress", peer[1], peer[2])
                return peer, ack(msg, link, msg.mission_type, mavlink.MAV_MISSION_DENIED)
            running.cancel()
        return peer, None

    def _forget_done(self) -> None:
        for transfer in self._transfers.values():
            transfer.done = None

    # ------------------------------------------------------------------ handlers
    def _handle_count(self, msg: mavlink.MAVLink_message, now_s: float, link: int) -> list[Outgoing]:
        transfer = self._transfers.get(msg.mission_type)
        if transfer is None:
            return [ack(msg, link, msg.mission_type, mavlink.MAV_MISSION_UNSUPPORTED)]
        if transfer.count_unanswered():
            return []
        peer, refusal = self._start(msg, link)
        if refusal is not None:
            return [refusal]
        if msg.count <= MISSION_ITEMS_MAX[msg.mission_type]:  # a list too long changes nothing
            self._forget_done()
        return [transfer.start_upload(peer, msg.count, now_s)]

    def _handle_write_partial(self, msg: mavlink.MAVLink_message, now_s: float, link: int) -> list[Outgoing]:
        transfer = self._transfers.get(msg.mission_type)
        if transfer is None:
            return [ack(msg, link, msg.mission_type, mavlink.MAV_MISSION_UNSUPPORTED)]
        peer = (link, *sender(msg))
        running = self._receiving()
        if running is not None and running.peer != peer:
            return [ack(msg, link, msg.mission_type, mavlink.MAV_MISSION_DENIED)]
        reply = transfer.start_partial(peer, int(msg.start_index), int(msg.end_index), now_s)
        if transfer.receiving:
            if running is not None and running is not transfer:
                running.cancel()
            self._forget_done()
        return [reply]

    def _handle_item(self, msg: mavlink.MAVLink_message, now_s: float, link: int) -> list[Outgoing]:
        mission_type = getattr(msg, "mission_type", 0) or 0
        if msg.current == 2:
            return [self._guided_item(msg, link, mission_type)]
        if msg.current == 3:
            # ArduPilot's "change altitude only" request (handle_change_alt_request): acknowledged; a boat
            # on the water has no altitude to change
            return [ack(msg, link, mission_type, ACK)]
        peer = (link, *sender(msg))
        transfer = self._transfers.get(mission_type)
        running = self._receiving()
        if running is not None and running is not transfer:
            refused = mavlink.MAV_MISSION_DENIED if running.peer != peer else mavlink.MAV_MISSION_INVALID
            return [ack(msg, link, mission_type, refused)]
        if transfer is None:
            return []
        return transfer.receive_item(msg, peer, now_s)

    def _guided_item(self, msg: mavlink.MAVLink_message, link: int, mission_type: int) -> Outgoing:
        try:
            item = MissionItem.from_message(msg)
        except MissionError as exc:
            return ack(msg, link, mission_type, exc.result)
        result = mavlink.MAV_MISSION_INVALID
        if mission_type == MISSION_TYPE_MISSION:
            result = check_item(item, MISSION_TYPE_MISSION)
        if result == ACK:
            if item.command != mavlink.MAV_CMD_NAV_WAYPOINT or self.on_guided_target is None:
                result = mavlink.MAV_MISSION_UNSUPPORTED
            elif not self.on_guided_target(item.lat_deg, item.lon_deg):
                result = mavlink.MAV_MISSION_DENIED
        return ack(msg, link, mission_type, result)

    def _handle_request_list(self, msg: mavlink.MAVLink_message, now_s: float, link: int) -> list[Outgoing]:
        transfer = self._transfers.get(msg.mission_type)
        if transfer is None:
            return [ack(msg, link, msg.mission_type, mavlink.MAV_MISSION_UNSUPPORTED)]
        fault = self._list_unanswered
        if fault is not None and msg.mission_type == MISSION_TYPE_MISSION and self.faults.take(fault):
            return []
        return [transfer.send_count(msg, link)]

    def _handle_request_partial_list(
        self, msg: mavlink.MAVLink_message, now_s: float, link: int
    ) -> list[Outgoing]:
        # ArduPilot (4.x, whose MissionItemProtocol has no partial read) sends nothing back, whatever the
        # range, and ground stations download the whole list instead; the boat answers as it does
        logger.debug(
            "MISSION_REQUEST_PARTIAL_LIST %d..%d from %d/%d not answered, as ArduPilot",
            msg.start_index, msg.end_index, *sender(msg),
        )
        return []

    def _handle_request(self, msg: mavlink.MAVLink_message, now_s: float, link: int) -> list[Outgoing]:
        transfer = self._transfers.get(msg.mission_type)
        if transfer is None:
            return [ack(msg, link, msg.mission_type, mavlink.MAV_MISSION_UNSUPPORTED)]
        if self._download_faults and msg.mission_type == MISSION_TYPE_MISSION:
            return self._faulted_item(transfer, msg, link)
        return [transfer.send_item(msg, link, self.current_seq)]

    def _faulted_item(
        self, transfer: ItemTransfer, msg: mavlink.MAVLink_message, link: int
    ) -> list[Outgoing]:
        """A download request under ``mission.item_unanswered`` (nothing) or ``mission.wrong_seq`` (the
        next item, or the one before the last)."""
        for fault in self._download_faults:
            if fault["seq"] != msg.seq or not self.faults.take(fault):
                continue
            if fault.name == "mission.item_unanswered":
                return []
            wrong = msg.seq + 1 if msg.seq + 1 < self.count(MISSION_TYPE_MISSION) else msg.seq - 1
            return [transfer.send_item(msg, link, self.current_seq, wrong)]
        return [transfer.send_item(msg, link, self.current_seq)]

    def _handle_ack(self, msg: mavlink.MAVLink_message, now_s: float, link: int) -> list[Outgoing]:
        transfer = self._transfers.get(msg.mission_type)
        if transfer is None:
            return []
        return transfer.handle_ack(msg, (link, *sender(msg)), now_s)

    def _handle_clear_all(self, msg: mavlink.MAVLink_message, now_s: float, link: int) -> list[Outgoing]:
        mission_type = msg.mission_type
        if mission_type == mavlink.MAV_MISSION_TYPE_ALL:
            types: Sequence[int] = MISSION_TYPES
        elif mission_type in MISSION_TYPES:
            types = (mission_type,)
        else:
            return [ack(msg, link, mission_type, mavlink.MAV_MISSION_UNSUPPORTED)]
        for t in types:
            self._transfers[t].cancel()
            self._commit(t, [])
        return [ack(msg, link, mission_type, ACK)]

    def _handle_set_current(self, msg: mavlink.MAVLink_message, now_s: float, link: int) -> list[Outgoing]:
        if not self.set_current(msg.seq):
            text = f"Mission item {msg.seq} does not exist"
            return [(link, m) for m in self.statustext.messages(mavlink.MAV_SEVERITY_WARNING, text)]
        return [(ALL_LINKS, self.mission_current_message(self.mission_state_source()))]

    # ------------------------------------------------------------------ what the navigator reports
    def event_messages(self, nav_output: Any, mission_state: int = 0) -> list[Outgoing]:
        """Build the messages for a navigator's events, all to every link.

        MISSION_ITEM_REACHED for each reached seq, MISSION_CURRENT when the current item changed, STATUSTEXT
        for each text (chunked when long).

        ``nav_output`` is a :class:`mavsail.vehicle.navigation.NavOutput` (``reached``, ``current_seq``,
        ``statustexts``); ``mission_state`` goes into MISSION_CURRENT (``Navigator.mission_state``).
        """
        out: list[Outgoing] = []
        for seq in nav_output.reached:
            out.append((ALL_LINKS, mavlink.MAVLink_mission_item_reached_message(seq)))
        if nav_output.current_seq is not None:
            self.current_seq = nav_output.current_seq
            out.append((ALL_LINKS, self.mission_current_message(mission_state)))
        for severity, text in nav_output.statustexts:
            out.extend((ALL_LINKS, m) for m in self.statustext.messages(severity, text))
        return out

    def mission_current_message(self, mission_state: int = 0) -> mavlink.MAVLink_mission_current_message:
        """A MISSION_CURRENT for the current item (``total`` = mission items excluding home)."""
        total = max(0, self.count(MISSION_TYPE_MISSION) - 1)
        return mavlink.MAVLink_mission_current_message(
            self.current_seq, total, mission_state, self.mission_mode_source()
        )


_HANDLERS: dict[str, _Handler] = {
    "MISSION_COUNT": MissionManager._handle_count,
    "MISSION_ITEM_INT": MissionManager._handle_item,
    "MISSION_ITEM": MissionManager._handle_item,
    "MISSION_REQUEST_LIST": MissionManager._handle_request_list,
    "MISSION_REQUEST_PARTIAL_LIST": MissionManager._handle_request_partial_list,
    "MISSION_REQUEST_INT": MissionManager._handle_request,
    "MISSION_REQUEST": MissionManager._handle_request,
    "MISSION_ACK": MissionManager._handle_ack,
    "MISSION_CLEAR_ALL": MissionManager._handle_clear_all,
    "MISSION_SET_CURRENT": MissionManager._handle_set_current,
    "MISSION_WRITE_PARTIAL_LIST": MissionManager._handle_write_partial,
}

MISSION_MESSAGE_TYPES = frozenset(_HANDLERS)
"""The message type names :meth:`MissionManager.handle` acts on (the vehicle routes these to it)."""
