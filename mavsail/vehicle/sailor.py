"""The sailing boat's autopilot: the mainsheet from the apparent wind, the helm's tacks, the live wind.

Only a sailing boat (``--boat``) has one. Every guidance tick the pilot asks it to trim the mainsail and to
turn the mode's heading into one the wind allows (:class:`~mavsail.vehicle.navigation.sailing.SailingHelm`).

- Sheet (ArduPilot's): the boom at ``|AWA| - SAIL_ANGLE_IDEAL`` clamped to ``SAIL_ANGLE_MIN..MAX``; above
  ``SAIL_HEEL_MAX`` of heel it is eased by 2 degrees per degree over (the heel controller only eases). In
  HOLD the sail is let right out (ArduPilot relaxes the sails there), so the boat lies and drifts.
- The mainsail is output 4 (ArduPilot's SERVO4_FUNCTION 89): 1000 us sheeted in to SAIL_ANGLE_MIN, 2000 us
  let out to SAIL_ANGLE_MAX.
- The helm sees the true wind over the water (what the sails feel, ground wind less the current).
- MAV_CMD_DO_AUX_FUNCTION with ArduPilot's function 63 (sailboat tack) and the switch high tacks now.
"""

from __future__ import annotations

import functools
import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.angles import wrap_180, wrap_360
from mavsail.model.sailing import KN_M_S
from mavsail.model.wind import wind_over_water
from mavsail.vehicle.core import BoatCore
from mavsail.vehicle.modes import ROVER_MODE_NUMBERS
from mavsail.vehicle.navigation import Activity
from mavsail.vehicle.navigation.sailing import Course, SailingHelm, SailParams
from mavsail.vehicle.physics import SailingPhysics
from mavsail.vehicle.sail_params import WIND_PARAMS

#: ArduPilot's RCx_OPTION / aux function number of "Sailboat Tack"
AUX_SAILBOAT_TACK = 63
#: DO_AUX_FUNCTION param2: the switch's high position
AUX_SWITCH_HIGH = 2
#: the output the mainsail is on (ArduPilot's sailboat SITL: SERVO4_FUNCTION 89)
MAINSAIL_CHANNEL = 4
#: sheet eased per degree of heel above SAIL_HEEL_MAX
HEEL_EASE_DEG_PER_DEG = 2.0
_LEG_ACTIVITIES = (Activity.MISSION, Activity.RTL, Activity.GUIDED)
#: a Course from its six fields in order, without the keyword handling of Course(...): one per tick
_course = functools.partial(tuple.__new__, Course)
_RAD = math.pi / 180.0
_HOLD = ROVER_MODE_NUMBERS["HOLD"]
_GUIDED = ROVER_MODE_NUMBERS["GUIDED"]


