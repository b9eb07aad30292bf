"""The mission transfer protocol in-process on a fake clock, messages encoded and decoded as on the wire."""

from __future__ import annotations

import json
import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.vehicle.mission import (
    MISSION_ITEMS_MAX,
    REQUEST_RETRY_S,
    UPLOAD_TIMEOUT_S,
    MissionError,
    MissionItem,
    MissionManager,
)

M = mavlink
HOME = (50.7800, -1.2700, 0.0)


class Wire:
    """A ground station and the vehicle's decoder: every message is packed and parsed, as over a link."""

    def __init__(self, gcs_sysid: int = 255, gcs_compid: int = 190) -> None:
        self.gcs = M.MAVLink(None, srcSystem=gcs_sysid, srcComponent=gcs_compid)
        self.vehicle_rx = M.MAVLink(None, srcSystem=1, srcComponent=1)
        self.vehicle_tx = M.MAVLink(None, srcSystem=1, srcComponent=1)
        self.gcs_rx = M.MAVLink(None, srcSystem=gcs_sysid, srcComponent=gcs_compid)

    def up(self, msg: M.MAVLink_message) -> M.MAVLink_message:
        """What the vehicle decodes when the ground station sends ``msg``."""
        (decoded,) = self.vehicle_rx.parse_buffer(msg.pack(self.gcs))
        return decoded

    def down(self, outgoing: list) -> list[tuple[int | None, M.MAVLink_message]]:
        """What the ground station decodes of the vehicle's replies, with their link numbers."""
        out = []
        for link, msg in outgoing:
            (decoded,) = self.gcs_rx.parse_buffer(msg.pack(self.vehicle_tx))
            out.append((link, decoded))
        return out


def send(mm: MissionManager, wire: Wire, msg: M.MAVLink_message, now_s: float, link: int = 0) -> list:
    return [m for _, m in wire.down(mm.handle(wire.up(msg), now_s, link))]


def waypoint(
    lat_deg: float,
    lon_deg: float,
    seq: int,
    command: int = M.MAV_CMD_NAV_WAYPOINT,
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, math.nan),
    mission_type: int = 0,
    frame: int = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
) -> M.MAVLink_message:
    return M.MAVLink_mission_item_int_message(
        1,
        1,
        seq,
        frame,
        command,
        0,
        1,
        *params,
        round(lat_deg * 1e7),
        round(lon_deg * 1e7),
        0.0,
        mission_type,
    )


def square_items(n: int = 5) -> list[M.MAVLink_message]:
    """Home + n-1 waypoints around home, as a ground station would upload them."""
    msgs = [waypoint(*HOME[:2], 0)]
    for i in range(1, n):
        msgs.append(waypoint(HOME[0] + 0.001 * i, HOME[1] + 0.001 * (i % 2), i))
    return msgs


def upload(
    mm: MissionManager,
    wire: Wire,
    items: list[M.MAVLink_message],
    mission_type: int = 0,
    now_s: float = 0.0,
    link: int = 0,
) -> list:
    """Upload as a well-behaved ground station: answer each request with the item it asks for.

    Returns every reply; a refusal's STATUSTEXT comes just before its MISSION_ACK.
    """
    replies = send(mm, wire, M.MAVLink_mission_count_message(1, 1, len(items), mission_type), now_s, link)
    seen = []
    while replies:
        seen.extend(r for r in replies if r.get_type() == "STATUSTEXT")
        (reply,) = [r for r in replies if r.get_type() != "STATUSTEXT"]
        seen.append(reply)
        if reply.get_type() == "MISSION_ACK":
            return seen
        assert reply.get_type() == "MISSION_REQUEST_INT"
        assert reply.mission_type == mission_type
        now_s += 0.01
        replies = send(mm, wire, items[reply.seq], now_s, link)
    return seen


