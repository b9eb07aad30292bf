"""The guidance tick: what the rudder does every 20 ms, and the navigator's 10 Hz updates and events.

Every guidance period the core calls :meth:`Pilot.tick`: disarmed, the rudder sits at trim; armed, the
navigator (missions, RTL, LOITER, GUIDED to a place, the fence) updates if due, then the mode gives a heading
set point for the paper's PD rudder law, or None for the pilot's rudder. The pilot also answers the mission
manager's questions about execution (the current item, the mission state, whether AUTO runs it).
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any

from mavsail.vehicle import params as params_mod
from mavsail.vehicle.core import BoatCore, Steer
from mavsail.vehicle.modes import ROVER_MODE_NUMBERS
from mavsail.vehicle.modeswitch import Modes
from mavsail.vehicle.navigation import Pose

if TYPE_CHECKING:
    from mavsail.vehicle.sailor import Sailor

log = logging.getLogger("mavsail.vehicle")

#: the navigator runs on every this many guidance ticks (10 Hz), and at once after a command, a mode change
#: or a list upload; the modes refresh their set point from its last output at the full 50 Hz
NAVIGATOR_EVERY_TICKS = 5
_GUIDED = ROVER_MODE_NUMBERS["GUIDED"]
#: no control law, the rudder at trim (disarmed), at every tick until the boat is armed (a paper boat)
_RUDDER_AT_TRIM: Steer = (None, 0.0, True)
_RUDDER_AT_TRIM_TRIMMING: Steer = (None, 0.0, False)  # a sailing boat trims its sail at every tick
_NAV_PARAM_NAMES = frozenset({"WP_RADIUS", "LOIT_RADIUS", "MIS_DONE_BEHAVE", "FENCE_ENABLE", "FENCE_ACTION"})


class Pilot:
    """Runs guidance and the navigator for ``core``; mode requests of a mission go through ``modes``."""

    def __init__(self, core: BoatCore, modes: Modes) -> None:
        self.core = core
        self.modes = modes
        self._nav_key: tuple[str, int] | None = None
        #: a sailing boat's sail trim and helm (set by the vehicle); None on the paper's boat
        self.sailor: Sailor | None = None
        core.param_listeners.append(self._on_param)
        mission = core.mission
        mission.on_set_current = self.set_current
        mission.mission_state_source = self.mission_state
        mission.mission_mode_source = self.mission_mode

    def _on_param(self, name: str, value: float) -> None:
        core = self.core
        if name in _NAV_PARAM_NAMES:
            core.state.wp_radius_m = core.param("WP_RADIUS")
            core.state.loiter_radius_m = core.param("LOIT_RADIUS")
            core.navigator.set_params(core.nav_params())
        elif name == "SYSID_THISMAV":
            core.mission.sysid = int(value)

    def pose(self) -> Pose:
        """The boat as the navigator sees it."""
        st = self.core.state
        return Pose(st.north_m, st.east_m, st.heading_cw_deg, st.speed_m_s)

    def tick(self, t_s: float) -> Steer:
        """Once per guidance period (``core.state`` refreshed to ``t_s``): run the navigator if due, then ask
        the mode for a set point or rudder; return what to steer by and whether the ticks after it would
        return the same and do nothing else until the boat is told something (:meth:`BoatCore.advance`)."""
        core = self.core
        sailor = self.sailor
        if sailor is not None:
            sailor.trim()  # armed or not, as ArduPilot's sailboat trims its sail
        # disarmed, the rudder sits at trim; a disarmed sailing boat in GUIDED still steers and sails, as
        # ArduPilot's sailboat SITL does
        if not core.armed and (sailor is None or core.mode.number != _GUIDED):
            core.nav_ticks_left = 0  # armed again: the navigator runs on the first tick
            return _RUDDER_AT_TRIM if sailor is None else _RUDDER_AT_TRIM_TRIMMING
        nav = core.navigator
        changed = nav.sync(core.mission)
        navigating = nav.has_work
        if navigating:
            self._navigate(t_s, changed)
        else:  # nothing to steer, check or report: no update (HOLD, MANUAL, GUIDED by heading)
            core.nav_ticks_left = 0
        mode = core.mode
        sp = mode.setpoint_wfn_deg(t_s)
        if sp is None:
            return None, core.manual_rudder_at(t_s), False  # the override lapses in time
        if sailor is not None:
            return sailor.steer(t_s, sp), 0.0, False
        # the navigator idle and the mode steady: the next ticks sync nothing new (the lists change only
        # when the boat is told something) and give this set point again
        return sp, 0.0, not navigating and mode.steady

    def _navigate(self, t_s: float, changed: bool) -> None:
        """One navigator update (missions, RTL, LOITER, GUIDED to a place, the fence) and its events.

        Every NAVIGATOR_EVERY_TICKS ticks (10 Hz: the legs, circles and fence change slowly next to the 50 Hz
        heading loop), and at once when what it steers changed (``changed``: a list or home was reloaded; a
        new activity or item).
        """
        core = self.core
        nav = core.navigator
        core.nav_ticks_left -= 1
        if core.nav_ticks_left > 0 and not changed and self._nav_key == (nav.activity, nav.current_seq):
            return
        core.nav_ticks_left = NAVIGATOR_EVERY_TICKS
        out = nav.update(t_s, self.pose())
        self._nav_key = (nav.activity, nav.current_seq)
        self._apply(out, t_s)

    def _apply(self, out: Any, t_s: float) -> None:
        """What one navigator update asks: a speed, servo moves, events to announce, a mode change."""
        core = self.core
        if out.speed_m_s is not None and out.speed_m_s != core.target_speed_m_s:
            if params_mod.PARAM_SPECS["CRUISE_SPEED"].check(out.speed_m_s) is None:
                reason = core.speed_divergence(out.speed_m_s)
                if reason is None:
                    core.set_speed(out.speed_m_s)
                else:
                    log.warning("mission speed %g m/s not applied: %s", out.speed_m_s, reason)
        for channel, pwm in out.servos:  # a mission's DO_SET_SERVO
            core.set_servo(channel, pwm)
        if out.reached or out.current_seq is not None or out.statustexts or out.mode_request is not None:
            for link, msg in core.mission.event_messages(out, core.navigator.mission_state):
                core.outbox.send(msg, link)
            if out.mode_request is not None:
                number = ROVER_MODE_NUMBERS.get(out.mode_request)
                if number is not None and number != core.mode.number:
                    self.modes.change(number, t_s)

    def set_current(self, seq: int) -> bool:
        """Make mission item ``seq`` current (MISSION_SET_CURRENT, DO_SET_MISSION_CURRENT)."""
        core = self.core
        core.navigator.sync(core.mission)  # a list uploaded since the last tick
        core.nav_ticks_left = 0
        return bool(core.navigator.set_current(seq, core.state.t_s, self.pose()))

    def mission_state(self) -> int:
        """The mission's MISSION_STATE_* (the navigator's)."""
        return self.core.navigator.mission_state

    def mission_mode(self) -> int:
        """MISSION_CURRENT.mission_mode: 1 while AUTO runs the mission."""
        return int(self.core.mode.number == ROVER_MODE_NUMBERS["AUTO"])

    def mission_current(self) -> Any:
        """A MISSION_CURRENT for now."""
        return self.core.mission.mission_current_message(self.mission_state())
