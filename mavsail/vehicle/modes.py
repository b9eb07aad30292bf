"""The mode table: each mode turns the boat's state into a heading set point or hands over the rudder.

One place computes the heading set point for the current mode: :meth:`Mode.setpoint_wfn_deg`, called by the
vehicle at the guidance rate (50 Hz). A mode returns the set point in the paper's frame (degrees west of
north, *continuous*: a value near the boat's unwrapped ``y1``, so the paper's raw error ``SP - y1`` turns
the way the mode wants), or ``None`` to steer with the pilot's rudder (MANUAL).

Mode numbers are ArduPilot Rover's (``custom_mode`` of HEARTBEAT). MANUAL, HOLD and GUIDED live here; AUTO,
RTL and LOITER (:mod:`mavsail.vehicle.navigation`) join the same registry with :func:`register_mode`
(:mod:`mavsail.vehicle.modeswitch` does it), without touching the vehicle.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, ClassVar

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail import angles, geo

#: ArduPilot Rover's mode numbers (the custom_mode of HEARTBEAT) by name: MANUAL, HOLD, AUTO, GUIDED, ...
ROVER_MODE_NUMBERS: dict[str, int] = {
    entry.name.removeprefix("ROVER_MODE_"): number
    for number, entry in mavlink.enums["ROVER_MODE"].items()
    if not entry.name.endswith("_ENUM_END")
}


class GuidedTarget(enum.StrEnum):
    """What GUIDED steers to (a str, so it reads and compares as its value)."""

    NONE = "none"
    HEADING = "heading"
    RATE = "rate"
    POSITION = "position"


class ModeRefused(ValueError):
    """A mode refuses to be entered (or a mode command is refused); the message says why."""


class BoatState:
    """What a mode may read about the boat, refreshed by the vehicle before each guidance update.

    ``y1_wfn_deg`` is the paper's continuous heading (degrees west of north), ``heading_cw_deg`` the compass
    heading in [0, 360), ``north_m`` / ``east_m`` the position on the tangent plane around the first home.
    """

    __slots__ = (
        "t_s",
        "y1_wfn_deg",
        "rate_wfn_deg_s",
        "heading_cw_deg",
        "north_m",
        "east_m",
        "speed_m_s",
        "home_north_m",
        "home_east_m",
        "wp_radius_m",
        "loiter_radius_m",
        "plane",
    )

    def __init__(self, plane: geo.LocalTangentPlane) -> None:
        self.plane = plane
        self.t_s = 0.0
        self.y1_wfn_deg = 0.0
        self.rate_wfn_deg_s = 0.0
        self.heading_cw_deg = 0.0
        self.north_m = 0.0
        self.east_m = 0.0
        self.speed_m_s = 0.0
        self.home_north_m = 0.0
        self.home_east_m = 0.0
        self.wp_radius_m = 2.0
        self.loiter_radius_m = 20.0

    def setpoint_for_heading_cw_deg(self, heading_cw_deg: float) -> float:
        """Continuous paper-frame set point for a compass heading, the short way round from the boat."""
        return angles.nearest_equivalent_deg(angles.heading_cw_to_y1_wfn_deg(heading_cw_deg), self.y1_wfn_deg)


@dataclass
class NavControllerOutput:
    """What NAV_CONTROLLER_OUTPUT reports: bearings are compass degrees, distances metres."""

    nav_bearing_cw_deg: float = 0.0
    target_bearing_cw_deg: float = 0.0
    wp_dist_m: float = 0.0
    xtrack_error_m: float = 0.0



class Mode:
    """Base of every mode: override :meth:`setpoint_wfn_deg` (and :meth:`enter` to capture state).

    Class attributes give the HEARTBEAT ``base_mode`` bits (``autopilot`` = GUIDED_ENABLED, ``manual_input``,
    ``stabilized``) and whether arming is allowed in the mode.

    ``steady`` is True while :meth:`setpoint_wfn_deg` would return the same set point at every later call,
    doing nothing else a later call reads, until the mode is told something (entered, armed, given a
    target, polled): the guidance ticks of one :meth:`BoatCore.advance` after its first may then be
    skipped. False unless a mode says so.
    """

    number: ClassVar[int] = -1
    name: ClassVar[str] = "?"
    autopilot: ClassVar[bool] = False
    manual_input: ClassVar[bool] = False
    stabilized: ClassVar[bool] = False
    armable: ClassVar[bool] = True
    steady: bool = False

    def __init__(self, state: BoatState) -> None:
        self.state = state
        self._sp_wfn_deg = state.y1_wfn_deg

    def enter(self, now_s: float) -> None:
        """Called when the mode is selected; raise :class:`ModeRefused` to refuse. Default: hold heading."""
        self._sp_wfn_deg = self.state.y1_wfn_deg

    def on_arm(self, now_s: float) -> None:
        """Called when the boat arms in this mode. Default: hold the heading it has."""
        self._sp_wfn_deg = self.state.y1_wfn_deg

    def setpoint_wfn_deg(self, now_s: float) -> float | None:
        """The heading set point (paper frame, continuous) at ``now_s``, or None for the pilot's rudder."""
        return self._sp_wfn_deg

    def poll(self, now_s: float) -> list[tuple[int, str]]:
        """Run the mode's timers; return (severity, text) STATUSTEXTs to send."""
        return []

    def next_deadline(self) -> float:
        """Earliest time at which :meth:`poll` has something to do."""
        return math.inf

    def nav_output(self) -> NavControllerOutput:
        """Bearings and distances for NAV_CONTROLLER_OUTPUT."""
        sp = self.setpoint_wfn_deg(self.state.t_s)
        hdg = self.state.heading_cw_deg if sp is None else angles.y1_wfn_to_heading_cw_deg(sp)
        return NavControllerOutput(hdg, hdg, 0.0, 0.0)