def download(mm: MissionManager, wire: Wire, mission_type: int = 0, use_int: bool = True) -> list:
    (count,) = send(mm, wire, M.MAVLink_mission_request_list_message(1, 1, mission_type), 0.0)
    assert count.get_type() == "MISSION_COUNT"
    assert (count.target_system, count.target_component) == (255, 190)
    items = []
    for seq in range(count.count):
        req = (M.MAVLink_mission_request_int_message if use_int else M.MAVLink_mission_request_message)(
            1, 1, seq, mission_type
        )
        (item,) = send(mm, wire, req, 0.0)
        assert item.seq == seq
        items.append(item)
    assert send(mm, wire, M.MAVLink_mission_ack_message(1, 1, 0, mission_type), 0.0) == []
    return items


@pytest.fixture
def mm() -> MissionManager:
    manager = MissionManager()
    manager.set_home(*HOME)
    return manager


@pytest.fixture
def wire() -> Wire:
    return Wire()


def test_empty_lists_download_as_count_zero_and_home_only(wire: Wire) -> None:
    bare = MissionManager()
    for mission_type in (0, 1, 2):
        (count,) = send(bare, wire, M.MAVLink_mission_request_list_message(1, 1, mission_type), 0.0)
        assert (count.get_type(), count.count, count.mission_type) == ("MISSION_COUNT", 0, mission_type)
    bare.set_home(*HOME)
    (home,) = download(bare, wire, 0)
    assert home.get_type() == "MISSION_ITEM_INT"
    assert (home.x, home.y) == (round(HOME[0] * 1e7), round(HOME[1] * 1e7))


def test_upload_then_download_round_trip(mm: MissionManager, wire: Wire) -> None:
    items = square_items(6)
    replies = upload(mm, wire, items)
    assert [r.get_type() for r in replies] == ["MISSION_REQUEST_INT"] * 6 + ["MISSION_ACK"]
    assert [r.seq for r in replies[:-1]] == list(range(6))
    assert replies[-1].type == M.MAV_MISSION_ACCEPTED
    assert (replies[-1].target_system, replies[-1].target_component) == (255, 190)
    assert mm.version(0) == 1
    got = download(mm, wire)
    assert [(g.x, g.y, g.command) for g in got[1:]] == [(i.x, i.y, i.command) for i in items[1:]]
    assert math.isnan(got[1].param4)  # "default yaw" survives storage


def test_home_is_seq_zero_whatever_was_uploaded(mm: MissionManager, wire: Wire) -> None:
    items = square_items(3)
    items[0] = waypoint(10.0, 10.0, 0)
    upload(mm, wire, items)
    got = download(mm, wire)
    assert (got[0].x, got[0].y) == (round(HOME[0] * 1e7), round(HOME[1] * 1e7))
    mm.set_home(50.8, -1.3)
    assert download(mm, wire)[0].x == 508_000_000


def test_legacy_float_items_are_requested_as_int_and_served_as_float(mm: MissionManager, wire: Wire) -> None:
    floats = [
        M.MAVLink_mission_item_message(
            1,
            1,
            seq,
            M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
            16,
            0,
            1,
            0,
            0,
            0,
            0,
            HOME[0] + 0.001 * seq,
            HOME[1],
            0.0,
            0,
        )
        for seq in range(3)
    ]
    replies = upload(mm, wire, floats)
    assert replies[0].get_type() == "MISSION_REQUEST_INT"
    assert replies[-1].type == M.MAV_MISSION_ACCEPTED
    stored = mm.items(0)[2]
    assert stored.x == pytest.approx((HOME[0] + 0.002) * 1e7, abs=20)  # float32 on the wire
    got = download(mm, wire, use_int=False)
    assert got[2].get_type() == "MISSION_ITEM"
    assert got[2].x == pytest.approx(HOME[0] + 0.002, abs=1e-5)


