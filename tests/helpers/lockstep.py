"""In-process boats: a ``Vehicle`` and its lockstep ground station, and mission uploads through it.

No sockets and no wall clock: simulated time moves only when a test says so (see
``mavsail.vehicle.harness``). Each test module keeps its own seed (and start time) as arguments of
:func:`make`, so its runs stay the ones it was written against.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as M

from mavsail.vehicle import Vehicle, VehicleConfig
from mavsail.vehicle.harness import LockstepGcs, lockstep

SQUARE_NE = [(100.0, 0.0), (100.0, 100.0), (0.0, 100.0), (0.0, 0.0)]


def make(seed: int | None = 0, now_s: float = 0.0, mode: int | None = None, arm: bool = False,
         **cfg) -> tuple[Vehicle, LockstepGcs]:
    """A vehicle booted at ``now_s`` with ``VehicleConfig(seed=seed, **cfg)``; then, if asked, switched to
    ``mode`` (a Rover custom mode number) and armed, without checking the acks."""
    vehicle, gcs = lockstep(VehicleConfig(seed=seed, **cfg), now_s)
    if mode is not None:
        gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, mode)
    if arm:
        gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    return vehicle, gcs


def result(msgs, command: int) -> int:
    """The result of the one COMMAND_ACK for ``command`` in ``msgs``."""
    acks = [m for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == command]
    assert len(acks) == 1
    return acks[0].result


def upload_route(gcs: LockstepGcs, points_ne, mission_type: int = 0, command: int = M.MAV_CMD_NAV_WAYPOINT):
    """Upload ``points_ne`` (metres from home) as one mission of ``mission_type``; assert it is ACCEPTED.

    A mission (type 0) gets home as item 0 and waypoints; a fence or rally list gets ``command`` items with
    param1 the item count (a fence polygon's vertex count)."""
    vehicle = gcs.vehicle
    home = [(vehicle.home_lat_deg, vehicle.home_lon_deg)] if mission_type == 0 else []
    latlons = home + [vehicle.plane.to_lat_lon(n, e) for n, e in points_ne]
    out = gcs.send(M.MAVLink_mission_count_message(1, 1, len(latlons), mission_type))
    for seq, (lat, lon) in enumerate(latlons):
        cmd = M.MAV_CMD_NAV_WAYPOINT if mission_type == 0 else command
        p1 = len(latlons) if mission_type == 1 else 0
        out = gcs.send(
            M.MAVLink_mission_item_int_message(
                1, 1, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, cmd, 0, 1, p1, 0, 0, 0,
                int(round(lat * 1e7)), int(round(lon * 1e7)), 0, mission_type,
            )
        )
    acks = [m for m in out if m.get_type() == "MISSION_ACK"]
    assert acks and acks[-1].type == M.MAV_MISSION_ACCEPTED, out


def upload_items(gcs: LockstepGcs, items):
    """Upload home then ``items``: (command, (p1, p2, p3, p4), (north_m, east_m) or None); return the one
    MISSION_ACK. An item without a place goes in MAV_FRAME_MISSION."""
    vehicle = gcs.vehicle
    rows = [(M.MAV_CMD_NAV_WAYPOINT, (0, 0, 0, 0), (0.0, 0.0)), *items]
    out = gcs.send(M.MAVLink_mission_count_message(1, 1, len(rows), 0))
    for seq, (command, params, ne) in enumerate(rows):
        lat, lon = vehicle.plane.to_lat_lon(*ne) if ne is not None else (0.0, 0.0)
        frame = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT if ne is not None else M.MAV_FRAME_MISSION
        out = gcs.send(M.MAVLink_mission_item_int_message(
            1, 1, seq, frame, command, 0, 1, *params, int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0))
    (ack,) = [m for m in out if m.get_type() == "MISSION_ACK"]
    return ack


#: what a streaming boat sends in its first 30 s once armed in GUIDED and asked for its parameters
STREAMING_TYPES = {"HEARTBEAT", "ATTITUDE", "PARAM_VALUE", "STATUSTEXT", "COMMAND_ACK", "BATTERY_STATUS"}


def stream_for_30_s(gcs: LockstepGcs) -> set[str]:
    """GUIDED, armed, the parameter list asked for, then 30 simulated seconds: the message types received."""
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 15)
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    gcs.send(M.MAVLink_param_request_list_message(1, 1))
    gcs.run_until(30.0)
    return {m.get_type() for _, m in gcs.received}