class ManualMode(Mode):
    """MANUAL: the rudder follows RC_CHANNELS_OVERRIDE channel 1 / MANUAL_CONTROL; no control law."""

    number = ROVER_MODE_NUMBERS["MANUAL"]
    name = "MANUAL"
    manual_input = True

    def setpoint_wfn_deg(self, now_s: float) -> float | None:
        return None


class HoldMode(Mode):
    """HOLD: keep the heading the boat had when the mode was entered (a sailing boat cannot stop)."""

    number = ROVER_MODE_NUMBERS["HOLD"]
    name = "HOLD"
    steady = True  # the heading it entered with, until entered again


class GuidedMode(Mode):
    """GUIDED: steer to the heading, yaw rate or position a ground station commands.

    Heading targets from commands (CONDITION_YAW, NAV_SET_YAW_SPEED) persist; streamed targets
    (SET_ATTITUDE_TARGET, SET_POSITION_TARGET_* yaw, yaw rate or velocity) lapse after ``GUID_TIMEOUT``
    without renewal and the boat holds the heading it then has.

    A position target (DO_REPOSITION, SET_POSITION_TARGET_* positions, a guided mission item) is handed to the
    ``navigator`` (:class:`mavsail.vehicle.navigation.Navigator`: sail there on a line, then circle the point,
    a boat cannot stop). Should the navigator drop the target, the boat steers straight at the point until
    it is within ``WP_RADIUS``, then holds the heading it arrived on.
    """

    number = ROVER_MODE_NUMBERS["GUIDED"]
    name = "GUIDED"
    autopilot = True
    stabilized = True

    #: how far a yaw-rate target may lead the boat's heading, degrees (no wind-up when the boat lags)
    RATE_LEAD_LIMIT_DEG: ClassVar[float] = 45.0

    def __init__(self, state: BoatState, navigator: Any) -> None:
        super().__init__(state)
        self.navigator = navigator
        self._clear_targets()
        self.timeout_s = 3.0

    def _stop_navigator(self) -> None:
        if self.navigator.activity == "guided":
            self.navigator.stop()

    def _navigating(self) -> bool:
        return self._position_ne_m is not None and self.navigator.activity == "guided"

    def _clear_targets(self) -> None:
        self._target_wfn_deg: float | None = None
        self._slew_deg_s = 0.0
        self._rate_wfn_deg_s: float | None = None
        self._position_ne_m: tuple[float, float] | None = None
        self._streamed_until_s = math.inf
        self._last_update_s = self.state.t_s

    def enter(self, now_s: float) -> None:
        self._clear_targets()
        self._stop_navigator()
        self._last_update_s = now_s
        self._sp_wfn_deg = self.state.y1_wfn_deg

    def on_arm(self, now_s: float) -> None:
        self._last_update_s = now_s
        if self._target_wfn_deg is None and self._rate_wfn_deg_s is None and self._position_ne_m is None:
            self._sp_wfn_deg = self.state.y1_wfn_deg

    # --- targets -----------------------------------------------------------------------------------------
    @property
    def target_kind(self) -> GuidedTarget:
        """What GUIDED is steering to."""
        if self._position_ne_m is not None:
            return GuidedTarget.POSITION
        if self._rate_wfn_deg_s is not None:
            return GuidedTarget.RATE
        if self._target_wfn_deg is not None:
            return GuidedTarget.HEADING
        return GuidedTarget.NONE

    @property
    def target_heading_cw_deg(self) -> float | None:
        """The compass heading GUIDED is turning to (after the slew), or None."""
        if self._target_wfn_deg is None:
            return None
        return angles.y1_wfn_to_heading_cw_deg(self._target_wfn_deg)

    @property
    def position_target_ne_m(self) -> tuple[float, float] | None:
        """The north/east position GUIDED steers to, or None."""
        return self._position_ne_m

    def set_heading_turn(self, turn_cw_deg: float, slew_deg_s: float, now_s: float, streamed: bool) -> None:
        """Turn ``turn_cw_deg`` (positive clockwise) from the set point at ``slew_deg_s`` (0 = at once)."""
        base = self._sp_wfn_deg
        self._clear_targets()
        self._stop_navigator()
        self._sp_wfn_deg = base
        self._target_wfn_deg = base + angles.rate_cw_to_wfn_deg_s(turn_cw_deg)
        self._slew_deg_s = slew_deg_s
        self._last_update_s = now_s
        if slew_deg_s <= 0.0:
            self._sp_wfn_deg = self._target_wfn_deg
        if streamed:
            self._streamed_until_s = now_s + self.timeout_s

    def turn_to(
        self, heading_cw_deg: float, direction: int, slew_deg_s: float, now_s: float, streamed: bool = False
    ) -> None:
        """Turn to a compass heading: ``direction`` -1 counter-clockwise, 1 clockwise, 0 the short way."""
        current_cw = angles.y1_wfn_to_heading_cw_deg(self._sp_wfn_deg)
        if direction > 0:
            turn = angles.wrap_360(heading_cw_deg - current_cw)
        elif direction < 0:
            turn = -angles.wrap_360(current_cw - heading_cw_deg)
        else:
            turn = angles.wrap_180(heading_cw_deg - current_cw)
        self.set_heading_turn(turn, slew_deg_s, now_s, streamed)

    def set_rate(self, rate_cw_deg_s: float, now_s: float) -> None:
        """Turn at a steady yaw rate (a streamed target: it lapses after GUID_TIMEOUT)."""
        base = self._sp_wfn_deg
        self._clear_targets()
        self._stop_navigator()
        self._sp_wfn_deg = base
        self._rate_wfn_deg_s = angles.rate_cw_to_wfn_deg_s(rate_cw_deg_s)
        self._last_update_s = now_s
        self._streamed_until_s = now_s + self.timeout_s

    def set_position(self, north_m: float, east_m: float, now_s: float) -> None:
        """Steer to a point on the tangent plane; it does not lapse. Raises ValueError for a bad target."""
        if not (math.isfinite(north_m) and math.isfinite(east_m)):
            raise ValueError(f"position target must be finite, got {north_m!r}, {east_m!r}")
        current = self._position_ne_m
        if current is not None and abs(current[0] - north_m) < 0.01 and abs(current[1] - east_m) < 0.01:
            return  # the same target streamed again: keep the leg being sailed
        from mavsail.vehicle.navigation import Pose  # navigator.py imports this module for Mode

        st = self.state
        pose = Pose(st.north_m, st.east_m, st.heading_cw_deg, st.speed_m_s)
        self.navigator.start_guided_ne(now_s, pose, north_m, east_m)  # NavigatorError is a ValueError
        self._clear_targets()
        self._position_ne_m = (north_m, east_m)
        self._last_update_s = now_s

    # --- guidance ------------------------------------------------------------------------------------------
    def setpoint_wfn_deg(self, now_s: float) -> float | None:
        dt = now_s - self._last_update_s
        if dt < 0.0:
            dt = 0.0
        self._last_update_s = now_s
        position = self._position_ne_m
        if position is not None:
            st = self.state
            if self.navigator.activity == "guided":  # _navigating(), at 50 Hz
                heading = self.navigator.last_output.heading_cw_deg
                if heading is not None:
                    self._sp_wfn_deg = st.setpoint_for_heading_cw_deg(heading)
            elif geo.distance_m(st.north_m, st.east_m, *position) <= st.wp_radius_m:
                self._position_ne_m = None
                self._reached = True
                self._sp_wfn_deg = st.y1_wfn_deg
            else:
                n, e = position
                self._sp_wfn_deg = st.setpoint_for_heading_cw_deg(
                    geo.bearing_cw_deg(n - st.north_m, e - st.east_m)
                )
        elif self._rate_wfn_deg_s is not None:
            st = self.state
            sp = self._sp_wfn_deg + self._rate_wfn_deg_s * dt
            lead = self.RATE_LEAD_LIMIT_DEG
            self._sp_wfn_deg = min(max(sp, st.y1_wfn_deg - lead), st.y1_wfn_deg + lead)
        elif self._target_wfn_deg is not None and self._sp_wfn_deg != self._target_wfn_deg:
            gap = self._target_wfn_deg - self._sp_wfn_deg
            step = self._slew_deg_s * dt
            self._sp_wfn_deg = (
                self._target_wfn_deg
                if self._slew_deg_s <= 0.0 or abs(gap) <= step
                else (self._sp_wfn_deg + math.copysign(step, gap))
            )
        return self._sp_wfn_deg

    _reached = False

    @property  # type: ignore[override]
    def steady(self) -> bool:
        """No position or rate target, and a heading target (if any) reached: the set point stays; the time
        of this update is read only by a slew or rate started afresh (each resets it)."""
        return self._position_ne_m is None and self._rate_wfn_deg_s is None and (
            self._target_wfn_deg is None or self._sp_wfn_deg == self._target_wfn_deg
        )

    def poll(self, now_s: float) -> list[tuple[int, str]]:
        if now_s < self._streamed_until_s and not self._reached:  # the usual case, at every deadline
            return []
        texts: list[tuple[int, str]] = []
        if now_s >= self._streamed_until_s:
            self._clear_targets()
            self._sp_wfn_deg = self.state.y1_wfn_deg
            self._last_update_s = now_s
            texts.append((mavlink.MAV_SEVERITY_WARNING, "Guided: target timed out, holding heading"))
        if self._reached:
            self._reached = False
            texts.append((mavlink.MAV_SEVERITY_INFO, "Guided: reached destination, holding heading"))
        return texts

    def next_deadline(self) -> float:
        return self._streamed_until_s

    def nav_output(self) -> NavControllerOutput:
        st = self.state
        if self._navigating():
            out = self.navigator.last_output
            return NavControllerOutput(
                out.nav_bearing_deg, out.target_bearing_deg, out.wp_dist_m, out.xtrack_error_m
            )
        nav = angles.y1_wfn_to_heading_cw_deg(self._sp_wfn_deg)
        if self._position_ne_m is not None:
            n, e = self._position_ne_m
            return NavControllerOutput(
                nav,
                geo.bearing_cw_deg(n - st.north_m, e - st.east_m),
                geo.distance_m(st.north_m, st.east_m, n, e),
                0.0,
            )
        target = self.target_heading_cw_deg
        return NavControllerOutput(nav, nav if target is None else target, 0.0, 0.0)


MODE_CLASSES: dict[int, type[Mode]] = {}


def register_mode(cls: type[Mode]) -> type[Mode]:
    """Add a mode class to the table (usable as a class decorator); a vehicle built afterwards offers it."""
    if cls.number not in ROVER_MODE_NUMBERS.values():
        raise ValueError(f"{cls.__name__}: {cls.number} is not an ArduPilot Rover mode number")
    MODE_CLASSES[cls.number] = cls
    return cls


for _cls in (ManualMode, HoldMode, GuidedMode):
    register_mode(_cls)