@pytest.mark.parametrize(
    "mission_type, command, params",
    [
        (1, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, (4, 0, 0, 0)),
        (2, M.MAV_CMD_NAV_RALLY_POINT, (0, 0, 0, 0)),
    ],
)
def test_fence_and_rally_lists_are_separate(
    mm: MissionManager, wire: Wire, mission_type: int, command: int, params: tuple
) -> None:
    upload(mm, wire, square_items(3))
    corners = [(0.002, 0.002), (0.002, -0.002), (-0.002, -0.002), (-0.002, 0.002)]
    msgs = [
        waypoint(HOME[0] + dn, HOME[1] + de, i, command, params, mission_type, M.MAV_FRAME_GLOBAL_INT)
        for i, (dn, de) in enumerate(corners)
    ]
    assert upload(mm, wire, msgs, mission_type)[-1].type == M.MAV_MISSION_ACCEPTED
    assert [i.command for i in mm.items(mission_type)] == [command] * 4
    assert len(download(mm, wire, mission_type)) == 4
    assert mm.count(0) == 3 and mm.version(0) == 1 and mm.version(mission_type) == 1
    (ack,) = send(mm, wire, M.MAVLink_mission_clear_all_message(1, 1, mission_type), 0.0)
    assert (ack.type, ack.mission_type) == (M.MAV_MISSION_ACCEPTED, mission_type)
    assert mm.items(mission_type) == () and mm.count(0) == 3


def test_clear_all_keeps_home(mm: MissionManager, wire: Wire) -> None:
    upload(mm, wire, square_items(4))
    (ack,) = send(mm, wire, M.MAVLink_mission_clear_all_message(1, 1, 0), 0.0)
    assert ack.type == M.MAV_MISSION_ACCEPTED
    assert mm.count(0) == 1 and mm.version(0) == 2
    (ack,) = send(mm, wire, M.MAVLink_mission_clear_all_message(1, 1, M.MAV_MISSION_TYPE_ALL), 0.0)
    assert ack.type == M.MAV_MISSION_ACCEPTED and mm.version(1) == 1 and mm.version(2) == 1


def test_count_zero_upload_clears(mm: MissionManager, wire: Wire) -> None:
    upload(mm, wire, square_items(4))
    (ack,) = send(mm, wire, M.MAVLink_mission_count_message(1, 1, 0, 0), 0.0)
    assert ack.type == M.MAV_MISSION_ACCEPTED and mm.count(0) == 1


def test_set_current(mm: MissionManager, wire: Wire) -> None:
    upload(mm, wire, square_items(5))
    (cur,) = send(mm, wire, M.MAVLink_mission_set_current_message(1, 1, 3), 0.0)
    assert (cur.get_type(), cur.seq, cur.total) == ("MISSION_CURRENT", 3, 4)
    assert mm.current_seq == 3
    (warn,) = send(mm, wire, M.MAVLink_mission_set_current_message(1, 1, 5), 0.0)
    assert warn.get_type() == "STATUSTEXT" and mm.current_seq == 3
    # the navigator can veto through the hook
    mm.on_set_current = lambda seq: seq != 2
    assert not mm.set_current(2) and mm.current_seq == 3
    assert mm.set_current(4) and mm.current_seq == 4
    assert download(mm, wire)[4].current == 1


def test_lost_request_is_repeated_after_one_second(mm: MissionManager, wire: Wire) -> None:
    items = square_items(4)
    (req,) = send(mm, wire, M.MAVLink_mission_count_message(1, 1, 4, 0), 0.0)
    assert req.seq == 0
    assert mm.next_deadline() == pytest.approx(REQUEST_RETRY_S)
    assert mm.poll(0.5) == []
    (again,) = [m for _, m in wire.down(mm.poll(REQUEST_RETRY_S))]
    # unanswered, the request is offered as the other kind: ArduPilot's own float MISSION_REQUEST, which
    # scripts written against ArduPilot wait for
    assert (req.get_type(), again.get_type(), again.seq) == ("MISSION_REQUEST_INT", "MISSION_REQUEST", 0)
    # the ground station's item is lost too: another request a second later
    (again,) = [m for _, m in wire.down(mm.poll(2 * REQUEST_RETRY_S))]
    assert (again.get_type(), again.seq) == ("MISSION_REQUEST_INT", 0)
    now = 2.1
    for seq in range(4):
        replies = send(mm, wire, items[seq], now)
        now += 0.1
    assert replies[0].type == M.MAV_MISSION_ACCEPTED and mm.count(0) == 4


