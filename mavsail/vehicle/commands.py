"""Commands: COMMAND_LONG, COMMAND_INT and SET_MODE, each answered by exactly one COMMAND_ACK.

The table :attr:`Commands.table` maps each MAV_CMD to its handler; a command not in it is UNSUPPORTED.
:data:`FIELDS_READ` names the parameters each command reads: NaN or inf in one of them is DENIED, in any
other it is ignored (docs/protocol.md has the same table, and a test holds the two together). A
handler returns the MAV_RESULT and may return messages for the sender's link, sent after the ACK (a
requested message); what it raises for everyone (a STATUSTEXT, a changed parameter) goes through the outbox
and follows. Behaviour where ArduPilot Rover differs:

- CONDITION_YAW is accepted in GUIDED (Rover answers UNSUPPORTED: this boat exists to be steered by
  heading); heading targets are relative to the current set point, so a second relative turn adds to the
  first;
- PREFLIGHT_REBOOT_SHUTDOWN (param1 1 or 3) reboots as SITL does: refused while armed unless forced; the
  shell then swaps in the vehicle's rebooted self.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail import angles
from mavsail.vehicle import params as params_mod
from mavsail.vehicle.arming import ARM_MAGIC_FORCE, REBOOT_MAGIC_FORCE, Arming
from mavsail.vehicle.core import BoatCore, Part, finite, valid_lat_lon
from mavsail.vehicle.mission import GLOBAL_FRAMES
from mavsail.vehicle.modes import ROVER_MODE_NUMBERS
from mavsail.vehicle.modeswitch import Modes
from mavsail.vehicle.outbox import ALL_LINKS, Outgoing, command_ack
from mavsail.vehicle.param_protocol import ParamProtocol
from mavsail.vehicle.pilot import Pilot
from mavsail.vehicle.telemetry import Telemetry
from mavsail.vehicle.yaw_limits import condition_yaw_bad_param, yaw_angle_ok

log = logging.getLogger("mavsail.vehicle")

#: the slowest HEARTBEAT a SET_MESSAGE_INTERVAL may ask for (the MAVLink heartbeat service's 1 Hz)
HEARTBEAT_MAX_INTERVAL_US = 1_000_000

_ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
_DENIED = mavlink.MAV_RESULT_DENIED
_FAILED = mavlink.MAV_RESULT_FAILED
_UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED

#: DO_CHANGE_SPEED param2: leave the speed as it is / back to CRUISE_SPEED
_SPEED_UNCHANGED = -1.0
_SPEED_DEFAULT = -2.0
#: SET_MESSAGE_INTERVAL param2: stop the stream / back to its default
_INTERVAL_OFF = -1
_INTERVAL_DEFAULT = 0
#: PREFLIGHT_REBOOT_SHUTDOWN param1 values that reboot the autopilot (reboot, reboot to the bootloader)
_REBOOT_AUTOPILOT = (1.0, 3.0)

_C = mavlink
#: the parameters (1..7; 5-7 are COMMAND_INT's x, y, z) each command reads, as docs/protocol.md lists them:
#: NaN or inf in one of them is DENIED before the handler runs; a field not listed is ignored whatever it
#: holds, as ArduPilot ignores it (MAVLink fills unused fields with 0 or NaN). A field read only in one
#: form of a command is checked by its handler (DO_SET_HOME's place when param1 is 0).
FIELDS_READ: dict[int, tuple[int, ...]] = {
    _C.MAV_CMD_DO_SET_MODE: (1, 2),
    _C.MAV_CMD_COMPONENT_ARM_DISARM: (1, 2),
    _C.MAV_CMD_CONDITION_YAW: (1, 2, 3, 4),
    _C.MAV_CMD_NAV_SET_YAW_SPEED: (1, 2, 3),
    _C.MAV_CMD_DO_CHANGE_SPEED: (2,),
    _C.MAV_CMD_DO_REPOSITION: (2, 5, 6),
    _C.MAV_CMD_DO_SET_HOME: (1,),
    _C.MAV_CMD_REQUEST_MESSAGE: (1,),
    _C.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: (1,),
    _C.MAV_CMD_SET_MESSAGE_INTERVAL: (1, 2),
    _C.MAV_CMD_GET_MESSAGE_INTERVAL: (1,),
    _C.MAV_CMD_GET_HOME_POSITION: (),
    _C.MAV_CMD_NAV_RETURN_TO_LAUNCH: (),
    _C.MAV_CMD_MISSION_START: (),
    _C.MAV_CMD_DO_SET_MISSION_CURRENT: (1,),
    _C.MAV_CMD_DO_FENCE_ENABLE: (1,),
    _C.MAV_CMD_DO_SET_SERVO: (1, 2),
    _C.MAV_CMD_DO_SET_SAFETY_SWITCH_STATE: (1,),
    _C.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: (1, 2, 3, 4),
    _C.MAV_CMD_DO_AUX_FUNCTION: (1, 2),  # a sailing boat's only (its sailor adds the handler)
}


class Command:
    """A COMMAND_LONG or COMMAND_INT with its parameters in one shape (``p5``/``p6`` degrees when global)."""

    __slots__ = ("p1", "p2", "p3", "p4", "p5", "p6", "p7", "is_int", "frame", "link")

    def __init__(self, msg: Any, link: int) -> None:
        self.p1, self.p2, self.p3, self.p4 = (
            float(msg.param1),
            float(msg.param2),
            float(msg.param3),
            float(msg.param4),
        )
        self.is_int = msg.get_type() == "COMMAND_INT"
        self.link = link  # the link it came from
        if self.is_int:
            self.frame = int(msg.frame)
            self.p5, self.p6, self.p7 = float(msg.x), float(msg.y), float(msg.z)
        else:
            self.frame = mavlink.MAV_FRAME_GLOBAL
            self.p5, self.p6, self.p7 = float(msg.param5), float(msg.param6), float(msg.param7)

    def params_finite(self, fields: tuple[int, ...]) -> bool:
        """True when every parameter numbered in ``fields`` (1..7) is finite."""
        values = (self.p1, self.p2, self.p3, self.p4, self.p5, self.p6, self.p7)
        return finite(*(values[i - 1] for i in fields))

    def lat_lon_deg(self) -> tuple[float, float]:
        """Latitude and longitude of a location command (COMMAND_INT carries them as degrees * 1e7).

        A COMMAND_INT in a frame that is not global (LOCAL_NED, BODY_NED, ...) has no latitude and longitude:
        NaN for both, so the command is DENIED, as ArduPilot's ``location_from_command_t`` refuses it
        (its x/y would otherwise be read as a place a few metres from 0,0).
        """
        if self.is_int:
            if self.frame not in GLOBAL_FRAMES:
                return math.nan, math.nan
            return self.p5 / 1e7, self.p6 / 1e7
        return self.p5, self.p6


#: the COMMAND_ACK result of each command fault that answers without running the command (None: no answer)
_FAULT_RESULTS: dict[str, int | None] = {
    "command.failed": _FAILED,
    "command.denied": _DENIED,
    "command.temporarily_rejected": mavlink.MAV_RESULT_TEMPORARILY_REJECTED,
    "command.unanswered": None,
    "command.second_try": None,
}


def _asks_for_version(msg: Any, command: int) -> bool:
    """True for a request of AUTOPILOT_VERSION (REQUEST_MESSAGE 148, REQUEST_AUTOPILOT_CAPABILITIES)."""
    if command == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
        return True
    version = mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION
    return command == mavlink.MAV_CMD_REQUEST_MESSAGE and msg.param1 == version


def _whole(value: float) -> bool:
    return finite(value) and value == math.floor(value)


#: a handler's answer: the MAV_RESULT, and messages for the sender's link sent after the ACK
Result = tuple[int, list[Any]]
Handler = Callable[[Command, float], Result]


class Commands(Part):
    """COMMAND_LONG, COMMAND_INT and SET_MODE; ``table`` is ``{MAV_CMD: handler}``."""

    MESSAGES = ("COMMAND_LONG", "COMMAND_INT", "SET_MODE")

    def __init__(
        self,
        core: BoatCore,
        modes: Modes,
        arming: Arming,
        params: ParamProtocol,
        pilot: Pilot,
        telemetry: Telemetry,
    ) -> None:
        self.core = core
        self.modes = modes
        self.arming = arming
        self.params = params
        self.pilot = pilot
        self.telemetry = telemetry
        #: errors raised by a handler (the command is answered FAILED)
        self.errors = 0
        c = _C
        self.table: dict[int, Handler] = {
            c.MAV_CMD_DO_SET_MODE: self._do_set_mode,
            c.MAV_CMD_COMPONENT_ARM_DISARM: self._arm_disarm,
            c.MAV_CMD_CONDITION_YAW: self._condition_yaw,
            c.MAV_CMD_NAV_SET_YAW_SPEED: self._nav_set_yaw_speed,
            c.MAV_CMD_DO_CHANGE_SPEED: self._do_change_speed,
            c.MAV_CMD_DO_REPOSITION: self._do_reposition,
            c.MAV_CMD_DO_SET_HOME: self._do_set_home,
            c.MAV_CMD_REQUEST_MESSAGE: self._request_message,
            c.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: self._request_capabilities,
            c.MAV_CMD_SET_MESSAGE_INTERVAL: self._set_message_interval,
            c.MAV_CMD_GET_MESSAGE_INTERVAL: self._get_message_interval,
            c.MAV_CMD_GET_HOME_POSITION: self._get_home_position,
            c.MAV_CMD_NAV_RETURN_TO_LAUNCH: self._mode_command(ROVER_MODE_NUMBERS["RTL"]),
            c.MAV_CMD_MISSION_START: self._mode_command(ROVER_MODE_NUMBERS["AUTO"]),
            c.MAV_CMD_DO_SET_MISSION_CURRENT: self._set_mission_current,
            c.MAV_CMD_DO_FENCE_ENABLE: self._fence_enable,
            c.MAV_CMD_DO_SET_SERVO: self._do_set_servo,
            c.MAV_CMD_DO_SET_SAFETY_SWITCH_STATE: self._safety_switch,
            c.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: self._reboot,
        }
        faults = core.faults
        #: {command: fault} of the catalogue's command faults (:mod:`mavsail.vehicle.faults`)
        self._command_faults = faults.commands
        self._no_version = faults.first("connection.no_autopilot_version")
        #: any command fault chosen: checked once per command, so a boat without one does as before
        self._faulted = bool(self._command_faults) or self._no_version is not None
        #: commands of ``command.second_try`` whose first arrival was ignored (the next one runs)
        self._ignored_once: set[int] = set()
        #: (due_s, ack) of the final results that follow an IN_PROGRESS (``command.in_progress``)
        self._final_acks: list[tuple[float, Outgoing]] = []

    def handle(self, msg: Any, now_s: float, link: int) -> list[Outgoing]:
        if msg.get_type() == "SET_MODE":
            return [(link, command_ack(mavlink.MAVLINK_MSG_ID_SET_MODE, self._set_mode(msg, now_s), msg))]
        command = int(msg.command)
        if self._faulted:
            faulted = self._fault(msg, command, now_s, link)
            if faulted is not None:
                return faulted
        return self._run(msg, command, now_s, link)

    def _run(self, msg: Any, command: int, now_s: float, link: int) -> list[Outgoing]:
        try:
            handler = self.table.get(command)
            if handler is None:
                result, replies = _UNSUPPORTED, []
            else:
                c = Command(msg, link)
                readable = c.params_finite(FIELDS_READ[command])
                result, replies = handler(c, now_s) if readable else (_DENIED, [])
        except Exception:
            log.exception("command %s failed", command)
            self.errors += 1
            result, replies = _FAILED, []
        return [(link, command_ack(command, result, msg))] + [(link, reply) for reply in replies]

    # --- the catalogue's command faults --------------------------------------------------------------------
    def _fault(self, msg: Any, command: int, now_s: float, link: int) -> list[Outgoing] | None:
        """What a chosen fault answers to ``command`` instead of its handler; None: run it as usual."""
        faults = self.core.faults
        if self._no_version is not None and _asks_for_version(msg, command):
            faults.hit(self._no_version)
            return []
        fault = self._command_faults.get(command)
        if fault is None:
            return None
        if fault.name == "command.second_try":
            if command in self._ignored_once:
                self._ignored_once.discard(command)
                return None
            self._ignored_once.add(command)
        elif fault.name == "command.in_progress":
            replies = self._run(msg, command, now_s, link)
            self._final_acks.append((now_s + float(fault["seconds"]), replies[0]))
            faults.hit(fault)
            in_progress = command_ack(command, mavlink.MAV_RESULT_IN_PROGRESS, msg)
            return [(link, in_progress), *replies[1:]]
        faults.hit(fault)
        result = _FAULT_RESULTS.get(fault.name)
        return [] if result is None else [(link, command_ack(command, result, msg))]

    def poll(self, now_s: float) -> list[Outgoing]:
        """The final results due after an IN_PROGRESS (``command.in_progress``), in their order."""
        if not self._final_acks:
            return []
        due = [a for a in self._final_acks if a[0] <= now_s]
        self._final_acks = [a for a in self._final_acks if a[0] > now_s]
        return [ack for _, ack in sorted(due, key=lambda a: a[0])]

    def next_deadline(self) -> float:
        return min((due_s for due_s, _ in self._final_acks), default=math.inf)

    def _set_mode(self, msg: Any, now_s: float) -> int:
        base_mode, number = int(msg.base_mode), int(msg.custom_mode)
        if base_mode == mavlink.MAV_MODE_FLAG_DECODE_POSITION_SAFETY:
            # ArduPilot's safety-switch form of SET_MODE (MAVProxy's `arm safetyoff` / `arm safetyon`):
            # custom_mode 0 = safety off, 1 = safety on
            state = {0: mavlink.SAFETY_SWITCH_STATE_DANGEROUS, 1: mavlink.SAFETY_SWITCH_STATE_SAFE}
            return self.arming.safety_switch(state[number]) if number in state else _DENIED
        if not base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return _DENIED
        return self.modes.change(number, now_s)

    # --- modes and arming ---------------------------------------------------------------------------------
    def _mode_command(self, number: int) -> Handler:
        def handler(c: Command, now_s: float) -> Result:
            return self.modes.change(number, now_s), []

        return handler

    def _do_set_mode(self, c: Command, now_s: float) -> Result:
        if (
            not finite(c.p1, c.p2)
            or not int(c.p1) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            or not _whole(c.p2)
        ):
            return _DENIED, []
        return self.modes.change(int(c.p2), now_s), []

    def _arm_disarm(self, c: Command, now_s: float) -> Result:
        if not finite(c.p1, c.p2):
            return _DENIED, []
        if c.p1 == 1.0:
            return self.arming.arm(c.p2 == ARM_MAGIC_FORCE, now_s), []
        if c.p1 == 0.0:
            return self.arming.disarm(), []
        return _UNSUPPORTED, []  # as GCS_MAVLINK::handle_command_component_arm_disarm: neither arm nor disarm

    def _reboot(self, c: Command, now_s: float) -> Result:
        if not finite(c.p1, c.p2, c.p3, c.p4):
            return _DENIED, []
        if (
            c.p1 not in _REBOOT_AUTOPILOT
        ):  # 0: nothing for the autopilot (param2 is a companion's), 2: shutdown
            return _UNSUPPORTED, []
        return self.arming.request_reboot(c.p4 == REBOOT_MAGIC_FORCE), []

    def _safety_switch(self, c: Command, now_s: float) -> Result:
        states = (mavlink.SAFETY_SWITCH_STATE_SAFE, mavlink.SAFETY_SWITCH_STATE_DANGEROUS)
        if not finite(c.p1) or c.p1 not in states:
            return _DENIED, []
        return self.arming.safety_switch(int(c.p1)), []

    # --- heading and speed --------------------------------------------------------------------------------
    def _condition_yaw(self, c: Command, now_s: float) -> Result:
        if not finite(c.p1, c.p2, c.p3, c.p4) or condition_yaw_bad_param(c.p1, c.p2, c.p3, c.p4) is not None:
            return _DENIED, []
        guided = self.modes.guided()
        if guided is None:
            self.core.outbox.statustext(mavlink.MAV_SEVERITY_WARNING, "CONDITION_YAW needs GUIDED")
            return _FAILED, []
        direction = int(c.p3)
        if c.p4 == 1.0:
            turn = c.p1 * direction if direction != 0 else c.p1
            guided.set_heading_turn(turn, c.p2, now_s, streamed=False)
        else:
            guided.turn_to(angles.wrap_360(c.p1), direction, c.p2, now_s)
        self.core.guide_now()
        return _ACCEPTED, []

    def _speed_refusal(self, speed_m_s: float) -> int | None:
        """DENIED (a STATUSTEXT says when the model is why) for a speed the boat cannot sail, else None."""
        if params_mod.PARAM_SPECS["CRUISE_SPEED"].check(speed_m_s) is not None:
            return _DENIED
        reason = self.core.speed_divergence(speed_m_s)
        if reason is not None:
            self.core.outbox.statustext(
                mavlink.MAV_SEVERITY_WARNING, f"Speed {speed_m_s:g} refused: {reason}"
            )
            return _DENIED
        return None

    def _nav_set_yaw_speed(self, c: Command, now_s: float) -> Result:
        if not finite(c.p1, c.p2, c.p3) or not yaw_angle_ok(c.p1, signed=True) or c.p2 < 0:
            return _DENIED, []
        refusal = self._speed_refusal(c.p2) if c.p2 > 0 else None
        if refusal is not None:
            return refusal, []
        guided = self.modes.guided()
        if guided is None:
            return _FAILED, []
        if c.p3 > 0:
            guided.set_heading_turn(c.p1, 0.0, now_s, streamed=False)
        else:
            guided.turn_to(angles.wrap_360(c.p1), 0, 0.0, now_s)
        if c.p2 > 0:
            self.core.set_speed(c.p2)
        self.core.guide_now()
        return _ACCEPTED, []

    def _do_change_speed(self, c: Command, now_s: float) -> Result:
        if not finite(c.p2):
            return _DENIED, []
        if c.p2 == _SPEED_UNCHANGED:
            return _ACCEPTED, []
        speed = self.core.param("CRUISE_SPEED") if c.p2 == _SPEED_DEFAULT else c.p2
        refusal = self._speed_refusal(speed)
        if refusal is not None:
            return refusal, []
        self.core.set_speed(speed)
        return _ACCEPTED, []

    # --- places -------------------------------------------------------------------------------------------
    def _do_reposition(self, c: Command, now_s: float) -> Result:
        lat, lon = c.lat_lon_deg()
        if not valid_lat_lon(lat, lon) or not finite(c.p2):
            return _DENIED, []
        guided_number = ROVER_MODE_NUMBERS["GUIDED"]
        if int(c.p2) & mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE and self.core.mode.number != guided_number:
            result = self.modes.change(guided_number, now_s)
            if result != _ACCEPTED:
                return result, []
        guided = self.modes.guided()
        if guided is None:
            return _FAILED, []
        n, e = self.core.plane.to_ne(lat, lon)
        try:
            guided.set_position(n, e, now_s)
        except ValueError as exc:
            self.core.outbox.statustext(mavlink.MAV_SEVERITY_WARNING, f"Reposition refused: {exc}")
            return _DENIED, []
        self.core.guide_now()
        return _ACCEPTED, []

    def _do_set_home(self, c: Command, now_s: float) -> Result:
        core = self.core
        if not finite(c.p1):
            return _DENIED, []
        if c.p1 == 1.0:
            lat, lon = core.lat_lon_deg
            alt = core.home_alt_m
        else:
            lat, lon = c.lat_lon_deg()
            alt = c.p7
            if not valid_lat_lon(lat, lon) or not finite(alt):
                return _DENIED, []
        core.home_lat_deg, core.home_lon_deg, core.home_alt_m = lat, lon, float(alt)
        core.state.home_north_m, core.state.home_east_m = core.plane.to_ne(lat, lon)
        core.mission.set_home(lat, lon, float(alt))
        # every ground station draws home: the new one goes to all links, right after the ACK
        core.outbox.send(self.telemetry.home_position(now_s), ALL_LINKS)
        return _ACCEPTED, []

    def _fence_enable(self, c: Command, now_s: float) -> Result:
        if not finite(c.p1) or c.p1 not in (0.0, 1.0):
            return _DENIED, []
        if self.core.param("FENCE_ENABLE") != c.p1:
            self.core.set_param("FENCE_ENABLE", c.p1)
            # tell every ground station, as a PARAM_SET echo would, so their parameter lists stay true
            self.params.announce("FENCE_ENABLE")
        return _ACCEPTED, []

    def _set_mission_current(self, c: Command, now_s: float) -> Result:
        if not finite(c.p1) or c.p1 != math.floor(c.p1) or c.p1 < 0:
            return _DENIED, []
        if not self.pilot.set_current(int(c.p1)):
            return _DENIED, []
        self.core.outbox.send(self.pilot.mission_current(), ALL_LINKS)
        return _ACCEPTED, []

    def _do_set_servo(self, c: Command, now_s: float) -> Result:
        """DO_SET_SERVO on a spare output (2, 4..16): it shows in SERVO_OUTPUT_RAW, as ArduPilot's does.

        Channels 1 (rudder) and 3 (throttle) have a function, and ArduPilot's ServoRelayEvents refuses
        those, as it refuses a channel it has not: FAILED.
        """
        if not finite(c.p1, c.p2) or c.p1 != math.floor(c.p1):
            return _DENIED, []
        channel, pwm = int(c.p1), int(c.p2)  # a fractional PWM is truncated, as ArduPilot's uint16 cast
        if not 0 <= pwm <= 65535:
            return _DENIED, []
        return (_ACCEPTED if self.core.set_servo(channel, pwm) else _FAILED), []

    # --- messages on request ------------------------------------------------------------------------------
    def _request_message(self, c: Command, now_s: float) -> Result:
        if not _whole(c.p1):
            return _DENIED, []
        msg_id = int(c.p1)
        if msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return _ACCEPTED, [self.telemetry.autopilot_version()]
        if msg_id == mavlink.MAVLINK_MSG_ID_PARAM_VALUE:
            return _UNSUPPORTED, []
        msg = self.telemetry.build(msg_id, now_s) if self.telemetry.streams.is_streamable(msg_id) else None
        if msg is None:
            return _UNSUPPORTED, []
        return _ACCEPTED, [msg]

    def _request_capabilities(self, c: Command, now_s: float) -> Result:
        return _ACCEPTED, ([self.telemetry.autopilot_version()] if c.p1 == 1.0 else [])

    def _get_home_position(self, c: Command, now_s: float) -> Result:
        return _ACCEPTED, [self.telemetry.home_position(now_s)]

    def _set_message_interval(self, c: Command, now_s: float) -> Result:
        if not _whole(c.p1) or not _whole(c.p2) or c.p2 < _INTERVAL_OFF:
            return _DENIED, []
        msg_id = int(c.p1)
        if not self.telemetry.streams.is_streamable(msg_id):
            return _DENIED, []
        if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT and (
            c.p2 == _INTERVAL_OFF or c.p2 > HEARTBEAT_MAX_INTERVAL_US
        ):
            # a heartbeat stopped (or slowed past a GCS's link-lost timeout) makes the boat vanish from every
            # ground station on that link, and with one stream table (one link, or before set_links) from all
            self.core.outbox.statustext(mavlink.MAV_SEVERITY_WARNING, "HEARTBEAT interval must be <= 1 s")
            return _DENIED, []
        table = self.telemetry.stream_table(c.link)
        if c.p2 == _INTERVAL_OFF:
            table.set_interval(msg_id, math.inf, now_s)
        elif c.p2 == _INTERVAL_DEFAULT:
            table.reset(msg_id, now_s)
        else:
            table.set_interval(msg_id, c.p2 / 1e6, now_s)
        return _ACCEPTED, []

    def _get_message_interval(self, c: Command, now_s: float) -> Result:
        if not _whole(c.p1):
            return _DENIED, []
        msg_id = int(c.p1)
        if not self.telemetry.streams.is_streamable(msg_id):
            interval_us = 0  # not available
        else:
            interval = self.telemetry.stream_table(c.link).interval_s(msg_id)
            interval_us = -1 if interval == math.inf else int(round(interval * 1e6))
        return _ACCEPTED, [mavlink.MAVLink_message_interval_message(msg_id, interval_us)]
