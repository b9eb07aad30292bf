"""The sans-I/O boat: fed decoded MAVLink messages and the time, it steps the yaw model and says what to send.

:class:`Vehicle` is an ArduPilot Rover boat as ground stations see it. It is a façade: the rules live in its
parts, each in a file named for what it does, wired here around one shared :class:`~mavsail.vehicle.core.
BoatCore` (parameters, physics, mode, arming):

============================  =====================================================================
part                          messages
============================  =====================================================================
``commands.Commands``         COMMAND_LONG, COMMAND_INT, SET_MODE (one COMMAND_ACK each)
``param_protocol``            PARAM_REQUEST_LIST (paced), PARAM_REQUEST_READ, PARAM_SET
``setpoints.SetPoints``       SET_ATTITUDE_TARGET, SET_POSITION_TARGET_*, RC_CHANNELS_OVERRIDE, MANUAL_CONTROL
``telemetry.Telemetry``       REQUEST_DATA_STREAM; the streams and a builder per streamed message
``failsafe.GcsFailsafe``      HEARTBEAT (the GCS failsafe)
``services.Services``         TIMESYNC, PING, SYSTEM_TIME, SETUP_SIGNING, FILE_TRANSFER_PROTOCOL
``mission.MissionManager``    MISSION_* (the mission, fence and rally lists and their transfer)
``modeswitch.Modes``          (the mode registry and its timers)
============================  =====================================================================

Every part offers ``handle(msg, now_s, link)``, ``poll(now_s)`` and ``next_deadline()``; the vehicle
dispatches by message type from one table, and its deadline is the earliest of theirs. It never touches a
socket or a clock: the shell calls :meth:`Vehicle.receive` for each decoded message, :meth:`Vehicle.poll`
at :meth:`Vehicle.next_deadline`, and sends the returned ``(link, message)`` pairs (``link`` None = every
link).

Behaviour where ArduPilot Rover has a choice:

- boots disarmed in ``INITIAL_MODE``, at rest; disarmed, the rudder sits at trim and the motor is off, so
  the boat lies still (and coasts to rest when disarmed under way), as ArduPilot's motorboat does; armed,
  its speed builds towards the commanded speed (a first-order rise, :data:`~mavsail.vehicle.core.
  SPEED_RISE_TAU_S`); arming in HOLD/GUIDED holds the heading it then has;
- ``SYSID_THISMAV`` applies at once (Rover needs a reboot);
- a reboot keeps the boat's place and heading in the water, home becomes that place; parameters, mission,
  fence, rally and a signing key survive; time since boot starts again at 0 (:meth:`Vehicle.rebooted`).
"""

from __future__ import annotations

import dataclasses
import logging
import operator
from collections.abc import Iterable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail import angles
from mavsail.vehicle.arming import Arming
from mavsail.vehicle.commands import Commands
from mavsail.vehicle.config import VehicleConfig
from mavsail.vehicle.core import BoatCore, Part, finite
from mavsail.vehicle.failsafe import GcsFailsafe
from mavsail.vehicle.mission import MISSION_MESSAGE_TYPES
from mavsail.vehicle.modeswitch import Modes
from mavsail.vehicle.outbox import Outbox, Outgoing
from mavsail.vehicle.param_protocol import ParamProtocol
from mavsail.vehicle.pilot import Pilot
from mavsail.vehicle.sailor import Sailor
from mavsail.vehicle.services import Services
from mavsail.vehicle.setpoints import SetPoints
from mavsail.vehicle.streams import StreamTable
from mavsail.vehicle.telemetry import Telemetry

log = logging.getLogger(__name__)


def _read(path: str, doc: str) -> property:
    """A read-only attribute of the vehicle that is ``path`` (dotted) in one of its parts."""
    return property(operator.attrgetter(path), doc=doc)


