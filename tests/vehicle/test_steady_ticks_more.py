"""More sessions where skipped steady guidance ticks must change nothing, byte for byte.

The core skips the guidance ticks of a steady mode (HOLD, GUIDED holding a reached heading, a disarmed
paper boat) until the boat is told something. Each session here is played twice: as the vehicle runs, and
with nothing ever steady (every tick runs, the disarmed rudder at trim included); every packet the ground
station receives and the boat's state after each poll must be the same. The sessions reach the skip by
ways other than a plain message: a GCS failsafe's timer changing the mode, a parameter set through
``Vehicle.set_param`` while the speed ramps, a reboot, and polls at uneven times as the live loop makes.
"""

from __future__ import annotations

import random
import struct
from collections.abc import Callable

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from mavsail.vehicle import VehicleConfig
from mavsail.vehicle import modes as modes_mod
from mavsail.vehicle import pilot as pilot_mod
from mavsail.vehicle.harness import LockstepGcs, lockstep

Action = Callable[[LockstepGcs], object]


def _command(*params: float) -> Action:
    return lambda gcs: gcs.command_long(*params)


def _param_set(name: str, value: float) -> Action:
    msg = M.MAVLink_param_set_message(1, 1, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
    return lambda gcs: gcs.send(msg)


def _heartbeat(gcs: LockstepGcs) -> object:
    return gcs.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))


_GUIDED = _command(M.MAV_CMD_DO_SET_MODE, 1, 15)
_HOLD = _command(M.MAV_CMD_DO_SET_MODE, 1, 4)
_ARM = _command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
_DISARM = _command(M.MAV_CMD_COMPONENT_ARM_DISARM, 0)

SESSIONS: dict[str, list[tuple[float, Action]]] = {
    # GUIDED holds a reached heading (steady); the GCS falls silent and the failsafe's timer changes the mode
    "failsafe_to_hold": [(1.0, _heartbeat), (1.1, _param_set("FS_GCS_ENABLE", 1)),
                         (1.2, _param_set("FS_ACTION", 2)), (1.3, _GUIDED), (1.4, _ARM),
                         (1.5, _command(M.MAV_CMD_CONDITION_YAW, 120, 15, 1, 1)),
                         *((2.0 + i, _heartbeat) for i in range(12))],
    # HOLD while the speed ramps: CRUISE_SPEED by PARAM_SET, then by Vehicle.set_param (no message)
    "hold_cruise_speed": [(1.0, _HOLD), (1.1, _ARM), (10.0, _param_set("CRUISE_SPEED", 3.0)),
                          (20.0, lambda gcs: gcs.vehicle.set_param("CRUISE_SPEED", 1.5)), (30.0, _DISARM),
                          (35.0, _ARM)],
    # disarmed (the rudder at trim, steady) with a new speed waiting, then armed; a reboot in between
    "disarmed_speed_reboot": [(1.0, _HOLD), (2.0, _command(M.MAV_CMD_DO_CHANGE_SPEED, 1, 3.0, -1, 0)),
                              (4.0, _ARM), (8.0, _DISARM),
                              (9.0, _command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)),
                              (11.0, _HOLD), (12.0, _ARM)],
}


def _session(script: list[tuple[float, Action]], uneven: bool) -> list[bytes]:
    _, gcs = lockstep(VehicleConfig(seed=5))
    rng = random.Random(3)
    record: list[bytes] = []

    def run_to(t_s: float) -> None:
        while gcs.now_s < t_s:
            step_s = rng.uniform(0.001, 0.9) if uneven else 0.37
            gcs.run_until(min(t_s, gcs.now_s + step_s))
            v = gcs.vehicle
            record.append(struct.pack("<6d", v.time_s, v.heading_cw_deg, *v.position_ne_m, v.speed_m_s,
                                      v.rudder_left_deg))
        record.extend(bytes(m.get_msgbuf()) + struct.pack("<d", t) for t, m in gcs.received)
        gcs.received.clear()

    for t_s, action in script:
        run_to(t_s)
        action(gcs)
    run_to(script[-1][0] + 15.0)
    return record


@pytest.mark.parametrize("uneven", [False, True], ids=["even_polls", "uneven_polls"])
@pytest.mark.parametrize("name", sorted(SESSIONS))
def test_skipped_steady_ticks_change_nothing_here_either(name: str, uneven: bool,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    skipping = _session(SESSIONS[name], uneven)
    monkeypatch.setattr(modes_mod.HoldMode, "steady", False)
    monkeypatch.setattr(modes_mod.GuidedMode, "steady", property(lambda self: False))
    monkeypatch.setattr(pilot_mod, "_RUDDER_AT_TRIM", (None, 0.0, False))
    every_tick = _session(SESSIONS[name], uneven)
    assert len(skipping) == len(every_tick) > 50
    assert skipping == every_tick