def _float_item(msg: M.MAVLink_message) -> M.MAVLink_message:
    """The legacy float MISSION_ITEM of a MISSION_ITEM_INT (pymavlink's mavwp loads these)."""
    return M.MAVLink_mission_item_message(
        msg.target_system, msg.target_component, msg.seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, msg.command,
        msg.current, msg.autocontinue, msg.param1, msg.param2, msg.param3, msg.param4, msg.x / 1e7,
        msg.y / 1e7, msg.z, msg.mission_type)


def test_a_script_answering_the_float_request_with_float_items_is_asked_that_way_from_then_on(
    mm: MissionManager, wire: Wire
) -> None:
    """ArduPilot's pymavlink example waits for MISSION_REQUEST and sends mavwp's float MISSION_ITEMs: after
    the first item every request is a MISSION_REQUEST, with no second's wait per item."""
    items = [_float_item(m) for m in square_items(4)]
    send(mm, wire, M.MAVLink_mission_count_message(1, 1, 4, 0), 0.0)  # a MISSION_REQUEST_INT it ignores
    (again,) = [m for _, m in wire.down(mm.poll(REQUEST_RETRY_S))]
    assert again.get_type() == "MISSION_REQUEST"
    now = 1.1
    for seq in range(3):
        (req,) = send(mm, wire, items[seq], now)
        assert (req.get_type(), req.seq) == ("MISSION_REQUEST", seq + 1)
        now += 0.1
    (req,) = [m for _, m in wire.down(mm.poll(now + REQUEST_RETRY_S))]  # lost later: still the same kind
    assert (req.get_type(), req.seq) == ("MISSION_REQUEST", 3)
    (ack,) = send(mm, wire, items[3], now + REQUEST_RETRY_S + 0.1)
    assert ack.type == M.MAV_MISSION_ACCEPTED and mm.count(0) == 4


def test_one_kind_asked_and_answered_is_kept(mm: MissionManager, wire: Wire) -> None:
    items = square_items(3)
    (req,) = send(mm, wire, M.MAVLink_mission_count_message(1, 1, 3, 0), 0.0)
    (req,) = send(mm, wire, items[0], 0.1)  # answered the INT request before any re-request
    (again,) = [m for _, m in wire.down(mm.poll(0.1 + REQUEST_RETRY_S))]  # item 1 lost: asked again
    assert (req.get_type(), again.get_type(), again.seq) == ("MISSION_REQUEST_INT", "MISSION_REQUEST_INT", 1)


def test_a_late_int_answer_does_not_lock_the_upload_to_float_requests(mm: MissionManager, wire: Wire) -> None:
    """A station that answers only MISSION_REQUEST_INT, 1.05 s late (``--latency 600``): its answer to the
    INT request arrives after the float re-request went out. The boat must keep asking INT, or it stalls."""
    items = square_items(4)
    pending = [(0.0 + 1.05, 0)]  # (arrival time, seq) of the station's answers to INT requests
    send(mm, wire, M.MAVLink_mission_count_message(1, 1, 4, 0), 0.0)
    now, result = 0.0, None
    while now < 30.0 and result is None:
        now = round(now + 0.05, 2)
        out = [m for _, m in wire.down(mm.poll(now))]
        for t, seq in [p for p in pending if p[0] <= now]:
            pending.remove((t, seq))
            out += send(mm, wire, items[seq], now)
        for msg in out:
            if msg.get_type() == "MISSION_REQUEST_INT":
                pending.append((now + 1.05, msg.seq))
            elif msg.get_type() == "MISSION_ACK":
                result = msg.type
    assert result == M.MAV_MISSION_ACCEPTED and mm.count(0) == 4, (result, now)