class Sailor:
    """Trims the sail and routes the course for the sailing ``core`` (its physics a SailingPhysics)."""

    def __init__(self, core: BoatCore) -> None:
        if not isinstance(core.physics, SailingPhysics):
            raise ValueError("a Sailor needs a sailing boat")
        self.core = core
        self.physics: SailingPhysics = core.physics
        self.helm = SailingHelm(self._helm_params())
        #: the heading the helm steers now (NAV_CONTROLLER_OUTPUT's nav_bearing), None before the first
        self.sailed_cw_deg: float | None = None
        self._course_key: Any = None
        #: the wind field's (direction, speed, current) objects the last water wind was worked out from
        self._water_wind_of: tuple[Any, Any, Any] = (None, None, None)
        self._water_wind = (0.0, 0.0)
        #: (SAIL_ANGLE_MIN, SAIL_ANGLE_MAX in order, SAIL_ANGLE_IDEAL, SAIL_HEEL_MAX): read once a change,
        #: not four times a tick
        self._trim_params = (0.0, 0.0, 0.0, 0.0)
        #: the sheet the mainsail's PWM was last worked out for, and that PWM
        self._pwm_sheet_deg = math.nan
        self._pwm = 0
        self._read_trim_params()
        core.param_listeners.append(self._on_param)

    def _helm_params(self) -> SailParams:
        core = self.core
        tws_kn = core.param("SIM_WIND_SPD") / KN_M_S
        polar = self.physics.preset.polar
        run_deg = 180.0
        if tws_kn > 0.5:
            run_deg, run_vmg = polar.best_vmg_downwind(tws_kn)
            if run_vmg <= polar.speed_kn(180.0, tws_kn) * 1.001:
                run_deg = 180.0  # dead downwind is as good: no gybing
        return SailParams(
            enabled=core.param("SAIL_ENABLE") != 0,
            no_go_deg=core.param("SAIL_NO_GO_ANGLE"),
            xtrack_max_m=core.param("SAIL_XTRACK_MAX"),
            wind_speed_min_m_s=core.param("SAIL_WNDSPD_MIN"),
            run_angle_deg=run_deg,
        )

    def _on_param(self, name: str, value: float) -> None:
        core = self.core
        if name in WIND_PARAMS:
            self.physics.set_wind(core.param("SIM_WIND_DIR"), core.param("SIM_WIND_SPD"))
            self.physics.wind.set_gusts(core.param("SIM_WIND_TURB"), core.param("SIM_WIND_TC"))
            self.physics.set_current(core.param("SIM_CURRENT_DIR"), core.param("SIM_CURRENT_SPD"))
        if name.startswith("SAIL_") or name == "SIM_WIND_SPD":
            self.helm.params = self._helm_params()
            self._read_trim_params()

    # --- the wind -----------------------------------------------------------------------------------------
    def water_wind(self) -> tuple[float, float]:
        """The true wind over the water now: (direction it comes from, speed m/s)."""
        wind = self.physics.wind
        direction, speed, current = wind.direction_from_deg, wind.speed_m_s, wind.current_north_east_m_s
        last = self._water_wind_of
        # a steady wind hands back the very same floats tick after tick: the same inputs, the same answer
        if direction is not last[0] or speed is not last[1] or current is not last[2]:
            self._water_wind_of = (direction, speed, current)
            self._water_wind = wind_over_water(direction, speed, current)
        return self._water_wind

    # --- the sail -----------------------------------------------------------------------------------------
    def _read_trim_params(self) -> None:
        core = self.core
        lo, hi = core.param("SAIL_ANGLE_MIN"), core.param("SAIL_ANGLE_MAX")
        if hi < lo:
            lo, hi = hi, lo
        self._trim_params = (lo, hi, core.param("SAIL_ANGLE_IDEAL"), core.param("SAIL_HEEL_MAX"))
        self._pwm_sheet_deg = math.nan  # never equal: the next trim works out the PWM for the new range

    def trim(self) -> None:
        """Set the mainsheet for the apparent wind now (relaxed in HOLD) and its output's PWM."""
        lo, hi, ideal, heel_max = self._trim_params
        boat = self.physics.boat
        if self.core.mode.number == _HOLD:
            sheet = hi
        else:
            sheet = abs(boat.awa_deg) - ideal
            if heel_max > 0.0:
                heel = boat.heel_deg
                if heel > heel_max:
                    sheet += HEEL_EASE_DEG_PER_DEG * (heel - heel_max)
            # min(hi, max(lo, sheet)) as comparisons (the same choice, NaN and signed zeros alike)
            sheet = sheet if sheet > lo else lo
            sheet = sheet if sheet < hi else hi
        self.physics.sheet_deg = sheet
        if sheet != self._pwm_sheet_deg:  # a settled boat holds its sheet: its PWM is the last one
            self._pwm_sheet_deg = sheet
            out_fraction = 0.0 if hi == lo else (sheet - lo) / (hi - lo)
            self._pwm = int(round(1000 + 1000 * out_fraction))
        self.core.servo_pwm[MAINSAIL_CHANNEL] = self._pwm

    # --- the helm -----------------------------------------------------------------------------------------
    def _course(self, desired_cw_deg: float) -> Course:
        core = self.core
        nav = core.navigator
        mode = core.mode
        if mode.autopilot and nav.activity in _LEG_ACTIVITIES:
            leg = nav.leg_bearing_cw_deg
            if leg is not None:
                out = nav.last_output
                vn, ve = self.physics.ground_velocity_ne_m_s()
                leg_rad = leg * _RAD  # math.radians' product
                rate = -vn * math.sin(leg_rad) + ve * math.cos(leg_rad)
                return _course(
                    (desired_cw_deg, out.target_bearing_deg, out.xtrack_error_m, leg, rate, False))
        return _course((desired_cw_deg, None, 0.0, None, 0.0, mode.number == _GUIDED))

    def steer(self, t_s: float, setpoint_wfn_deg: float) -> float:
        """The set point (paper frame) that sails the mode's ``setpoint_wfn_deg`` in the wind now."""
        core = self.core
        helm = self.helm
        nav = core.navigator
        state = core.state
        course = self._course(wrap_360(-setpoint_wfn_deg))  # the set point's compass heading
        key = (core.mode.number, nav.activity, nav.current_seq, course.target_bearing_cw_deg is None)
        if key != self._course_key:
            self._course_key = key
            helm.reset()
        twd, tws = self.water_wind()
        heading = helm.heading(t_s, course, state.heading_cw_deg, twd, tws)
        if helm.texts:
            for warning, text in helm.texts:
                severity = mavlink.MAV_SEVERITY_WARNING if warning else mavlink.MAV_SEVERITY_INFO
                core.outbox.statustext(severity, text)
            helm.texts.clear()
        self.sailed_cw_deg = heading
        # state.setpoint_for_heading_cw_deg(heading) without its two calls: the heading's paper angle, the
        # short way round from the boat's
        y1 = state.y1_wfn_deg
        return y1 + wrap_180(wrap_360(-heading) - y1)

    # --- commands -----------------------------------------------------------------------------------------
    def aux_function(self, cmd: Any, now_s: float) -> tuple[int, list[Any]]:
        """MAV_CMD_DO_AUX_FUNCTION: function 63 (sailboat tack) with the switch high tacks; others refused."""
        if not (cmd.p1 == AUX_SAILBOAT_TACK and cmd.p2 in (0.0, 1.0, 2.0)):
            return mavlink.MAV_RESULT_DENIED, []
        if cmd.p2 == AUX_SWITCH_HIGH:
            self.helm.request_tack()
            self.core.guide_now()
        return mavlink.MAV_RESULT_ACCEPTED, []
