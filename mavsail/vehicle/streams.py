"""Telemetry stream intervals in simulated time: defaults, SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM groups.

A stream is one message id sent every ``interval_s`` of simulated time; ``math.inf`` means off. Defaults are
chosen so a ground station that asks for nothing still sees everything it draws (HEARTBEAT 1 Hz, ATTITUDE
10 Hz, position and HUD 5 Hz, status 1-2 Hz). What a ground station asks for overrides them on its own link:
the vehicle keeps one table per link, as ArduPilot keeps one set (SRn_) per serial port.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

#: fastest stream the vehicle sends, seconds (50 Hz, ArduPilot's usual ceiling for a GCS link)
MIN_INTERVAL_S = 0.02

#: default interval of every streamed message, seconds of simulated time
DEFAULT_INTERVALS_S: dict[int, float] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 0.1,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.2,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 0.2,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 0.2,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 0.5,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 0.5,
    mavlink.MAVLINK_MSG_ID_RC_CHANNELS: 0.5,
    mavlink.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: 0.5,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 5.0,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 1.0,
    # off unless asked for (SET_MESSAGE_INTERVAL, REQUEST_MESSAGE): MAVSDK asks for it on connecting
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: math.inf,
}

#: ArduPilot's stream groups (Rover's GCS_Mavlink.cpp STREAM_* tables), restricted to what mavsail sends
DATA_STREAM_GROUPS: dict[int, tuple[int, ...]] = {
    mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: (
        mavlink.MAVLINK_MSG_ID_SYS_STATUS,
        mavlink.MAVLINK_MSG_ID_GPS_RAW_INT,
        mavlink.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT,
        mavlink.MAVLINK_MSG_ID_MISSION_CURRENT,
    ),
    mavlink.MAV_DATA_STREAM_POSITION: (
        mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
        mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    ),
    mavlink.MAV_DATA_STREAM_RC_CHANNELS: (
        mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
        mavlink.MAVLINK_MSG_ID_RC_CHANNELS,
    ),
    mavlink.MAV_DATA_STREAM_EXTRA1: (mavlink.MAVLINK_MSG_ID_ATTITUDE,),
    mavlink.MAV_DATA_STREAM_EXTRA2: (mavlink.MAVLINK_MSG_ID_VFR_HUD,),
    mavlink.MAV_DATA_STREAM_EXTRA3: (
        mavlink.MAVLINK_MSG_ID_SYSTEM_TIME,
        mavlink.MAVLINK_MSG_ID_BATTERY_STATUS,
        mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT,
    ),
}


def group_members(stream_id: int) -> tuple[int, ...]:
    """Message ids of a REQUEST_DATA_STREAM group; MAV_DATA_STREAM_ALL (0) is every group; unknown: none."""
    if stream_id == mavlink.MAV_DATA_STREAM_ALL:
        return tuple(m for members in DATA_STREAM_GROUPS.values() for m in members)
    return DATA_STREAM_GROUPS.get(stream_id, ())


@dataclass(slots=True)
class Stream:
    """One periodic message: its id, current interval (inf = off), and when it is next due."""

    msg_id: int
    interval_s: float
    next_s: float

    def reschedule(self, now_s: float) -> None:
        """Move ``next_s`` one interval on, without bunching after a stall (skip, never burst)."""
        nxt = self.next_s + self.interval_s
        self.next_s = nxt if nxt > now_s else now_s + self.interval_s


class StreamTable:
    """The streams of one vehicle, keyed by message id, in simulated time."""

    def __init__(self, now_s: float) -> None:
        self.streams: dict[int, Stream] = {
            msg_id: Stream(msg_id, interval, now_s if interval != math.inf else math.inf)
            for msg_id, interval in DEFAULT_INTERVALS_S.items()
        }
        # ordered so HEARTBEAT goes first when several are due together
        self._ordered = list(self.streams.values())
        self._regroup()
        #: each stream's default interval (what a reset goes back to), the added streams' included
        self._defaults = dict(DEFAULT_INTERVALS_S)

    def copy(self) -> StreamTable:
        """An independent table with the same intervals and due times."""
        twin = StreamTable.__new__(StreamTable)
        twin.streams = {
            msg_id: Stream(st.msg_id, st.interval_s, st.next_s) for msg_id, st in self.streams.items()
        }
        twin._ordered = [twin.streams[st.msg_id] for st in self._ordered]
        twin._regroup()
        twin._defaults = dict(self._defaults)
        return twin

    def add_stream(self, msg_id: int, interval_s: float, now_s: float) -> None:
        """Stream one more message id, first due at ``now_s`` (a sailing boat's WIND)."""
        stream = Stream(msg_id, interval_s, now_s if interval_s != math.inf else math.inf)
        self.streams[msg_id] = stream
        self._defaults[msg_id] = interval_s
        self._ordered.append(stream)
        self._regroup()

    def is_streamable(self, msg_id: int) -> bool:
        """True for the message ids this vehicle can stream."""
        return msg_id in self.streams

    def set_interval(self, msg_id: int, interval_s: float, now_s: float) -> float:
        """Set one stream's interval (``inf`` = off, at least :data:`MIN_INTERVAL_S`); return it."""
        stream = self.streams[msg_id]
        if interval_s != math.inf:
            interval_s = max(interval_s, MIN_INTERVAL_S)
        was_off = stream.interval_s == math.inf
        stream.interval_s = interval_s
        if interval_s == math.inf:
            stream.next_s = math.inf
        elif was_off or stream.next_s > now_s + interval_s:
            stream.next_s = now_s
        self._regroup()
        return interval_s

    def reset(self, msg_id: int, now_s: float) -> float:
        """Back to the default interval; return it."""
        return self.set_interval(msg_id, self._defaults[msg_id], now_s)

    def interval_s(self, msg_id: int) -> float:
        """The current interval of a stream (inf = off)."""
        return self.streams[msg_id].interval_s

    def due(self, now_s: float) -> list[int]:
        """Message ids due by ``now_s``, each rescheduled one interval on."""
        if now_s < self._earliest_s:
            return []
        due_lanes: list[tuple[Stream, ...]] = []
        earliest_s = math.inf  # the new earliest next_s, found in the same pass (plain loops: called often)
        for lane in self._lanes:
            head = lane[0]
            next_s = head.next_s
            if next_s <= now_s:
                head.reschedule(now_s)  # once for the lane: its streams have the same times
                next_s = head.next_s
                for stream in lane:
                    stream.next_s = next_s
                due_lanes.append(lane)
            if next_s < earliest_s:
                earliest_s = next_s
        self._earliest_s = earliest_s
        if len(due_lanes) == 1:
            return [stream.msg_id for stream in due_lanes[0]]
        out = [stream.msg_id for lane in due_lanes for stream in lane]
        out.sort(key=self._order.__getitem__)  # the table's order across lanes
        return out

    def _regroup(self) -> None:
        """Group the streams that are on into lanes of one interval and one due time, in table order: a
        lane stays one, as due() moves all its streams at once (five lanes by default, not sixteen
        streams, to look at on every poll); and find the earliest due time."""
        lanes: dict[tuple[float, float], list[Stream]] = {}
        for stream in self._ordered:
            if stream.next_s != math.inf:
                lanes.setdefault((stream.interval_s, stream.next_s), []).append(stream)
        self._lanes = [tuple(lane) for lane in lanes.values()]
        self._order = {stream.msg_id: i for i, stream in enumerate(self._ordered)}
        self._earliest_s = self._min_next_s()

    def next_deadline(self) -> float:
        """Earliest time any stream is due."""
        # kept up to date by due(), set_interval() and add_stream(), the only places that move or add a
        # stream's next_s: the vehicle asks once per poll
        return self._earliest_s

    def _min_next_s(self) -> float:
        earliest_s = math.inf
        for stream in self._ordered:
            if stream.next_s < earliest_s:
                earliest_s = stream.next_s
        return earliest_s