class Vehicle:
    """An ArduPilot-Rover-like sailing boat steered by the paper's PD rudder law, with no I/O of its own.

    Parameters
    ----------
    config : VehicleConfig
        Identity, home, model, seed, physics step and saved parameters.
    now_s : float
        The simulated time of boot; every later call passes a time on the same clock.
    """

    def __init__(self, config: VehicleConfig, now_s: float) -> None:
        if not finite(now_s):
            raise ValueError(f"now_s must be finite, got {now_s!r}")
        self.config = config
        self._outbox = Outbox()
        core = self._core = BoatCore(config, now_s, self._outbox)
        self._modes = Modes(core)
        self._pilot = Pilot(core, self._modes)
        self._tick = self._pilot.tick  # bound once: the core is advanced at every poll
        self._failsafe = GcsFailsafe(core, self._modes)
        self._arming = Arming(core, self._failsafe)
        self._services = Services(core)
        self._params = ParamProtocol(core)
        self._telemetry = Telemetry(core, self._failsafe, self._arming, self._pilot, self._services)
        self._setpoints = SetPoints(core, self._modes)
        self._commands = Commands(core, self._modes, self._arming, self._params, self._pilot, self._telemetry)
        if core.sailing:
            sailor = self._pilot.sailor = Sailor(core)
            self._commands.table[mavlink.MAV_CMD_DO_AUX_FUNCTION] = sailor.aux_function
        #: the parts in the order their timers run in :meth:`poll` (the mission's upload timers before the
        #: failsafe's messages, which go through the outbox); telemetry is polled last
        self._timed: tuple[Any, ...] = (self._params, self._modes, self._failsafe, core.mission)
        if core.faults.first("command.in_progress") is not None:  # their final results are timed
            self._timed += (self._commands,)
        if core.faults.first("connection.reboot") is not None:
            self._timed += (self._arming,)
        # the bound methods, looked up once: the shell asks for the deadline and polls many times a second
        self._polls = tuple(part.poll for part in self._timed)
        self._deadlines = tuple(part.next_deadline for part in self._timed)
        self._dispatch: dict[str, Any] = dispatch_table(
            (self._failsafe, self._commands, self._params, self._telemetry, self._services, self._setpoints)
        )
        for name in sorted(MISSION_MESSAGE_TYPES):
            self._dispatch[name] = core.mission
        self._counters: dict[str, int] = {
            "received": 0,
            "ignored_other_target": 0,
            "handler_errors": 0,
            "unhandled": 0,
        }

    # --- the shell's contract -----------------------------------------------------------------------------
    def receive(self, msg: Any, now_s: float, link: int = 0) -> list[Outgoing]:
        """Handle one decoded message that arrived on ``link``; return replies. Never raises on content."""
        out: list[Outgoing] = []
        try:
            self._advance(now_s)
            self._core.told()  # whatever the message does, the next guidance tick runs
            now_s = self._core.last_now_s
            self._outbox.drain_into(out)
            self._counters["received"] += 1
            part = self._dispatch.get(msg.get_type())
            if part is None:
                self._counters["unhandled"] += 1
                return out
            if not self._is_for_me(msg):
                self._counters["ignored_other_target"] += 1
                return out
            out.extend(part.handle(msg, now_s, link))
        except Exception:  # a bad message must never stop the loop
            self._counters["handler_errors"] += 1
            log.exception("error handling %r from link %s", getattr(msg, "get_type", lambda: "?")(), link)
        self._outbox.drain_into(out)
        return out

    def poll(self, now_s: float) -> list[Outgoing]:
        """Advance physics to ``now_s``, run the timers and return the telemetry due by then."""
        core = self._core
        core.advance(now_s, self._tick)
        now_s = core.last_now_s
        out: list[Outgoing] = []
        outbox = self._outbox
        if outbox.pending:
            outbox.drain_into(out)
        for poll in self._polls:
            due = poll(now_s)
            if due:
                out.extend(due)
        if outbox.pending:
            outbox.drain_into(out)
        if out:  # a part's timer acted (a target lapsed, a failsafe, a list's retry ...)
            core.told()
        due = self._telemetry.poll(now_s)
        if not out:
            return due
        out.extend(due)
        return out

    def next_deadline(self) -> float:
        """Earliest simulated time at which :meth:`poll` has something to send or do."""
        if self._outbox.pending:
            return self._core.last_now_s
        deadline = self._telemetry.next_deadline()
        for part_deadline in self._deadlines:
            part_s = part_deadline()
            if part_s < deadline:
                deadline = part_s
        return deadline

    def set_links(self, link_numbers: Iterable[int]) -> None:
        """Name the shell's links, so that each gets its own stream rates (ArduPilot's SRn_ per port)."""
        self._telemetry.set_links(link_numbers)

    @property
    def reboot_requested(self) -> bool:
        """True once a PREFLIGHT_REBOOT_SHUTDOWN was accepted: the shell replaces this vehicle by
        :meth:`rebooted` (see :func:`after_reboot`)."""
        return self._arming.reboot_requested

    def rebooted(self, now_s: float) -> Vehicle:
        """The same boat after an autopilot reboot at ``now_s``: a new Vehicle booted where this one is.

        It keeps the configuration (model, seed, physics step), every parameter value, the mission, fence and
        rally lists and a signing key set over MAVLink; its home is where the boat now is, with the heading
        it now has (ArduPilot sets home at the first fix after boot); it boots in ``INITIAL_MODE``, disarmed.
        """
        lat_deg, lon_deg = self.lat_lon_deg
        unix_us = self._services.unix_time_us(now_s)
        config = dataclasses.replace(
            self.config,
            home_lat_deg=lat_deg,
            home_lon_deg=lon_deg,
            home_heading_cw_deg=self.heading_cw_deg % 360.0,
            initial_params=self.param_values(),
            initial_mission=self.mission_state() or None,
            unix_time_at_boot_s=None if unix_us is None else unix_us / 1e6,
        )
        booted = Vehicle(config, now_s)
        booted._services.keep_signing_of(self._services)
        booted._core.params_version = self.params_version  # nothing changed: the shell need not save again
        return booted

    @property
    def sysid(self) -> int:
        """The MAVLink system id the shell packs outgoing messages with (follows SYSID_THISMAV)."""
        return self._core.sysid

    @property
    def params_version(self) -> int:
        """Grows with every accepted parameter change (the shell saves the params file when it moves)."""
        return self._core.params_version

    def param_values(self) -> dict[str, float]:
        """Every parameter's current value by name (what the shell saves to the params file)."""
        return self._core.param_values()

    def set_param(self, name: str, value: float) -> str | None:
        """Set a parameter as PARAM_SET does; return None when accepted or the reason it was refused."""
        self._core.told()
        return self._core.set_param(name, value)

    def mission_state(self) -> dict[str, Any]:
        """The mission as a JSON-able dict, for ``VehicleConfig.initial_mission`` on restart."""
        return dict(self._core.mission.to_dict())

    @property
    def mission_restore_problems(self) -> list[str]:
        """One line per saved list (mission, fence, rally) that could not be restored; empty when all were."""
        return self._core.mission_restore_problems

    @property
    def signing_key(self) -> bytes | None:
        """A key set by SETUP_SIGNING: None = never set (the shell keeps its own), b"" = signing off."""
        return self._services.signing_key

    @property
    def signing_initial_timestamp(self) -> int:
        """SETUP_SIGNING's initial timestamp, 10 us units since 2015-01-01."""
        return self._services.signing_initial_timestamp

    @property
    def message_types(self) -> frozenset[str]:
        """The message types this vehicle acts on (any other is counted as unhandled)."""
        return frozenset(self._dispatch)

    # --- the boat, for tests and tools: read-only views of the parts ----------------------------------
    mission = _read("_core.mission", "The MissionManager: mission, fence and rally lists and their transfer.")
    navigator = _read(
        "_core.navigator", "The Navigator: runs missions, RTL, LOITER, GUIDED to a place; the fence."
    )
    state = _read("_core.state", "What the modes read about the boat (a BoatState).")
    plane = _read("_core.plane", "The tangent plane around the first home.")
    armed = _read("_core.armed", "Whether the boat is armed.")
    failsafe = _read("_failsafe.active", "Whether the GCS failsafe is active.")
    mode = _read("_core.mode", "The current mode object.")
    modes = _read("_modes.by_number", "Every mode of this boat by ArduPilot Rover number.")
    mode_number = _read("_core.mode.number", "The ArduPilot Rover mode number (HEARTBEAT custom_mode).")
    mode_name = _read("_core.mode.name", "The current mode's name (MANUAL, HOLD, GUIDED ...).")
    model = _read(
        "_core.model", "The yaw model with the parameters applied, at the commanded speed (what is checked)."
    )
    running_model = _read("_core.stepper.model", "The yaw model the physics runs now, at the real speed.")
    time_s = _read("_core.time_s", "Simulated time the physics has reached.")
    heading_cw_deg = _read(
        "_core.heading_cw_deg", "Compass heading now, degrees clockwise from north in [0, 360)."
    )
    rudder_left_deg = _read(
        "_core.physics.rudder_left_deg",
        "The rudder angle of the last physics step (positive left, as the paper).",
    )
    lat_lon_deg = _read("_core.lat_lon_deg", "Latitude and longitude of the boat now.")
    speed_m_s = _read("_core.speed_m_s", "Speed through the water (the paper's: also over the ground), m/s.")
    target_speed_m_s = _read(
        "_core.target_speed_m_s", "The commanded speed (CRUISE_SPEED, DO_CHANGE_SPEED), m/s, reached armed."
    )
    sailor = _read("_pilot.sailor", "A sailing boat's Sailor (sail trim, helm); None on the paper's boat.")
    physics = _read("_core.physics", "The boat's physics (PaperPhysics or SailingPhysics).")
    sailing = _read("_core.sailing", "True for a sailing preset (--boat), False for the paper's boat.")
    home_lat_deg = _read("_core.home_lat_deg", "Home latitude.")
    home_lon_deg = _read("_core.home_lon_deg", "Home longitude.")
    home_alt_m = _read("_core.home_alt_m", "Home altitude, metres.")
    rejected_params = _read(
        "_core.rejected_params", "(name, reason) of each saved parameter refused at boot."
    )
    streams = _read(
        "_telemetry.streams", "The first link's StreamTable (every link's, until set_links names several)."
    )

    @property
    def counters(self) -> dict[str, int]:
        """Messages received, unhandled, ignored (for another system) and handler errors."""
        counters = dict(self._counters)
        counters["handler_errors"] += self._commands.errors
        return counters

    @property
    def yaw_rate_cw_deg_s(self) -> float:
        """Yaw rate, degrees per second clockwise."""
        return angles.rate_wfn_to_cw_deg_s(self._core.physics.rate_wfn_deg_s)

    @property
    def position_ne_m(self) -> tuple[float, float]:
        """North and east metres from the tangent-plane origin (the first home)."""
        return self._core.north_m, self._core.east_m

    def stream_table(self, link: int) -> StreamTable:
        """The stream table serving ``link``."""
        return self._telemetry.stream_table(link)

    def statustext_messages(self, severity: int, text: str) -> list[mavlink.MAVLink_statustext_message]:
        """STATUSTEXT for ``text`` as this vehicle sends it (chunked when long; chunk ids shared)."""
        return self._outbox.statustext_builder.messages(severity, text)

    # --- internals ----------------------------------------------------------------------------------------
    def _advance(self, now_s: float) -> None:
        self._core.advance(now_s, self._tick)

    def _is_for_me(self, msg: Any) -> bool:
        sysid = self._core.sysid
        if msg.get_srcSystem() == sysid and msg.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1:
            return False  # our own packet looped back
        target = getattr(msg, "target_system", None)
        if target is None:
            target = getattr(msg, "target", None)  # MANUAL_CONTROL
        if target is not None and target not in (0, sysid):
            return False
        comp = getattr(msg, "target_component", None)
        return comp is None or comp in (0, mavlink.MAV_COMP_ID_AUTOPILOT1)


def dispatch_table(parts: Iterable[Part]) -> dict[str, Part]:
    """``{message type: part}`` from each part's ``MESSAGES``; a type claimed twice is a wiring bug."""
    table: dict[str, Part] = {}
    for part in parts:
        for name in part.MESSAGES:
            if name in table:
                raise ValueError(
                    f"{name} is handled by both {type(table[name]).__name__} and {type(part).__name__}"
                )
            table[name] = part
    return table


def after_reboot(vehicle: Any, now_s: float) -> Any:
    """``vehicle``, or its rebooted self when it asked for a reboot: the one reboot rule every driver uses."""
    return vehicle.rebooted(now_s) if vehicle.reboot_requested else vehicle
