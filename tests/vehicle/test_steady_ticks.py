"""Guidance ticks the core skips while the mode is steady give the boat and its telemetry, bit for bit.

While a tick says the next ones would return the same (``Mode.steady``: HOLD, GUIDED holding a reached
heading; a disarmed paper boat) the core skips them until the boat is told something or its lists change.
The same session is played twice, once with no mode ever steady (every tick runs), and every packet the
ground station receives and the boat's state after each step must be the same.
"""

from __future__ import annotations

import struct

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from mavsail.vehicle import VehicleConfig
from mavsail.vehicle import modes as modes_mod
from mavsail.vehicle.harness import lockstep
from mavsail.vehicle.mission import MissionItem


def _session() -> list[bytes]:
    vehicle, gcs = lockstep(VehicleConfig(seed=11))
    record: list[bytes] = []
    texts: list[str] = []

    def run_to(t_s: float) -> None:
        while gcs.now_s < t_s:
            gcs.run_until(min(t_s, gcs.now_s + 0.37))
            v = gcs.vehicle
            record.append(struct.pack("<6d", v.time_s, v.heading_cw_deg, *v.position_ne_m, v.speed_m_s,
                                      v.rudder_left_deg))
        record.extend(bytes(m.get_msgbuf()) + struct.pack("<d", t) for t, m in gcs.received)
        texts.extend(m.text for _, m in gcs.received if m.get_type() == "STATUSTEXT")
        gcs.received.clear()

    run_to(3.0)  # disarmed
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 15)
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    gcs.command_long(M.MAV_CMD_CONDITION_YAW, 120, 15, 1, 1)  # a slew: not steady until reached
    run_to(30.0)
    gcs.command_long(M.MAV_CMD_DO_CHANGE_SPEED, 1, 3.0, -1, 0)  # the speed falls: the model follows
    run_to(45.0)
    gcs.send(M.MAVLink_set_attitude_target_message(0, 1, 1, 0b111, [1, 0, 0, 0], 0, 0, 0.15, 0))
    run_to(50.0)  # a streamed rate, then its timeout: holding the heading it then has
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 4)  # HOLD
    gcs.send(M.MAVLink_param_set_message(1, 1, b"FENCE_ENABLE", 1, M.MAV_PARAM_TYPE_REAL32))
    run_to(55.0)
    # a fence the boat is outside of, put straight into the list (no message): its lists changed, so the
    # next tick runs and the navigator acts on it (FENCE_ACTION)
    n, e = gcs.vehicle.position_ne_m
    corners = [(n + 200.0, e + 200.0), (n + 200.0, e + 300.0), (n + 300.0, e + 300.0), (n + 300.0, e + 200.0)]
    fence = []
    for north_m, east_m in corners:
        lat, lon = gcs.vehicle.plane.to_lat_lon(north_m, east_m)
        fence.append(MissionItem(command=M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                                 frame=M.MAV_FRAME_GLOBAL, param1=4, x=round(lat * 1e7), y=round(lon * 1e7),
                                 mission_type=1))
    gcs.vehicle.mission.replace(1, fence)
    run_to(56.0)
    assert any(text.startswith("Fence breached") for text in texts), texts
    run_to(60.0)
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 0)  # coasting to rest, rudder at trim
    run_to(70.0)
    return record


def test_skipped_steady_ticks_change_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    skipping = _session()
    monkeypatch.setattr(modes_mod.HoldMode, "steady", False)
    monkeypatch.setattr(modes_mod.GuidedMode, "steady", property(lambda self: False))
    every_tick = _session()
    assert len(skipping) == len(every_tick) > 200
    assert skipping == every_tick
