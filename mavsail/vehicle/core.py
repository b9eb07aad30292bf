"""The boat every part shares: parameters, the yaw model and its physics, position, mode and arming.

:class:`BoatCore` is the one object the protocol parts (commands, parameters, set-points, telemetry, ...)
are given: they read the boat's state from it and change it only through its methods, so no part reaches
into another's state. It owns no protocol: it never answers a message.

Physics: one :class:`mavsail.model.YawStepper` at ``physics_dt_s`` (a sailing boat's model at
``sail.physics_dt_s``), stepped lazily up to each call's time
(:meth:`BoatCore.advance`); every :data:`GUIDANCE_PERIOD_S` the vehicle's guidance tick refreshes the set
point or the rudder; the position moves on the tangent plane around the first home from the speed
``V_rel`` and the compass heading.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail import angles, geo
from mavsail.model import YawStepper
from mavsail.model.stability import divergence_reason, model_at_speed, oscillation_warning
from mavsail.vehicle import modes as modes_mod
from mavsail.vehicle import params as params_mod
from mavsail.vehicle.config import VehicleConfig
from mavsail.vehicle.faults import Faults
from mavsail.vehicle.mission import MissionManager
from mavsail.vehicle.navigation import Navigator, NavParams
from mavsail.vehicle.outbox import Outbox, Outgoing
from mavsail.vehicle.physics import (
    SPEED_COAST_TAU_S,
    SPEED_RISE_TAU_S,
    BoatPhysics,
    PaperPhysics,
    SailingPhysics,
)
from mavsail.vehicle.sail_params import SAILING_BOOT_VALUES, table_for

log = logging.getLogger("mavsail.vehicle")

#: how often the mode's heading set point is recomputed, seconds of simulated time
GUIDANCE_PERIOD_S = 0.02
#: outputs in SERVO_OUTPUT_RAW (servo1..16); 1 is the rudder, 3 the throttle, the rest DO_SET_SERVO's
SERVO_CHANNELS = 16
#: servo outputs with a function (rudder, throttle): DO_SET_SERVO may not move them
FUNCTION_CHANNELS = (1, 3)
#: a sailing boat's mainsail output (ArduPilot's SERVO4_FUNCTION 89), also not DO_SET_SERVO's
SAIL_CHANNEL = 4
__all__ = ["SPEED_COAST_TAU_S", "SPEED_RISE_TAU_S", "BoatCore", "Part", "Steer"]
#: what a guidance tick steers by: (heading set point, paper frame, or None; the rudder held without one;
#: whether the ticks after it would return the same and do nothing else until the boat is told something)
Steer = tuple[float | None, float, bool]
#: the yaw model the physics runs follows the real speed once it has moved this fraction of the commanded
#: speed (rudder force grows with V^2 and damping with V: a 1% step changes them by at most 2%)
_MODEL_SPEED_STEP = 0.01


def finite(*values: float) -> bool:
    """True when every value is an int or float and finite (NaN and infinities are refused input)."""
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def valid_lat_lon(lat: float, lon: float) -> bool:
    """A usable place: finite, in range and not 0,0 (which ground stations read as 'no fix')."""
    return (
        finite(lat, lon) and -90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0 and not (lat == 0 and lon == 0)
    )


class Part:
    """The contract of every protocol part: messages in (with the time and the link), messages out.

    ``MESSAGES`` names the message types :meth:`handle` acts on; the vehicle builds its one dispatch table
    from them. Replies go to the link the request came on (``link``); messages a part raises on its own go
    through the core's :class:`~mavsail.vehicle.outbox.Outbox`.
    """

    MESSAGES: ClassVar[tuple[str, ...]] = ()

    def handle(self, msg: Any, now_s: float, link: int) -> list[Outgoing]:
        """Answer one message of a type in ``MESSAGES`` that arrived on ``link``."""
        raise NotImplementedError

    def poll(self, now_s: float) -> list[Outgoing]:
        """Run the part's timers; return what is due by ``now_s``."""
        return []

    def next_deadline(self) -> float:
        """The earliest simulated time at which :meth:`poll` has something to do."""
        return math.inf