def test_unsupported_ack_to_a_float_request_switches_to_int(mm: MissionManager, wire: Wire) -> None:
    """Older MAVSDK answers a float MISSION_REQUEST with MISSION_ACK UNSUPPORTED, meaning "use INT"."""
    items = square_items(2)
    send(mm, wire, M.MAVLink_mission_count_message(1, 1, 2, 0), 0.0)
    (again,) = [m for _, m in wire.down(mm.poll(REQUEST_RETRY_S))]
    assert again.get_type() == "MISSION_REQUEST"
    (req,) = send(mm, wire, M.MAVLink_mission_ack_message(1, 1, M.MAV_MISSION_UNSUPPORTED, 0), 1.1)
    assert (req.get_type(), req.seq) == ("MISSION_REQUEST_INT", 0) and mm.upload_in_progress
    (req,) = send(mm, wire, items[0], 1.2)
    assert req.get_type() == "MISSION_REQUEST_INT"
    (ack,) = send(mm, wire, items[1], 1.3)
    assert ack.type == M.MAV_MISSION_ACCEPTED


def test_repeated_item_rerequests_the_next_and_repeated_last_item_is_acked_again(
    mm: MissionManager, wire: Wire
) -> None:
    items = square_items(3)
    send(mm, wire, M.MAVLink_mission_count_message(1, 1, 3, 0), 0.0)
    send(mm, wire, items[0], 0.1)
    send(mm, wire, items[1], 0.2)
    # a repeat just after our request for 2: both are in flight, and answering each would double every
    # request from here on; the request stands
    assert send(mm, wire, items[1], 0.3) == []
    (req,) = send(mm, wire, items[1], 0.8)  # our request for 2 was lost; the GCS resends 1
    assert (req.get_type(), req.seq) == ("MISSION_REQUEST_INT", 2)
    (ack,) = send(mm, wire, items[2], 0.9)
    assert ack.type == M.MAV_MISSION_ACCEPTED
    (ack,) = send(mm, wire, items[2], 1.5)  # our ack was lost; the GCS resends the last item
    assert ack.type == M.MAV_MISSION_ACCEPTED
    assert mm.version(0) == 1


def test_timeout_cancels_and_keeps_the_old_mission(mm: MissionManager, wire: Wire) -> None:
    upload(mm, wire, square_items(5))
    before = mm.items(0)
    new = square_items(8)
    send(mm, wire, M.MAVLink_mission_count_message(1, 1, 8, 0), 10.0)
    send(mm, wire, new[0], 10.1)
    send(mm, wire, new[1], 10.2)
    t = 10.2
    cancel = []
    while not cancel:
        t = mm.next_deadline()
        assert t < math.inf
        cancel = [m for _, m in wire.down(mm.poll(t)) if m.get_type() == "MISSION_ACK"]
    assert t == pytest.approx(10.2 + UPLOAD_TIMEOUT_S)
    assert cancel[0].type == M.MAV_MISSION_OPERATION_CANCELLED
    assert mm.items(0) == before and mm.version(0) == 1
    assert mm.next_deadline() == math.inf and not mm.upload_in_progress
    assert send(mm, wire, new[2], t + 0.1) == []  # late items of the dead upload are ignored


