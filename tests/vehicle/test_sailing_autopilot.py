"""The sailing boat's autopilot, in lockstep: upwind and downwind legs in AUTO, shifts, current, irons.

Each run boots the Albin Vega preset on a close reach (55 degrees off the wind), lets it build speed for
60 s in MANUAL (rudder at trim, sail trimmed), then sails a 600 m leg from where it is in AUTO. The VMG is
the leg's length over the time from AUTO to MISSION_ITEM_REACHED. The runs use the preset's own parameter
defaults (its SAIL_XTRACK_MAX of 60 m, mavsail/boats/albin-vega.toml says why); ArduPilot's 10 m is sailed
too, set as a user would, for the track and the arrival.

"Never inside SAIL_NO_GO_ANGLE except while tacking", sampled every 0.1 s (docs/sailing.md, *Acceptance
tests*, defines it in the same words):

- a tack runs from the helm's start ("Sailboat: Tacking") through its completion, ArduPilot's: within
  10 degrees of the new tack's heading, until the heading leaves the no-go zone on the new tack. From the
  completion to that exit the boat may only bear away (its angle off the wind never shrinks) and must be
  out within TACK_EXIT_S;
- a header (the true wind's direction changes so that the heading is inside the zone) is no fault of the
  helm: from the shift the boat must bear away, out of the zone within SHIFT_REACTION_S;
- at every other sample the heading is at least SAIL_NO_GO_ANGLE off the wind: no tolerance.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from mavsail.angles import wrap_180
from mavsail.model.boats import load_boat_text
from mavsail.model.sailing import KN_M_S
from mavsail.model.wind import Wind
from mavsail.vehicle import Vehicle, VehicleConfig
from mavsail.vehicle.config import SailConfig
from mavsail.vehicle.harness import lockstep

ROOT = Path(__file__).resolve().parents[2]
PRESET = load_boat_text((ROOT / "mavsail" / "boats" / "albin-vega.toml").read_text(encoding="utf-8"),
                        "albin-vega.toml")
TWS_M_S = 12.0 * KN_M_S
LEG_M = 600.0
AUTO = 10
NO_GO_DEG = 45.0  # SAIL_NO_GO_ANGLE's default
SAMPLE_S = 0.1
#: from a tack's completion (within 10 degrees of the new heading) the boat is out of the no-go zone within
#: this: the last few degrees of the turn, slow as the boat has lost half its speed in the tack
TACK_EXIT_S = 8.0
#: from a header the boat is out of the no-go zone within this (a 20-degree header: about 4 s)
SHIFT_REACTION_S = 8.0
#: a change of the wind's direction between two samples larger than this is a shift
SHIFT_DETECT_DEG = 0.5


def boat(heading_cw_deg: float, wind: Wind | None = None, **boot: float):
    sail = SailConfig(PRESET, wind=wind, boot_params=boot)
    return lockstep(VehicleConfig(seed=3, sail=sail, home_heading_cw_deg=heading_cw_deg))


def upload(gcs, points_ne) -> None:
    vehicle = gcs.vehicle
    latlons = [(vehicle.home_lat_deg, vehicle.home_lon_deg)] + [vehicle.plane.to_lat_lon(n, e)
                                                               for n, e in points_ne]
    gcs.send(M.MAVLink_mission_count_message(1, 1, len(latlons), 0))
    out = []
    for seq, (lat, lon) in enumerate(latlons):
        out = gcs.send(M.MAVLink_mission_item_int_message(
            1, 1, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
            int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0))
    assert any(m.get_type() == "MISSION_ACK" and m.type == M.MAV_MISSION_ACCEPTED for m in out)


class Run:
    """One leg sailed in AUTO, sampled every SAMPLE_S."""

    def __init__(self, vehicle: Vehicle, start_ne, end_ne) -> None:
        self.vehicle = vehicle
        self.start_ne = start_ne
        self.bearing_deg = math.degrees(math.atan2(end_ne[1] - start_ne[1], end_ne[0] - start_ne[0]))
        self.texts: list[str] = []
        self.reached_s: float | None = None
        self.samples: list[tuple[float, float, float, bool, float]] = []  # t, xtrack, off-wind, tacking, twd

    def on_message(self, t_s: float, msg) -> None:
        if msg.get_type() == "STATUSTEXT":
            self.texts.append(msg.text)
        elif msg.get_type() == "MISSION_ITEM_REACHED" and msg.seq == 1 and self.reached_s is None:
            self.reached_s = t_s

    def sample(self) -> None:
        v = self.vehicle
        n, e = v.position_ne_m
        b = math.radians(self.bearing_deg)
        xtrack = -(n - self.start_ne[0]) * math.sin(b) + (e - self.start_ne[1]) * math.cos(b)
        twd, _ = v.sailor.water_wind()
        if self.reached_s is not None:
            return  # the mission is over (HOLD)
        off = abs(wrap_180(twd - v.heading_cw_deg))
        self.samples.append((v.time_s, xtrack, off, v.sailor.helm.tacking, twd))


def no_go_phases(run: Run, no_go_deg: float = NO_GO_DEG) -> dict:
    """Walk the samples through the phases of the module docstring; what each phase measured."""
    phase, since_s, last_off, last_twd = "sailing", 0.0, None, None
    out: dict = {"sailing_min_off_deg": math.inf, "tack_exit_s": [], "shift_reaction_s": [],
                 "turned_back": []}
    for t, _, off, tacking, twd in run.samples:
        headed = last_twd is not None and abs(wrap_180(twd - last_twd)) > SHIFT_DETECT_DEG
        if tacking:
            phase = "tacking"
        elif phase == "tacking":
            phase, since_s = "tack done", t
        elif headed and off < no_go_deg:
            phase, since_s = "headed", t
        if phase in ("tack done", "headed"):
            if off >= no_go_deg:
                out["tack_exit_s" if phase == "tack done" else "shift_reaction_s"].append(t - since_s)
                phase = "sailing"
            elif last_off is not None and off < last_off and not headed:
                out["turned_back"].append((t, phase, off))
        if phase == "sailing":
            out["sailing_min_off_deg"] = min(out["sailing_min_off_deg"], off)
        last_off, last_twd = off, twd
    return out


def sail_leg(heading_cw_deg: float, leg_cw_deg: float, wind: Wind | None = None, limit_s: float = 1200.0,
             **boot: float) -> Run:
    vehicle, gcs = boat(heading_cw_deg, wind, **boot)
    gcs.run_for(60.0)
    n0, e0 = vehicle.position_ne_m
    end = (n0 + LEG_M * math.cos(math.radians(leg_cw_deg)), e0 + LEG_M * math.sin(math.radians(leg_cw_deg)))
    upload(gcs, [end])
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, AUTO)
    run = Run(vehicle, (n0, e0), end)
    run.t0_s = vehicle.time_s
    while run.reached_s is None and vehicle.time_s < run.t0_s + limit_s:
        gcs.run_for(SAMPLE_S, run.on_message)
        run.sample()
    return run


def check_no_go(run: Run) -> dict:
    phases = no_go_phases(run)
    assert phases["sailing_min_off_deg"] >= NO_GO_DEG, phases  # strictly: not a hundredth inside
    assert phases["turned_back"] == [], phases  # out of a tack or a header it only bears away
    assert all(s <= TACK_EXIT_S for s in phases["tack_exit_s"]), phases
    assert all(s <= SHIFT_REACTION_S for s in phases["shift_reaction_s"]), phases
    return phases


def check_upwind(run: Run, xtrack_max_m: float, vmg: bool = True) -> dict:
    assert run.reached_s is not None, "the waypoint was never reached"
    tacks = run.texts.count("Sailboat: Tacking")
    assert tacks >= 2
    phases = check_no_go(run)
    assert len(phases["tack_exit_s"]) >= tacks - 1  # the last tack may be the mark's (reached in the turn)
    assert max(abs(x) for _, x, _, _, _ in run.samples) <= xtrack_max_m + 5.0
    if vmg:
        best_kn = PRESET.polar.best_vmg_upwind(12.0)[1]
        vmg_kn = LEG_M / (run.reached_s - run.t0_s) / KN_M_S
        assert vmg_kn >= 0.85 * best_kn, (vmg_kn, best_kn)
    return phases


XTRACK_MAX_M = PRESET.params["SAIL_XTRACK_MAX"]


def test_the_preset_beats_in_its_own_lane_not_arduPilots_default():
    assert XTRACK_MAX_M == 60.0  # the preset's default; the table's (ArduPilot's) is 10
    vehicle, _ = boat(55.0)
    assert vehicle.param_values()["SAIL_XTRACK_MAX"] == XTRACK_MAX_M


def test_upwind_leg_in_auto_tacks_within_the_track_and_reaches_the_mark():
    run = sail_leg(55.0, 0.0)
    check_upwind(run, XTRACK_MAX_M)


def test_upwind_leg_in_arduPilots_default_lane_tacks_within_it():
    run = sail_leg(55.0, 0.0, SAIL_XTRACK_MAX=10.0)  # the user's value wins over the preset's
    check_upwind(run, 10.0, vmg=False)
    assert run.texts.count("Sailboat: Tacking") >= 15


@pytest.mark.parametrize("shift_deg, shift_s", [(20.0, 240.0), (-20.0, 270.0)])
def test_upwind_leg_with_a_20_degree_shift_halfway(shift_deg, shift_s):
    # the leg takes ~360 s from t = 60: the shift to the right at 240 s lifts the boat (it is on starboard
    # tack), the one to the left at 270 s heads it, mid-board on starboard tack
    wind = Wind(schedule=((shift_s, shift_deg % 360.0, TWS_M_S),))
    run = sail_leg(55.0, 0.0, wind)
    phases = check_upwind(run, XTRACK_MAX_M)
    if shift_deg < 0.0:
        assert len(phases["shift_reaction_s"]) == 1, phases  # a header, and the boat bore away from it


def test_upwind_leg_in_a_one_knot_cross_current():
    run = sail_leg(55.0, 0.0, SIM_CURRENT_SPD=KN_M_S, SIM_CURRENT_DIR=90.0)
    check_upwind(run, XTRACK_MAX_M)


def test_downwind_leg_gybes_at_the_polar_run_angle():
    run = sail_leg(150.0, 180.0)
    assert run.reached_s is not None
    assert run.texts.count("Sailboat: Gybing") >= 1
    best_kn = PRESET.polar.best_vmg_downwind(12.0)[1]
    vmg_kn = LEG_M / (run.reached_s - run.t0_s) / KN_M_S
    assert vmg_kn >= 0.85 * best_kn, (vmg_kn, best_kn)
    assert max(abs(x) for _, x, _, _, _ in run.samples) <= XTRACK_MAX_M + 5.0


def test_pointed_into_the_wind_it_loses_way_and_the_autopilot_bears_away():
    vehicle, gcs = boat(0.0)  # head to wind, at rest: MANUAL, the rudder at trim
    gcs.run_for(30.0)
    assert vehicle.speed_m_s <= 0.05  # in irons: no way on (it drifts astern)
    upload(gcs, [(600.0, 0.0)])
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, AUTO)
    start_s = vehicle.time_s
    twd, _ = vehicle.sailor.water_wind()
    while not (vehicle.speed_m_s > 2.0 and abs(wrap_180(twd - vehicle.heading_cw_deg)) >= 44.0):
        assert vehicle.time_s < start_s + 120.0, "still in irons"
        gcs.run_for(1.0)
    assert vehicle.position_ne_m[0] > -20.0  # it drifted astern only while in irons


def test_a_heading_inside_the_no_go_zone_sails_close_hauled_and_says_so_once():
    vehicle, gcs = boat(60.0)
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 15)  # GUIDED
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    texts = []
    gcs.command_long(M.MAV_CMD_CONDITION_YAW, 10.0, 0, 0, 0)  # 10 degrees: 10 off the wind
    gcs.run_for(60.0, lambda t, m: texts.append(m.text) if m.get_type() == "STATUSTEXT" else None)
    assert abs(vehicle.heading_cw_deg - 45.0) < 3.0
    assert texts.count("Sailboat: no-go heading, sailing close-hauled") == 1


def test_aux_function_63_tacks_on_request():
    vehicle, gcs = boat(300.0)  # starboard tack, close-hauled-ish
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 15)
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    gcs.run_for(40.0)
    texts = []
    out = gcs.command_long(M.MAV_CMD_DO_AUX_FUNCTION, 63, 2)
    assert [m.result for m in out if m.get_type() == "COMMAND_ACK"] == [M.MAV_RESULT_ACCEPTED]
    gcs.run_for(20.0, lambda t, m: texts.append(m.text) if m.get_type() == "STATUSTEXT" else None)
    assert "Sailboat: Tacking" in texts
    assert abs(wrap_180(vehicle.heading_cw_deg - 60.0)) < 5.0  # on port tack: 300 mirrored in the wind
    bad = gcs.command_long(M.MAV_CMD_DO_AUX_FUNCTION, 7, 2)  # not a function this boat has
    assert [m.result for m in bad if m.get_type() == "COMMAND_ACK"] == [M.MAV_RESULT_DENIED]


def test_disarmed_in_guided_a_sailing_boat_still_steers_and_sails():
    vehicle, gcs = boat(90.0)
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 15)
    gcs.run_for(60.0)
    assert not vehicle.armed
    assert vehicle.speed_m_s > 2.0
    assert abs(wrap_180(vehicle.heading_cw_deg - 90.0)) < 3.0


def test_loiter_keeps_the_boat_near_its_point_sailing_never_in_irons():
    vehicle, gcs = boat(90.0)
    gcs.run_for(40.0)  # MANUAL, disarmed: up to speed on a beam reach
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 5)  # LOITER: a 20 m circle (LOIT_RADIUS)
    texts: list[str] = []
    centre = vehicle.navigator.target_ne
    worst_m = slow_s = worst_slow_s = 0.0
    for _ in range(600):  # 300 s: the circle crosses the wind a dozen times
        gcs.run_for(0.5, lambda t, m: texts.append(m.text) if m.get_type() == "STATUSTEXT" else None)
        n, e = vehicle.position_ne_m
        worst_m = max(worst_m, math.hypot(n - centre[0], e - centre[1]))
        slow_s = slow_s + 0.5 if vehicle.speed_m_s < 0.8 else 0.0
        worst_slow_s = max(worst_slow_s, slow_s)
    assert worst_m < 35.0  # near the circle of 20 m
    assert worst_slow_s == 0.0  # always sailing: never lying in irons
    assert texts.count("Sailboat: Tacking") >= 3  # it crosses the wind by tacking
