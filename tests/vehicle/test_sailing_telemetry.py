"""What ground stations see of a sailing boat (lockstep): WIND, heel, ground track, the mainsail, the tack's
bearing, and the sailing parameters (only a sailing boat has them; they act live)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from mavsail.angles import wrap_180
from mavsail.model.boats import load_boat_text
from mavsail.model.sailing import KN_M_S
from mavsail.vehicle import PARAMS, VehicleConfig
from mavsail.vehicle.config import SailConfig
from mavsail.vehicle.harness import lockstep
from mavsail.vehicle.sail_params import SAILING_TABLE

ROOT = Path(__file__).resolve().parents[2]
PRESET = load_boat_text((ROOT / "mavsail" / "boats" / "albin-vega.toml").read_text(encoding="utf-8"), "vega")


def sailing(heading_cw_deg: float = 60.0, **boot: float):
    return lockstep(VehicleConfig(seed=5, sail=SailConfig(PRESET, boot_params=boot),
                                  home_heading_cw_deg=heading_cw_deg))


def collect(gcs, seconds: float) -> dict[str, list]:
    seen: dict[str, list] = {}
    gcs.run_for(seconds, lambda t, m: seen.setdefault(m.get_type(), []).append(m))
    return seen


def test_wind_is_the_true_wind_it_comes_from_and_wind_cov_its_velocity():
    vehicle, gcs = sailing(SIM_WIND_DIR=30.0)
    seen = collect(gcs, 5.0)
    wind = seen["WIND"][-1]
    assert wind.direction == pytest.approx(30.0) and wind.speed == pytest.approx(12 * KN_M_S, rel=1e-3)
    cov = seen["WIND_COV"][-1]  # towards 210: south-west
    assert cov.wind_x == pytest.approx(-12 * KN_M_S * math.cos(math.radians(30)), rel=1e-3)
    assert cov.wind_y == pytest.approx(-12 * KN_M_S * math.sin(math.radians(30)), rel=1e-3)
    gcs.send(M.MAVLink_param_set_message(1, 1, b"SIM_WIND_DIR", 300.0, M.MAV_PARAM_TYPE_REAL32))
    assert collect(gcs, 2.0)["WIND"][-1].direction == pytest.approx(300.0)  # live


def test_heel_is_roll_the_sheet_is_servo4_and_the_track_differs_from_the_heading():
    vehicle, gcs = sailing(60.0, SIM_CURRENT_SPD=KN_M_S, SIM_CURRENT_DIR=150.0)
    seen = collect(gcs, 60.0)
    att = seen["ATTITUDE"][-1]
    assert math.degrees(att.roll) > 2.0  # the wind over the port side: heeled to starboard
    servo = seen["SERVO_OUTPUT_RAW"][-1]
    assert 1000 < servo.servo4_raw < 1500  # sheeted in to about |AWA| - 25 on a close reach
    gps = seen["GPS_RAW_INT"][-1]
    hud = seen["VFR_HUD"][-1]
    assert abs(wrap_180(gps.cog / 100.0 - hud.heading)) > 5.0  # the current sets the boat off its heading
    pos = seen["GLOBAL_POSITION_INT"][-1]
    track = math.degrees(math.atan2(pos.vy, pos.vx)) % 360.0
    assert abs(wrap_180(track - gps.cog / 100.0)) < 2.0
    assert hud.groundspeed == pytest.approx(math.hypot(pos.vx, pos.vy) / 100.0, abs=0.05)
    assert hud.airspeed == pytest.approx(vehicle.speed_m_s, abs=0.05)  # through the water


def test_nav_controller_output_shows_the_tack_beside_the_waypoint():
    vehicle, gcs = sailing(55.0)
    lat, lon = vehicle.plane.to_lat_lon(600.0, 0.0)
    items = [(vehicle.home_lat_deg, vehicle.home_lon_deg), (lat, lon)]
    gcs.send(M.MAVLink_mission_count_message(1, 1, 2, 0))
    for seq, (la, lo) in enumerate(items):
        gcs.send(M.MAVLink_mission_item_int_message(1, 1, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                    M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                                                    int(la * 1e7), int(lo * 1e7), 0, 0))
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 10)
    nav = collect(gcs, 20.0)["NAV_CONTROLLER_OUTPUT"][-1]
    assert abs(wrap_180(nav.target_bearing)) < 10.0  # the waypoint: dead upwind
    assert abs(abs(wrap_180(nav.nav_bearing)) - 45.0) < 2.0  # the tack: close-hauled


def test_only_a_sailing_boat_has_the_sailing_parameters():
    paper, paper_gcs = lockstep(VehicleConfig(seed=5))
    names = {spec.name for spec in PARAMS}
    assert not any(n.startswith(("SAIL_", "SIM_")) for n in names)
    assert "SAIL_NO_GO_ANGLE" not in paper.param_values()
    vehicle, gcs = sailing()
    values = vehicle.param_values()
    assert values["SAIL_NO_GO_ANGLE"] == 45.0
    # ArduPilot's default in the table; the Albin Vega boots with its preset's own lane (its [params])
    assert SAILING_TABLE.by_name["SAIL_XTRACK_MAX"].default == 10.0 and values["SAIL_XTRACK_MAX"] == 60.0
    assert values["SAIL_ANGLE_IDEAL"] == 25.0 and values["SAIL_HEEL_MAX"] == 15.0
    assert values["SAIL_ENABLE"] == 1
    out = gcs.send(M.MAVLink_param_set_message(1, 1, b"SAIL_NO_GO_ANGLE", 120.0, M.MAV_PARAM_TYPE_REAL32))
    assert [m.param_value for m in out if m.get_type() == "PARAM_VALUE"] == [45.0]  # refused, kept
    assert len(vehicle.param_values()) == len(PARAMS) + 14


def test_do_set_servo_may_not_move_the_mainsail():
    vehicle, gcs = sailing()
    out = gcs.command_long(M.MAV_CMD_DO_SET_SERVO, 4, 1900)
    assert [m.result for m in out if m.get_type() == "COMMAND_ACK"] == [M.MAV_RESULT_FAILED]


def test_the_wind_streams_are_a_sailing_boats_own():
    paper, paper_gcs = lockstep(VehicleConfig(seed=5))
    assert not paper.streams.is_streamable(M.MAVLINK_MSG_ID_WIND)
    out = paper_gcs.command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_WIND, 100_000)
    assert [m.result for m in out if m.get_type() == "COMMAND_ACK"] != [M.MAV_RESULT_ACCEPTED]
    vehicle, gcs = sailing()
    out = gcs.command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_WIND, 100_000)  # 10 Hz
    assert [m.result for m in out if m.get_type() == "COMMAND_ACK"] == [M.MAV_RESULT_ACCEPTED]
    assert len(collect(gcs, 2.0)["WIND"]) >= 19


def test_a_wind_stream_set_back_to_its_default_goes_back_to_the_sailing_boats_rate():
    vehicle, gcs = sailing()
    default_s = vehicle.streams.interval_s(M.MAVLINK_MSG_ID_WIND)
    gcs.command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_WIND, 100_000)
    assert vehicle.streams.interval_s(M.MAVLINK_MSG_ID_WIND) == 0.1
    out = gcs.command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_WIND, 0)  # 0: the default
    assert [m.result for m in out if m.get_type() == "COMMAND_ACK"] == [M.MAV_RESULT_ACCEPTED]
    assert vehicle.streams.interval_s(M.MAVLINK_MSG_ID_WIND) == default_s
    assert vehicle.counters["handler_errors"] == 0