def test_abandoned_upload_cancelled_by_gcs_keeps_the_old_mission(mm: MissionManager, wire: Wire) -> None:
    upload(mm, wire, square_items(5))
    before = mm.items(0)
    new = square_items(3)
    send(mm, wire, M.MAVLink_mission_count_message(1, 1, 3, 0), 1.0)
    send(mm, wire, new[0], 1.1)
    cancel = M.MAVLink_mission_ack_message(1, 1, M.MAV_MISSION_OPERATION_CANCELLED, 0)
    assert send(mm, wire, cancel, 1.2) == []
    assert mm.items(0) == before and not mm.upload_in_progress
    # a new upload (restart) from the same GCS drops the partial one
    send(mm, wire, M.MAVLink_mission_count_message(1, 1, 3, 0), 2.0)
    send(mm, wire, new[0], 2.1)
    (req,) = send(mm, wire, M.MAVLink_mission_count_message(1, 1, 3, 0), 2.2)
    assert req.seq == 0


def test_out_of_order_item_is_refused_with_invalid_sequence(mm: MissionManager, wire: Wire) -> None:
    items = square_items(4)
    send(mm, wire, M.MAVLink_mission_count_message(1, 1, 4, 0), 0.0)
    send(mm, wire, items[0], 0.1)
    (ack,) = send(mm, wire, items[2], 0.2)
    assert (ack.get_type(), ack.type) == ("MISSION_ACK", M.MAV_MISSION_INVALID_SEQUENCE)
    assert mm.count(0) == 1
    # the transfer is still open: the expected item is requested again and the upload can finish
    (req,) = [m for _, m in wire.down(mm.poll(1.2))]
    assert req.seq == 1
    for seq in (1, 2, 3):
        replies = send(mm, wire, items[seq], 1.3 + seq)
    assert replies[0].type == M.MAV_MISSION_ACCEPTED


def test_too_many_items_is_no_space(mm: MissionManager, wire: Wire) -> None:
    (ack,) = send(mm, wire, M.MAVLink_mission_count_message(1, 1, MISSION_ITEMS_MAX[0] + 1, 0), 0.0)
    assert ack.type == M.MAV_MISSION_NO_SPACE and not mm.upload_in_progress
    (req,) = send(mm, wire, M.MAVLink_mission_count_message(1, 1, MISSION_ITEMS_MAX[0], 0), 0.0)
    assert req.get_type() == "MISSION_REQUEST_INT"


