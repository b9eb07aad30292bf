"""Seeded sailing sessions in lockstep, pinned by digests: any change of a number in the sailing boat fails.

The mission: the Albin Vega with gusts, wind shifts and a current beats up to a waypoint 450 m upwind in
AUTO (tacking on its 60 m lane), runs back dead downwind (gybing) and reaches across, with the sail trim
and the wind direction changed by PARAM_SET on the way; then GUIDED to a heading inside the no-go zone, a
tack on request (DO_AUX_FUNCTION 63), a heading downwind and HOLD. The heading: what
``tools/bench_lockstep.py --boat albin-vega`` times, GUIDED on a heading in a steady wind, where the boat
settles and its steps repeat.

Two digests were recorded from each session: the sha256 of its tlog (what a ground station sees, bytes
and stamps), and the sha256 of the sailing model's state (every field, as the bytes of its float64) read
once per simulated second, which catches a difference too small to show in the telemetry's float32s. A
change meant to move the numbers re-records them, with the reason in its commit message.
"""

from __future__ import annotations

import dataclasses
import hashlib
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as M

from mavsail import geo
from mavsail.model.wind import Wind
from mavsail.testing import Lockstep

HOME = (59.0, 10.0)
AUTO, GUIDED, HOLD = 10, 15, 4
STATE_FIELDS = ("t_s", "north_m", "east_m", "heading_cw_deg", "yaw_rate_cw_deg_s", "rudder_left_deg",
                "boom_deg", "speed_through_water_m_s", "leeway_deg", "sog_m_s", "cog_cw_deg", "heel_deg",
                "roll_deg", "aws_m_s", "awa_deg", "tws_m_s", "twd_from_deg", "twa_deg", "polar_speed_m_s",
                "sail_efficiency")
_pack_state = struct.Struct(f"<{len(STATE_FIELDS)}d").pack
Script = list[tuple[float, Callable[[Lockstep], Any] | None]]


def _mode(lock: Lockstep, number: int) -> None:
    lock.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)


def _param(lock: Lockstep, name: str, value: float) -> None:
    lock.mav.param_set_send(1, 1, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)


def _play(lock: Lockstep, script: Script) -> str:
    """Run ``script`` (at each time, an action); return the digest of the model's state once a second."""
    state = hashlib.sha256()
    for at_s, action in script:
        while lock.now_s < at_s:
            lock.run_until(lock.now_s + 1.0)
            st = lock.vehicle._core.physics.state
            state.update(_pack_state(*(getattr(st, name) for name in STATE_FIELDS)))
        if action is not None:
            action(lock)
    return state.hexdigest()


def _digests(lock: Lockstep, tlog: Path, script: Script) -> tuple[str, str, list[Any]]:
    with lock:
        state_sha256 = _play(lock, script)
    return hashlib.sha256(tlog.read_bytes()).hexdigest(), state_sha256, [m for _, m in lock.received]


def test_a_seeded_sailing_mission_gives_the_recorded_numbers_bit_for_bit(tmp_path: Path) -> None:
    plane = geo.LocalTangentPlane(*HOME)
    # upwind (the wind is from the north), dead downwind back, a reach
    mission = [plane.to_lat_lon(n, e) for n, e in ((450.0, 30.0), (0.0, 0.0), (0.0, 300.0))]
    params = {"SIM_WIND_TURB": 1.0, "SIM_WIND_TC": 5.0, "SIM_CURRENT_SPD": 0.25, "SIM_CURRENT_DIR": 100.0}
    config = Lockstep(seed=11, boat="albin-vega", home=HOME, params=params).config
    # the wind's slow shifts are not a parameter: they come with the boat's configuration
    config = dataclasses.replace(config, sail=dataclasses.replace(
        config.sail, wind=Wind(shift_std_deg=4.0, shift_tau_s=60.0)))
    script: Script = [
        (0.0, lambda lock: (lock.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1), _mode(lock, AUTO))),
        (240.0, lambda lock: _param(lock, "SAIL_ANGLE_IDEAL", 20.0)),
        (400.0, lambda lock: _param(lock, "SIM_WIND_DIR", 15.0)),
        (600.0, lambda lock: (_mode(lock, GUIDED), lock.command(M.MAV_CMD_CONDITION_YAW, 30, 0, 0, 0))),
        (660.0, lambda lock: lock.command(M.MAV_CMD_DO_AUX_FUNCTION, 63, 2)),
        (720.0, lambda lock: lock.command(M.MAV_CMD_CONDITION_YAW, 200, 0, 0, 0)),
        (780.0, lambda lock: _mode(lock, HOLD)),
        (840.0, None),
    ]
    tlog = tmp_path / "mission.tlog"
    tlog_sha256, state_sha256, received = _digests(Lockstep(config, mission=mission, tlog=tlog), tlog, script)
    texts = [m.text for m in received if m.get_type() == "STATUSTEXT"]
    reached = sorted({m.seq for m in received if m.get_type() == "MISSION_ITEM_REACHED"})
    # the session sailed what it says, so the digests cover tacks, gybes and the no-go helm
    assert reached == [1, 2], reached
    assert texts.count("Sailboat: Tacking") >= 5 and texts.count("Sailboat: Gybing") >= 2, texts
    assert "Sailboat: no-go heading, sailing close-hauled" in texts and "Mode HOLD" in texts, texts
    echoes = [m for m in received if m.get_type() == "PARAM_VALUE" and m.param_id == "SIM_WIND_DIR"]
    assert echoes and echoes[-1].param_value == 15.0
    assert (tlog_sha256, state_sha256) == (
        "bea022cbf7ef9d03e6fb4b19efdbb48d699ce2145e9dde2aeeb3fe059f9ee676",
        "299a940f1dfa0129bce4328ea35c7905c971594657467547ffdad40fc56b67f0")


def test_the_benchmarks_sailing_heading_gives_the_recorded_numbers_bit_for_bit(tmp_path: Path) -> None:
    script: Script = [
        (0.0, lambda lock: (_mode(lock, GUIDED), lock.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1),
                            lock.command(M.MAV_CMD_CONDITION_YAW, 135, 0, 0, 0))),
        (180.0, None),
    ]
    tlog = tmp_path / "heading.tlog"
    tlog_sha256, state_sha256, received = _digests(Lockstep(seed=0, boat="albin-vega", tlog=tlog), tlog,
                                                   script)
    hud = [m for m in received if m.get_type() == "VFR_HUD"]
    assert abs(hud[-1].heading - 135) <= 1 and hud[-1].groundspeed > 2.0, hud[-1]  # settled, sailing
    assert (tlog_sha256, state_sha256) == (
        "f93e81730624af282f8c07f71addda4761df39cf64509037c38c13ccd1818c35",
        "4b916c46e4976f9ea43fcefa1c44f33fead9af59b0531c21c730fd9034aa6520")