class BoatCore:
    """Parameters, model, physics, position, home, servo outputs, the current mode and whether armed.

    Built by the vehicle from its configuration and boot time; ``outbox`` is where the core, and every part
    given it, queues what it raises on its own (STATUSTEXTs, announcements to every link).
    """

    def __init__(self, config: VehicleConfig, now_s: float, outbox: Outbox) -> None:
        self.config = config
        self.outbox = outbox
        self.boot_s = float(now_s)
        self.last_now_s = float(now_s)
        self.dt_s = float(config.physics_dt_s if config.sail is None else config.sail.physics_dt_s)
        self.steps = 0
        #: the step at which :meth:`refresh_state` last copied the physics into ``state``
        self._state_steps = -1
        self._guidance_every = max(1, round(GUIDANCE_PERIOD_S / self.dt_s))
        self._next_guidance_step = 0
        #: navigator ticks until its next update; 0 = at the next guidance tick
        self.nav_ticks_left = 0
        #: (name, reason) of each saved parameter that was refused at boot
        self.rejected_params: list[tuple[str, str]] = []
        #: called with (name, value) after a parameter that is not a model parameter changes
        self.param_listeners: list[Callable[[str, float], None]] = []
        self._init_params(config)

        self.plane = geo.LocalTangentPlane(config.home_lat_deg, config.home_lon_deg)
        self.home_lat_deg = float(config.home_lat_deg)
        self.home_lon_deg = float(config.home_lon_deg)
        self.home_alt_m = float(config.home_alt_m)
        #: the speed the boat is asked to sail at (CRUISE_SPEED, DO_CHANGE_SPEED, a mission's speed); the
        #: stability checks and ``model`` use it
        self.target_speed_m_s = float(self.model.boat.speed_m_s)
        y1_0 = angles.heading_cw_to_y1_wfn_deg(config.home_heading_cw_deg)
        #: the boat's motion; the paper's boat is at rest at boot and its speed builds towards the target
        #: while armed, a sailing boat's speed comes from the wind
        self.physics: BoatPhysics = self._build_physics(config, y1_0)
        self.state = modes_mod.BoatState(self.plane)
        self.state.wp_radius_m = self.param("WP_RADIUS")
        self.state.loiter_radius_m = self.param("LOIT_RADIUS")
        #: what the physics steers by until the next guidance tick (a Steer), as the last tick returned it;
        #: its ``steady`` holds until the boat is told something (:meth:`told`) or its lists change
        self._steer: Steer = (None, 0.0, False)
        self._steady_serial = -1
        self.manual_rudder_left_deg = 0.0
        self.manual_pwm = 1500
        self.manual_until_s = -math.inf
        self.servo_pwm: dict[int, int] = {}
        self.refresh_state(self.boot_s)

        self.armed = False
        #: the protocol faults chosen (the catalogue's, :mod:`mavsail.vehicle.faults`); parts ask it once
        self.faults = Faults(config.faults)
        #: one line per saved list (mission, fence, rally) that could not be restored; empty when all were
        self.mission_restore_problems: list[str] = []
        self.mission = self._restore_mission(config.initial_mission)
        self.mission.set_home(self.home_lat_deg, self.home_lon_deg, self.home_alt_m)
        self.navigator = Navigator(self.plane, self.nav_params())
        #: the current mode; the mode registry (:class:`mavsail.vehicle.modeswitch.Modes`) sets it
        self.mode: modes_mod.Mode = modes_mod.Mode(self.state)

    def _build_physics(self, config: VehicleConfig, y1_0: float) -> BoatPhysics:
        """The paper's boat, or the sailing preset of ``config.sail`` in its wind (from the parameters)."""
        if config.sail is None:
            stepper = YawStepper(
                model_at_speed(self.model, 0.0),
                self.dt_s,
                y1_wfn_deg=y1_0,
                rate_wfn_deg_s=0.0,
                rng=np.random.default_rng(config.seed),
                t_s=0.0,
            )
            return PaperPhysics(stepper, 0.0, self.dt_s)
        wind = config.sail.wind_field(self.param_values(), config.seed)
        return SailingPhysics(config.sail.preset, wind, angles.y1_wfn_to_heading_cw_deg(y1_0), self.dt_s)

    @property
    def sailing(self) -> bool:
        """True for a sailing preset (``--boat``), False for the paper's boat."""
        return self.physics.sailing

    @property
    def stepper(self) -> YawStepper:
        """The paper boat's yaw stepper (AttributeError on a sailing boat)."""
        return self.physics.stepper  # type: ignore[attr-defined]

    @property
    def speed_m_s(self) -> float:
        """The speed it sails at now, through the water, m/s."""
        return self.physics.speed_m_s

    # --- parameters ---------------------------------------------------------------------------------------
    def _init_params(self, config: VehicleConfig) -> None:
        """The table's defaults, then the model's values, then the saved file (each checked)."""
        self.params_table = table_for(config.sail is not None)
        self.param_list: list[float] = [spec.default for spec in self.params_table.specs]
        if config.sail is not None:
            sail = config.sail
            for name, value in {**SAILING_BOOT_VALUES, **sail.preset.params, **sail.boot_params}.items():
                self.set_raw(name, value)
        self.model = config.model
        for spec in params_mod.MODEL_PARAMS:
            try:
                self.param_list[self.params_table.index[spec.name]] = spec.value_from_model(config.model)
            except (AttributeError, KeyError, TypeError, ValueError) as exc:
                log.warning("model has no usable %s (%s); using the table default", spec.name, exc)
        self.set_raw("SYSID_THISMAV", float(config.sysid))
        self.params_version = 0
        self._apply_initial_params(config.initial_params)
        self.model = self._model_from_params(self.model)
        warning = oscillation_warning(self.model)
        if warning is not None:  # a scenario or params file may start the boat past its critical delay
            self.outbox.statustext(mavlink.MAV_SEVERITY_WARNING, warning)

    @property
    def sysid(self) -> int:
        """The MAVLink system id (SYSID_THISMAV)."""
        return int(self.param("SYSID_THISMAV"))

    def param(self, name: str) -> float:
        """The current value of parameter ``name``."""
        return self.param_list[self.params_table.index[name]]

    def link_s(self, ground_station_s: float) -> float:
        """Simulated seconds that ``ground_station_s`` of the ground station's wall clock last: the timers
        that wait on what a station sends run on its clock (``VehicleConfig.link_time_scale``)."""
        return ground_station_s * self.config.link_time_scale

    def set_raw(self, name: str, value: float) -> None:
        """Store ``value`` for ``name`` with no check and no side effect (boot and restore only)."""
        self.param_list[self.params_table.index[name]] = float(value)

    def param_values(self) -> dict[str, float]:
        """Every parameter's current value by name."""
        return {spec.name: self.param_list[i] for i, spec in enumerate(self.params_table.specs)}

    def _model_from_params(self, model: Any) -> Any:
        for spec in params_mod.MODEL_PARAMS:
            try:
                model = params_mod.model_with(model, spec, self.param(spec.name))
            except (AttributeError, TypeError, ValueError) as exc:
                log.warning("cannot apply %s to the model: %s", spec.name, exc)
        return model

    def _initial_refusal(self, model: Any, name: Any, value: Any) -> tuple[str | None, Any, float]:
        """Why saved ``name = value`` is refused (or None); the model with it; the value."""
        spec = self.params_table.by_name.get(name) if isinstance(name, str) else None
        if spec is None:
            return "unknown parameter", model, math.nan
        try:
            fvalue = float(value)
        except (TypeError, ValueError):
            return f"{value!r} is not a number", model, math.nan
        reason = spec.check(fvalue)
        trial = model
        if reason is None and spec.model_path is not None:
            try:
                trial = params_mod.model_with(model, spec, fvalue)
            except (AttributeError, TypeError, ValueError) as exc:
                reason = str(exc)
            else:
                reason = divergence_reason(trial, self.dt_s)
        return reason, trial, fvalue

    def _apply_initial_params(self, initial: Mapping[str, Any]) -> None:
        model = self.model  # the model with the saved values accepted so far, checked as they accumulate
        for name, value in initial.items():
            reason, trial, fvalue = self._initial_refusal(model, name, value)
            if reason is not None:
                self.rejected_params.append((str(name), reason))
                continue
            model = trial
            self.set_raw(name, fvalue)
        for name, reason in self.rejected_params:  # logged once, by the STATUSTEXT
            self.outbox.statustext(mavlink.MAV_SEVERITY_WARNING, f"Param {name} refused: {reason}")

    def set_param(self, name: str, value: float) -> str | None:
        """Set a parameter as PARAM_SET does; return None when accepted or the reason it was refused."""
        spec = self.params_table.by_name.get(name)
        if spec is None:
            return "unknown parameter"
        reason = spec.check(value)
        if reason is not None:
            return reason
        value = float(value)
        if value == self.param(name):
            return None
        new_model = check_model = None
        if spec.model_path is not None:
            try:
                new_model = params_mod.model_with(self.model, spec, value)
            except (AttributeError, TypeError, ValueError) as exc:
                return str(exc)
            # the live speed (DO_CHANGE_SPEED) may differ from CRUISE_SPEED: check what will run
            speed = self.target_speed_m_s
            check_model = new_model if name == "CRUISE_SPEED" else model_at_speed(new_model, speed)
            reason = divergence_reason(check_model, self.dt_s)
            if reason is not None:
                return reason
        self.set_raw(name, value)
        self.params_version += 1
        if new_model is None:
            for listener in self.param_listeners:
                listener(name, value)
            return None
        if name == "CRUISE_SPEED":
            self.target_speed_m_s = value
        self.set_model(new_model)
        warning = oscillation_warning(check_model)
        if warning is not None:
            self.outbox.statustext(mavlink.MAV_SEVERITY_WARNING, warning)  # logged there, once
        return None

    def nav_params(self) -> NavParams:
        """The navigator's parameters from the parameter table."""
        return NavParams(
            wp_radius_m=self.param("WP_RADIUS"),
            loiter_radius_m=self.param("LOIT_RADIUS"),
            mission_done_mode="LOITER" if self.param("MIS_DONE_BEHAVE") == 1 else "HOLD",
            fence_action={0: "REPORT", 1: "RTL", 2: "HOLD"}[int(self.param("FENCE_ACTION"))],
            fence_enabled=self.param("FENCE_ENABLE") != 0,
        )

    def _restore_mission(self, saved: Mapping[str, Any] | None) -> MissionManager:
        """The mission manager with what ``saved`` holds; each list it cannot restore is left empty.

        Mission, fence and rally stand on their own (ArduPilot keeps them in separate storage), so one bad
        item costs its own list only. What was not restored is said in ``mission_restore_problems``, the
        log and a STATUSTEXT, so that the shell keeps the user's file before it saves over it.
        """
        compid = mavlink.MAV_COMP_ID_AUTOPILOT1
        ids: dict[str, Any] = dict(sysid=self.sysid, compid=compid, statustext=self.outbox.statustext_builder,
                                   faults=self.faults, link_time_scale=self.config.link_time_scale)
        if saved is None:
            return MissionManager(**ids)
        problems: list[str] = []
        manager: MissionManager | None
        try:
            manager = MissionManager.from_dict(dict(saved), problems=problems, **ids)
        except (TypeError, ValueError) as exc:  # MissionError is a ValueError
            problems = [f"saved mission store not restored: {exc}"]
            manager = None
        self.mission_restore_problems = problems
        for problem in problems:
            self.outbox.statustext(mavlink.MAV_SEVERITY_WARNING, problem)
        if manager is None:
            manager = MissionManager(**ids)
        return manager

    # --- model and speed ----------------------------------------------------------------------------------
    def set_model(self, model: Any) -> None:
        """Run ``model`` (at the commanded speed) from the next physics step on, at the speed the boat has
        (the paper's boat; a sailing boat keeps its own hull)."""
        self.model = model
        if not self.sailing:
            self.physics.set_model(model_at_speed(model, self.speed_m_s))  # type: ignore[attr-defined]

    def speed_divergence(self, speed_m_s: float) -> str | None:
        """Why sailing at ``speed_m_s`` would make the yaw model diverge (drag grows with speed), or None."""
        if self.sailing:
            return None  # the wind sets a sailing boat's speed, not a command
        return divergence_reason(model_at_speed(self.model, float(speed_m_s)), self.dt_s)

    def set_speed(self, speed_m_s: float) -> None:
        """Sail at ``speed_m_s`` (already checked with :meth:`speed_divergence`): the boat speeds up or
        slows down towards it."""
        if self.sailing:
            return  # no motor: the wind sets a sailing boat's speed
        before = self.target_speed_m_s
        self.target_speed_m_s = float(speed_m_s)
        self.set_model(model_at_speed(self.model, float(speed_m_s)))
        if self.target_speed_m_s == before:
            return
        # the loop's critical delay falls with speed: a faster boat may oscillate where the slower did not,
        # and that is said when it starts, as a parameter change past it says so
        warning = oscillation_warning(self.model)
        if warning is not None and oscillation_warning(model_at_speed(self.model, before)) is None:
            self.outbox.statustext(mavlink.MAV_SEVERITY_WARNING, warning)

    def drive_speed_m_s(self) -> float:
        """The speed the motor drives towards now: the commanded speed while armed, else rest."""
        return self.target_speed_m_s if self.armed else 0.0

    def _follow_speed(self) -> None:
        """Let the yaw model the physics runs follow the real speed (at a guidance tick, between chunks)."""
        physics = self.physics
        if physics.sailing:
            return
        v = physics.speed_m_s
        running = physics.model_speed_m_s  # type: ignore[attr-defined]
        if v != running and (v == self.drive_speed_m_s() or abs(v - running) > _MODEL_SPEED_STEP * max(
            self.target_speed_m_s, v
        )):
            physics.set_model(model_at_speed(self.model, v))  # type: ignore[attr-defined]

    # --- outputs ------------------------------------------------------------------------------------------
    def set_servo(self, channel: int, pwm: int) -> bool:
        """Move spare output ``channel`` to ``pwm`` (DO_SET_SERVO, as a command or a mission item)."""
        if channel in FUNCTION_CHANNELS or (self.sailing and channel == SAIL_CHANNEL):
            text = f"ServoRelayEvent: Channel {channel} is already in use"  # ArduPilot's words
            self.outbox.statustext(mavlink.MAV_SEVERITY_INFO, text)
            return False
        if not 1 <= channel <= SERVO_CHANNELS:
            return False
        self.servo_pwm[channel] = pwm
        return True

    def set_manual(self, right_fraction: float, now_s: float) -> None:
        """The pilot's rudder, -1 full left .. 1 full right, for RC_OVERRIDE_TIME."""
        right_fraction = min(1.0, max(-1.0, right_fraction))
        self.manual_rudder_left_deg = -right_fraction * self.param("RUDDER_LIMIT")
        self.manual_pwm = int(round(1500 + 500 * right_fraction))
        self.manual_until_s = now_s + self.link_s(self.param("RC_OVERRIDE_TIME"))
        self.guide_now()  # take effect from the next physics step

    def release_manual(self) -> None:
        """The pilot let go of the rudder: it centres."""
        self.manual_until_s = -math.inf
        self.manual_pwm = 1500

    def manual_rudder_at(self, t_s: float) -> float:
        """The pilot's rudder at ``t_s``, centred once the override has lapsed."""
        return self.manual_rudder_left_deg if t_s < self.manual_until_s else 0.0

    # --- physics ------------------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulated time the physics has reached."""
        return self.boot_s + self.steps * self.dt_s

    @property
    def north_m(self) -> float:
        """Position north of the first home, metres (the physics'); with :attr:`east_m`."""
        return self.physics.north_m

    @property
    def east_m(self) -> float:
        return self.physics.east_m

    @property
    def heading_cw_deg(self) -> float:
        """Compass heading now, degrees clockwise from north in [0, 360)."""
        return self.physics.heading_cw_deg

    @property
    def lat_lon_deg(self) -> tuple[float, float]:
        """Latitude and longitude of the boat now."""
        return self.plane.to_lat_lon(self.north_m, self.east_m)

    def guide_now(self) -> None:
        """Run guidance, and the navigator, at the next physics step: a command changed what to steer."""
        self._next_guidance_step = self.steps
        self.nav_ticks_left = 0

    def refresh_state(self, t_s: float) -> None:
        """Copy the physics into the :class:`~mavsail.vehicle.modes.BoatState` the modes read."""
        st = self.state
        physics = self.physics
        st.t_s = t_s
        st.y1_wfn_deg = physics.y1_wfn_deg
        st.rate_wfn_deg_s = physics.rate_wfn_deg_s
        st.heading_cw_deg = physics.heading_cw_deg
        st.north_m = physics.north_m
        st.east_m = physics.east_m
        st.speed_m_s = physics.speed_m_s
        self._state_steps = self.steps

    def told(self) -> None:
        """The boat was told something (a message, a parameter, a part's timer acted): the next guidance
        tick runs, whatever the last one said about the ticks after it."""
        self._steer = (*self._steer[:2], False)

    @staticmethod
    def _settled(physics: Any) -> bool:
        """The paper boat at its drive speed, with the model of that speed: nothing moves either."""
        return physics.speed_m_s == physics.drive_m_s == physics.model_speed_m_s

    def advance(self, now_s: float, guidance_tick: Callable[[float], Steer]) -> None:
        """Step physics in fixed steps up to ``now_s`` (time never runs backwards).

        ``guidance_tick(t_s)`` runs every guidance period, ``state`` refreshed to ``t_s`` first, and returns
        what to steer by until the next tick (a :data:`Steer`): ``(setpoint_wfn_deg, rudder_left_deg,
        steady)``, the paper's rudder law to a heading set point, or with a set point of None the rudder held
        at ``rudder_left_deg``. ``steady`` says the next ticks would return the same and do nothing else
        until the boat is told something (:meth:`told`: the vehicle calls it for every message, parameter
        set and part's timer that acts) or its lists change: they are skipped until then. Between two ticks
        the physics runs the chunk of steps in one call, with the motor's speed (the paper's boat) as the
        arming state gives it at the chunk's start.
        """
        if not now_s > self.last_now_s:  # also refuses NaN
            return
        self.last_now_s = now_s
        boot_s = self.boot_s
        dt = self.dt_s
        target = int((now_s - boot_s) / dt + 1e-9)
        steps = self.steps
        if target <= steps:
            return
        physics = self.physics
        run = physics.run
        paper = not physics.sailing
        every = self._guidance_every
        next_tick = self._next_guidance_step
        setpoint_wfn_deg, rudder_left_deg, steady = self._steer
        if steady and self._steady_serial != self.mission.serial:  # a list changed under the navigator
            steady = False
        physics.drive_m_s = self.drive_speed_m_s()  # only a tick changes it
        while steps < target:
            if steps >= next_tick:
                if not steady:
                    self.steps = steps
                    t_s = boot_s + steps * dt
                    if self._state_steps != steps:  # not yet copied at the end of the last advance
                        self.refresh_state(t_s)
                    self._steer = setpoint_wfn_deg, rudder_left_deg, steady = guidance_tick(t_s)
                    physics.drive_m_s = self.drive_speed_m_s()
                    if steady:
                        self._steady_serial = self.mission.serial
                next_tick = steps + every
                if paper and physics.speed_m_s != physics.model_speed_m_s:  # type: ignore[attr-defined]
                    self._follow_speed()  # the speed changed since the model was set
                if steady and paper and target - steps >= 2 * every and self._settled(physics):
                    # the ticks of the whole chunks ahead would be skipped and the speed stays: one call
                    count = (target - steps) // every
                    physics.run_chunks(count, every, setpoint_wfn_deg, rudder_left_deg)  # type: ignore
                    steps = next_tick = steps + count * every
                    continue
            n = (target if target < next_tick else next_tick) - steps
            run(n, setpoint_wfn_deg, rudder_left_deg)
            steps += n
        self.steps = steps
        self._next_guidance_step = next_tick
        self.refresh_state(boot_s + steps * dt)