@pytest.mark.parametrize(
    "command, params, lat, frame, expected",
    [
        (M.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, 0), HOME[0], 6, M.MAV_MISSION_UNSUPPORTED),
        (999, (1, 1500, 0, 0), HOME[0], 2, M.MAV_MISSION_UNSUPPORTED),  # no such MAV_CMD
        (M.MAV_CMD_NAV_DELAY, (-5, 0, 0, 0), 0.0, 2, M.MAV_MISSION_INVALID_PARAM1),
        (M.MAV_CMD_CONDITION_DELAY, (math.nan, 0, 0, 0), 0.0, 2, M.MAV_MISSION_INVALID_PARAM1),
        (M.MAV_CMD_CONDITION_DISTANCE, (-3, 0, 0, 0), 0.0, 2, M.MAV_MISSION_INVALID_PARAM1),
        (
            M.MAV_CMD_NAV_WAYPOINT,
            (0, 0, 0, 0),
            HOME[0],
            M.MAV_FRAME_LOCAL_NED,
            M.MAV_MISSION_UNSUPPORTED_FRAME,
        ),
        (M.MAV_CMD_NAV_WAYPOINT, (0, 0, 0, 0), 95.0, 6, M.MAV_MISSION_INVALID_PARAM5_X),
        (M.MAV_CMD_NAV_WAYPOINT, (-1, 0, 0, 0), HOME[0], 6, M.MAV_MISSION_INVALID_PARAM1),
        (M.MAV_CMD_NAV_WAYPOINT, (0, math.inf, 0, 0), HOME[0], 6, M.MAV_MISSION_INVALID_PARAM2),
        (M.MAV_CMD_NAV_LOITER_TIME, (math.nan, 0, 0, 0), HOME[0], 6, M.MAV_MISSION_INVALID_PARAM1),
        (M.MAV_CMD_NAV_LOITER_TURNS, (0, 0, 0, 0), HOME[0], 6, M.MAV_MISSION_INVALID_PARAM1),
        (M.MAV_CMD_DO_JUMP, (1.5, 2, 0, 0), 0.0, 2, M.MAV_MISSION_INVALID_PARAM1),
        (M.MAV_CMD_DO_JUMP, (9, 2, 0, 0), 0.0, 2, M.MAV_MISSION_INVALID_PARAM1),  # beyond the list
        (M.MAV_CMD_CONDITION_YAW, (90, 10, 2, 0), 0.0, 2, M.MAV_MISSION_INVALID_PARAM3),
        (M.MAV_CMD_CONDITION_YAW, (-1e38, 10, 0, 1), 0.0, 2, M.MAV_MISSION_INVALID_PARAM1),  # relative
        (M.MAV_CMD_CONDITION_YAW, (361, 10, 0, 0), 0.0, 2, M.MAV_MISSION_INVALID_PARAM1),
        (M.MAV_CMD_NAV_SET_YAW_SPEED, (1e38, 2, 0, 0), 0.0, 2, M.MAV_MISSION_INVALID_PARAM1),
        (M.MAV_CMD_DO_CHANGE_SPEED, (1, math.inf, 0, 0), 0.0, 2, M.MAV_MISSION_INVALID_PARAM2),
    ],
)
def test_bad_item_refuses_the_upload_and_keeps_the_old_mission(
    mm: MissionManager, wire: Wire, command: int, params: tuple, lat: float, frame: int, expected: int
) -> None:
    upload(mm, wire, square_items(3))
    before, version = mm.items(0), mm.version(0)
    items = square_items(4)
    items[2] = waypoint(lat, HOME[1], 2, command, params, frame=frame)
    replies = upload(mm, wire, items)
    assert replies[-1].get_type() == "MISSION_ACK"
    assert replies[-1].type == expected
    assert mm.items(0) == before and mm.version(0) == version and not mm.upload_in_progress
    # the ground station is told which item and why, not only the ack's code
    text = "".join(r.text for r in replies if r.get_type() == "STATUSTEXT")
    code = M.enums["MAV_MISSION_RESULT"][expected].name.removeprefix("MAV_MISSION_")
    assert text.startswith("Mission upload refused at item 2 (") and f"[{code}]" in text, text


def test_bad_fence_polygon_is_refused(mm: MissionManager, wire: Wire) -> None:
    # three vertices that claim to belong to a 4-vertex polygon
    msgs = [
        waypoint(
            HOME[0] + 0.001 * i,
            HOME[1] + 0.001 * (i % 2),
            i,
            M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            (4, 0, 0, 0),
            1,
            M.MAV_FRAME_GLOBAL_INT,
        )
        for i in range(3)
    ]
    assert upload(mm, wire, msgs, 1)[-1].type == M.MAV_MISSION_INVALID_PARAM1
    assert mm.items(1) == ()


def test_second_gcs_cannot_interleave_an_upload(mm: MissionManager, wire: Wire) -> None:
    other = Wire(gcs_sysid=254, gcs_compid=190)
    items = square_items(3)
    send(mm, wire, M.MAVLink_mission_count_message(1, 1, 3, 0), 0.0, link=0)
    (ack,) = send(mm, other, M.MAVLink_mission_count_message(1, 1, 5, 0), 0.1, link=1)
    assert (ack.type, ack.target_system) == (M.MAV_MISSION_DENIED, 254)
    out = mm.handle(wire.up(items[0]), 0.2, 0)
    assert [link for link, _ in out] == [0]  # replies go back on the uploader's link


def test_messages_for_another_system_or_component_are_ignored(mm: MissionManager, wire: Wire) -> None:
    assert send(mm, wire, M.MAVLink_mission_request_list_message(2, 1, 0), 0.0) == []
    assert send(mm, wire, M.MAVLink_mission_count_message(1, 50, 3, 0), 0.0) == []
    assert not mm.upload_in_progress
    assert len(send(mm, wire, M.MAVLink_mission_request_list_message(0, 0, 0), 0.0)) == 1
    mm.sysid = 7
    assert send(mm, wire, M.MAVLink_mission_request_list_message(1, 1, 0), 0.0) == []


