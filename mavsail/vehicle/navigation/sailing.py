"""Sailing a course the wind allows: tacks upwind, gybes downwind, the nearest sailable heading otherwise.

Pure logic (floats in, a heading out, no I/O), fed once per guidance tick by the vehicle's sailor. It
behaves as ArduPilot Rover's sailboat does:

- a course within ``SAIL_NO_GO_ANGLE`` of the true wind (plus a 10 degree pad, so the boat does not hunt
  at the edge) is sailed by an *indirect route*: close-hauled, ``no_go`` plus a degree off the wind (so the
  helm's settling stays outside the zone), on the tack the apparent wind gives (wind over starboard:
  starboard tack);
- on an indirect route it tacks when the cross-track error reaches ``SAIL_XTRACK_MAX`` on the tack that
  widens it (less the error's growth over 2.5 s, so that the tack's arc ends near the limit), when the
  target can be laid on the other tack (the next leg is sailable), or on request
  (MAV_CMD_DO_AUX_FUNCTION, ArduPilot's function 63);
- a tack steers the other tack's heading and is done within 10 degrees of it; after 15 s it times out
  ("Sailboat: Tacking timed out"; there is no motor to help, so it carries on to that heading); no new tack
  for 5 s after one;
- downwind the same pattern gybes between the polar's best-VMG run angles, where that angle's VMG beats
  dead downwind (ArduPilot has no downwind rule: this goes beyond it);
- a course with no leg (a heading command, a loiter circle) inside the no-go zone is sailed at the nearest
  close-hauled heading: it never points into the wind, and crosses it only by tacking.

ArduPilot sails close-hauled at exactly ``SAIL_NO_GO_ANGLE`` and leaves the overshoot to its heading
controller; here the target is :data:`CLOSE_HAULED_MARGIN_DEG` outside it and the heading law in
:mod:`mavsail.vehicle.physics` is critically damped, so once a tack has swung the boat out of the zone it
does not swing back in.

Wind angles: ``twd_from_deg`` is where the true wind comes from (compass); a boat on starboard tack has the
wind over its starboard side, heading ``twd - angle``; on port tack ``twd + angle``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from mavsail.angles import wrap_180, wrap_360

#: the pad round the no-go zone inside which a course is still sailed indirectly (ArduPilot's 10 degrees)
NO_GO_PAD_DEG = 10.0
#: close-hauled is this far outside SAIL_NO_GO_ANGLE, so the helm's last fraction of a degree of settling
#: (and the rounding of a heading held to a millionth of a degree) stays outside the no-go zone
CLOSE_HAULED_MARGIN_DEG = 1.0
#: a tack is done when the heading is within this of the new tack's heading
TACK_DONE_DEG = 10.0
#: a tack not done within this is abandoned
TACK_TIMEOUT_S = 15.0
#: no new tack (except on request) for this long after one
TACK_LOCKOUT_S = 5.0
#: an xtrack tack starts this long before the limit at the boat's sideways speed (a tack carries it on)
TACK_LEAD_S = 2.5
#: the run-angle pad: a course within (180 - run angle) + this of dead downwind is sailed by gybing
RUN_PAD_DEG = 5.0

TEXT_TACKING = "Sailboat: Tacking"
TEXT_GYBING = "Sailboat: Gybing"
TEXT_TACK_TIMEOUT = "Sailboat: Tacking timed out"
TEXT_NO_GO = "Sailboat: no-go heading, sailing close-hauled"

STARBOARD = 1
PORT = -1


@dataclass(frozen=True)
class SailParams:
    """The sailing parameters the helm uses (ArduPilot names in brackets)."""

    enabled: bool = True  # [SAIL_ENABLE]
    no_go_deg: float = 45.0  # [SAIL_NO_GO_ANGLE]
    xtrack_max_m: float = 10.0  # [SAIL_XTRACK_MAX], 0 = no limit
    wind_speed_min_m_s: float = 0.0  # [SAIL_WNDSPD_MIN]
    #: the true wind angle of the best downwind VMG (from the polar); 180 = no gybing
    run_angle_deg: float = 180.0


class Course(NamedTuple):
    """What the helm is asked: the course wanted and, on a leg, the bearing to its end and the xtrack (a
    tuple, built every tick: quicker than a frozen dataclass)."""

    desired_cw_deg: float
    target_bearing_cw_deg: float | None = None  # None: no leg (a heading, a circle)
    xtrack_m: float = 0.0  # positive right of the leg
    leg_bearing_cw_deg: float | None = None
    xtrack_rate_m_s: float = 0.0  # how fast the cross-track error grows (over the ground)
    announce: bool = False  # say so when the course points inside the no-go zone (a heading command)


def tack_of(twa_deg: float) -> int:
    """STARBOARD when the wind comes over the starboard side (TWA > 0), else PORT."""
    return STARBOARD if twa_deg > 0.0 else PORT


class SailingHelm:
    """The indirect-route state machine; :meth:`heading` once per tick, its texts read from ``texts``."""

    def __init__(self, params: SailParams | None = None) -> None:
        self.params = params if params is not None else SailParams()
        self.tack = STARBOARD
        self.tacking = False
        self.indirect = False
        self.downwind = False
        self._tack_started_s = -1e9
        self._last_tack_s = -1e9
        self._requested = False
        self._no_go_said = False
        self._mirrored = False
        self.target_cw_deg: float | None = None
        #: (severity is INFO unless said) STATUSTEXTs raised since last read: (is_warning, text)
        self.texts: list[tuple[bool, str]] = []

    def request_tack(self) -> None:
        """Tack (or gybe) at the next tick (the pilot's aux switch)."""
        self._requested = True

    def reset(self) -> None:
        """A new course: forget the indirect route and the no-go notice."""
        self.indirect = False
        self.tacking = False
        self._no_go_said = False
        self._mirrored = False

    def tack_heading(self, twd_from_deg: float, tack: int) -> float:
        """Heading of ``tack`` on the current route: close-hauled upwind, the run angle downwind."""
        p = self.params
        angle_off = p.run_angle_deg if self.downwind else p.no_go_deg + CLOSE_HAULED_MARGIN_DEG
        return wrap_360(twd_from_deg - tack * angle_off)

    def heading(self, t_s: float, course: Course, heading_cw_deg: float, twd_from_deg: float,
                tws_m_s: float) -> float:
        """The heading to steer now for ``course`` with the boat on ``heading_cw_deg`` in the wind."""
        p = self.params
        twa = wrap_180(twd_from_deg - heading_cw_deg)
        if not p.enabled or tws_m_s < p.wind_speed_min_m_s:
            self.reset()
            return course.desired_cw_deg
        if self.tacking:
            return self._continue_tack(t_s, heading_cw_deg)
        desired = course.desired_cw_deg
        if course.target_bearing_cw_deg is None and self._mirrored:
            desired = wrap_360(2.0 * twd_from_deg - desired)
        if self._requested:
            self._requested = False
            self.tack = tack_of(twa)
            self.downwind = abs(twa) > 90.0
            if course.target_bearing_cw_deg is None:
                # no leg: the course itself goes to the other tack, mirrored in the wind (as ACRO's tack)
                self._mirrored = not self._mirrored
                self.downwind = False
                self._begin(t_s, self._nearest_sailable(t_s, wrap_360(2.0 * twd_from_deg - desired),
                                                        twd_from_deg, -twa, quiet=True))
                return self.target_cw_deg if self.target_cw_deg is not None else desired
            return self._start_tack(t_s, twd_from_deg)
        if course.target_bearing_cw_deg is None:
            self.indirect = False
            return self._nearest_sailable(t_s, desired, twd_from_deg, twa, quiet=not course.announce)
        return self._route(t_s, course, twd_from_deg, twa)

    # --- a leg ---------------------------------------------------------------------------------------------
    def _route(self, t_s: float, course: Course, twd: float, twa: float) -> float:
        p = self.params
        bearing = course.target_bearing_cw_deg if course.target_bearing_cw_deg is not None else 0.0
        off_wind = abs(wrap_180(twd - bearing))
        upwind = off_wind <= p.no_go_deg + NO_GO_PAD_DEG
        run_zone = 180.0 - p.run_angle_deg
        downwind = run_zone > 0.0 and off_wind >= 180.0 - run_zone - RUN_PAD_DEG
        if not (upwind or downwind):
            return self._leave_route(t_s, course, twd, twa)
        if not self.indirect or self.downwind != downwind:
            self.indirect = True
            self.downwind = downwind
            self.tack = tack_of(twa)
        here = self.tack_heading(twd, self.tack)
        if self._should_tack(t_s, course, twd, here):
            return self._start_tack(t_s, twd)
        return here

    def _leave_route(self, t_s: float, course: Course, twd: float, twa: float) -> float:
        """The target is sailable directly: go there, tacking first if it lies across the wind."""
        was_indirect = self.indirect
        self.indirect = False
        desired = self._nearest_sailable(t_s, course.desired_cw_deg, twd, twa, quiet=True)
        if was_indirect and tack_of(wrap_180(twd - desired)) != tack_of(twa) and not self.downwind:
            # the new course is on the other tack: that is a tack through the wind
            self._begin(t_s, desired)
        return desired

    def _should_tack(self, t_s: float, course: Course, twd: float, here: float) -> bool:
        """Tack now, from ``here`` (this tack's heading)?"""
        p = self.params
        if t_s - self._last_tack_s < TACK_LOCKOUT_S:
            return False
        other = self.tack_heading(twd, -self.tack)
        bearing = course.target_bearing_cw_deg if course.target_bearing_cw_deg is not None else here
        # the target can be laid on the other tack: its bearing lies beyond that tack's heading
        beyond = wrap_180(bearing - other) * self.tack
        laid = beyond < 0.0 if self.downwind else beyond > 0.0
        if laid:
            return True
        if p.xtrack_max_m <= 0.0 or course.leg_bearing_cw_deg is None:
            return False
        # the tack that widens the error: heading right of the leg with the boat right of it, or left/left
        side = wrap_180(here - course.leg_bearing_cw_deg)
        lead_m = max(0.0, course.xtrack_rate_m_s * math.copysign(1.0, course.xtrack_m)) * TACK_LEAD_S
        return abs(course.xtrack_m) + lead_m >= p.xtrack_max_m and side * course.xtrack_m > 0.0

    # --- tacking -------------------------------------------------------------------------------------------
    def _start_tack(self, t_s: float, twd: float) -> float:
        self.tack = -self.tack
        target = self.tack_heading(twd, self.tack)
        self._begin(t_s, target)
        return target

    def _begin(self, t_s: float, target_cw_deg: float) -> None:
        self.tacking = True
        self.target_cw_deg = target_cw_deg
        self._tack_started_s = t_s
        self.texts.append((False, TEXT_GYBING if self.downwind and self.indirect else TEXT_TACKING))

    def _continue_tack(self, t_s: float, heading_cw_deg: float) -> float:
        target = self.target_cw_deg if self.target_cw_deg is not None else heading_cw_deg
        if abs(wrap_180(target - heading_cw_deg)) <= TACK_DONE_DEG:
            self._end_tack(t_s)
        elif t_s - self._tack_started_s > TACK_TIMEOUT_S:
            self.texts.append((True, TEXT_TACK_TIMEOUT))
            self._end_tack(t_s)
        return target

    def _end_tack(self, t_s: float) -> None:
        self.tacking = False
        self._last_tack_s = t_s

    # --- no leg --------------------------------------------------------------------------------------------
    def _nearest_sailable(self, t_s: float, desired: float, twd: float, twa: float,
                          quiet: bool = False) -> float:
        """``desired``, or the close-hauled heading nearest it when it points inside the no-go zone."""
        no_go = self.params.no_go_deg
        off = wrap_180(twd - desired)  # > 0: the desired heading has the wind over starboard
        if abs(off) >= no_go:
            self._no_go_said = False
            return wrap_360(desired)
        if not quiet and not self._no_go_said:
            self._no_go_said = True
            self.texts.append((False, TEXT_NO_GO))
        side = tack_of(off) if off != 0.0 else tack_of(twa)
        target = wrap_360(twd - side * (no_go + CLOSE_HAULED_MARGIN_DEG))
        if side != tack_of(twa) and abs(twa) < 90.0:
            self._begin(t_s, target)  # to the other tack through the wind: a tack
        self.tack = side
        return target