def test_request_beyond_the_list_is_invalid_sequence(mm: MissionManager, wire: Wire) -> None:
    (ack,) = send(mm, wire, M.MAVLink_mission_request_int_message(1, 1, 3, 0), 0.0)
    assert ack.type == M.MAV_MISSION_INVALID_SEQUENCE


def test_guided_waypoint_goes_to_the_hook(mm: MissionManager, wire: Wire) -> None:
    target = waypoint(HOME[0] + 0.002, HOME[1], 0)
    target.current = 2
    (ack,) = send(mm, wire, target, 0.0)
    assert ack.type == M.MAV_MISSION_UNSUPPORTED
    seen = []
    mm.on_guided_target = lambda lat, lon: seen.append((lat, lon)) or True
    (ack,) = send(mm, wire, target, 0.0)
    assert ack.type == M.MAV_MISSION_ACCEPTED
    assert seen == [pytest.approx((HOME[0] + 0.002, HOME[1]))]
    assert mm.version(0) == 0  # not a mission change


def test_change_altitude_item_is_acknowledged_and_changes_nothing(mm: MissionManager, wire: Wire) -> None:
    """current == 3 is ArduPilot's "change altitude" request: acknowledged ACCEPTED, and nothing changes."""
    upload(mm, wire, square_items(3))
    before, version = mm.items(0), mm.version(0)
    request = waypoint(HOME[0], HOME[1], 0)
    request.current = 3
    (ack,) = send(mm, wire, request, 0.0)
    assert (ack.get_type(), ack.type) == ("MISSION_ACK", M.MAV_MISSION_ACCEPTED)
    assert mm.items(0) == before and mm.version(0) == version and not mm.upload_in_progress


def test_persistence_round_trip_through_json(mm: MissionManager, wire: Wire) -> None:
    upload(mm, wire, square_items(5))
    fence = [waypoint(HOME[0], HOME[1], 0, M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, (500, 0, 0, 0), 1)]
    upload(mm, wire, fence, 1)
    text = json.dumps(mm.to_dict(), allow_nan=False)
    back = MissionManager.from_dict(json.loads(text))
    for t in (0, 1, 2):
        assert [i.to_dict() for i in back.items(t)] == [i.to_dict() for i in mm.items(t)]
    assert back.home == pytest.approx(mm.home)
    assert math.isnan(back.items(0)[1].param4)
    assert back.version(0) >= 1  # a restored mission counts as new for the navigator


def test_from_dict_refuses_bad_stores_without_partial_state() -> None:
    good = MissionManager()
    good.replace(
        0, [MissionItem(command=16, x=0, y=0), MissionItem(command=16, x=507_860_000, y=-12_850_000)]
    )
    data = good.to_dict()
    data["lists"]["mission"][1]["command"] = 22  # NAV_TAKEOFF
    with pytest.raises(MissionError, match="UNSUPPORTED"):
        MissionManager.from_dict(data)
    with pytest.raises(MissionError):
        MissionManager.from_dict({"format": 2})
    with pytest.raises(MissionError):
        MissionManager.from_dict({"format": 1, "lists": {"mission": [{"command": "x"}]}})


def test_replace_and_set_home_refuse_bad_input_and_change_nothing(mm: MissionManager) -> None:
    with pytest.raises(MissionError):
        mm.replace(0, [MissionItem(command=16), MissionItem(command=16, x=950_000_000, y=1)])
    assert mm.version(0) == 0
    with pytest.raises(ValueError):
        mm.set_home(math.nan, 0.0)
    assert mm.home == pytest.approx(HOME)
    with pytest.raises(ValueError):
        mm.items(3)
