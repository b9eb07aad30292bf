"""The boat's physics behind one small interface the core steps: rudder or heading in, the boat's motion out.

Two boats implement :class:`BoatPhysics`:

- :class:`PaperPhysics`, the paper's boat: one :class:`mavsail.model.YawStepper` (its PD rudder law, delay
  line and noise) and constant-speed kinematics along the heading, exactly as the live boat always ran;
- :class:`SailingPhysics`, a sailing preset: :class:`mavsail.model.sailing.SailingBoatModel` in a
  :class:`mavsail.model.wind.WindField`, its rudder from a PD heading law on the sailing hull, its mainsheet
  from the autopilot (:attr:`SailingPhysics.sheet_deg`).

The core calls :meth:`BoatPhysics.run` once per chunk of steps between two guidance ticks, with either a
heading set point (the paper's y1, degrees west of north) or a rudder angle held over the chunk.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

from mavsail import angles
from mavsail.model import YawStepper
from mavsail.model.sailing import SailingBoatModel, SailState
from mavsail.model.wind import Current, WindField

#: first-order time constants of the paper boat's speed, seconds: towards the commanded speed while armed,
#: and down to rest when disarmed (the motor stops). Measured on ArduPilot's SITL motorboat (CRUISE_SPEED 5):
#: armed in GUIDED it reached 95% of 5 m/s about 5.7 s after it started to move (a ramp limited by
#: ATC_ACCEL_MAX 1 m/s^2), which a first-order rise with 2 s matches (95% in 3 tau = 6 s); disarmed at
#: 5 m/s it lost 63% of its speed in 1.25 s (its drag is quadratic, so the last 0.2 m/s lasts longer).
SPEED_RISE_TAU_S = 2.0
SPEED_COAST_TAU_S = 1.25
#: below this the speed is taken as reached (the first-order approach never quite gets there)
_SPEED_SNAP_M_S = 0.005


class BoatPhysics(Protocol):
    """What the core steps and reads. Headings are the paper's y1 (degrees west of north, continuous)."""

    sailing: bool
    north_m: float
    east_m: float
    #: the speed the motor drives towards, m/s (the core sets it before each chunk; a sailing boat has no
    #: motor and ignores it)
    drive_m_s: float

    @property
    def y1_wfn_deg(self) -> float: ...

    @property
    def rate_wfn_deg_s(self) -> float: ...

    @property
    def heading_cw_deg(self) -> float:
        """The compass heading of ``y1_wfn_deg``, degrees clockwise from north in [0, 360)."""

    @property
    def rudder_left_deg(self) -> float: ...

    @property
    def speed_m_s(self) -> float:
        """Speed through the water, m/s."""

    def ground_velocity_ne_m_s(self) -> tuple[float, float]:
        """Velocity over the ground (north, east), m/s."""

    def ground_speed_m_s(self) -> float:
        """Speed over the ground, m/s."""

    def course_cw_deg(self) -> float:
        """Course over the ground, compass degrees in [0, 360)."""

    def roll_deg(self) -> float:
        """Roll (heel), degrees, positive to starboard."""

    def run(self, n: int, setpoint_wfn_deg: float | None, rudder_left_deg: float) -> None:
        """Advance ``n`` steps steering to ``setpoint_wfn_deg``, or holding ``rudder_left_deg`` if None."""


class PaperPhysics:
    """The paper's boat: the yaw stepper, and the position moved at ``speed_m_s`` along the heading.

    Between two guidance ticks the set point or rudder is fixed, so the steps run in a tight loop and the
    position moves once per chunk along the chunk's mean heading (the midpoint rule: for a 20 ms chunk the
    error against per-step integration is below a millimetre at this boat's turn rates). The speed follows
    ``drive_m_s`` with a first-order lag (:data:`SPEED_RISE_TAU_S` up, :data:`SPEED_COAST_TAU_S` down).
    """

    sailing = False

    def __init__(self, stepper: YawStepper, speed_m_s: float, dt_s: float) -> None:
        #: the yaw stepper, stepped by :meth:`run` only and given a new model by :meth:`set_model` only
        self.stepper = stepper
        self.speed_m_s = float(speed_m_s)
        self.drive_m_s = float(speed_m_s)
        self.dt_s = dt_s
        self.north_m = 0.0
        self.east_m = 0.0
        #: the stepper's heading and yaw rate, copied after each :meth:`run` (read many times between two),
        #: and the heading as a compass heading, converted once per run for all its readers
        self.y1_wfn_deg = stepper.y1_wfn_deg
        self.rate_wfn_deg_s = stepper.rate_wfn_deg_s
        self.heading_cw_deg = angles.y1_wfn_to_heading_cw_deg(self.y1_wfn_deg)
        #: the speed of the model the stepper runs, m/s
        self.model_speed_m_s = stepper.model.boat.speed_m_s

    def set_model(self, model: Any) -> None:
        """Run ``model`` (a YawModel) from the next step on."""
        self.stepper.set_model(model)
        self.model_speed_m_s = model.boat.speed_m_s

    @property
    def rudder_left_deg(self) -> float:
        return self.stepper.rudder_left_deg

    def ground_velocity_ne_m_s(self) -> tuple[float, float]:
        h = math.radians(self.heading_cw_deg)
        v = self.speed_m_s
        return v * math.cos(h), v * math.sin(h)

    def ground_speed_m_s(self) -> float:
        return self.speed_m_s

    def course_cw_deg(self) -> float:
        return self.heading_cw_deg

    def roll_deg(self) -> float:
        return 0.0

    def run(self, n: int, setpoint_wfn_deg: float | None, rudder_left_deg: float) -> None:
        self.run_chunks(1, n, setpoint_wfn_deg, rudder_left_deg)

    def run_chunks(self, count: int, n: int, setpoint_wfn_deg: float | None, rudder_left_deg: float) -> None:
        """``count`` chunks of ``n`` steps, the position moved once per chunk: ``count`` calls of :meth:`run`
        in one (the core runs a stretch of chunks whose guidance ticks it skips this way)."""
        stepper = self.stepper
        if setpoint_wfn_deg is None:
            step, command = stepper.run_rudder, rudder_left_deg
        else:
            step, command = stepper.run, setpoint_wfn_deg
        y1_end = self.y1_wfn_deg  # the stepper's, copied at the end of the last run
        north, east = self.north_m, self.east_m
        duration_s = self.dt_s * n
        for _ in range(count):
            y1_start = y1_end
            step(command, n)
            y1_end = stepper.y1_wfn_deg
            # y1 is continuous, so the mean of the two ends is the mean heading of the chunk
            h = math.radians(angles.y1_wfn_to_heading_cw_deg(0.5 * (y1_start + y1_end)))
            run_m = self._run_m(duration_s)
            north += run_m * math.cos(h)
            east += run_m * math.sin(h)
        self.north_m, self.east_m = north, east
        self.y1_wfn_deg = y1_end
        self.rate_wfn_deg_s = stepper.rate_wfn_deg_s
        self.heading_cw_deg = angles.y1_wfn_to_heading_cw_deg(y1_end)

    def _run_m(self, duration_s: float) -> float:
        """Distance run in ``duration_s`` as the speed moves towards the drive (exact for a first-order
        lag), the speed updated to its value at the end."""
        v0 = self.speed_m_s
        drive = self.drive_m_s
        if v0 == drive:
            return v0 * duration_s
        tau = SPEED_RISE_TAU_S if drive > v0 else SPEED_COAST_TAU_S
        decay = math.exp(-duration_s / tau)
        v1 = drive + (v0 - drive) * decay
        self.speed_m_s = drive if abs(v1 - drive) < _SPEED_SNAP_M_S else v1
        return drive * duration_s + (v0 - drive) * tau * (1.0 - decay)


#: the sailing hull's heading law: rudder (deg) per degree of heading error
SAIL_HELM_GAIN = 3.0
#: the heading loop's damping ratio: with Nomoto's T r' + r = K rudder and the rudder
#: ``gain * error - damping * r``, the loop is T e'' + (1 + K damping) e' + K gain e = 0, so the damping that
#: gives this ratio is (2 ratio sqrt(gain K T) - 1) / K; K T does not depend on the speed and K grows with it,
#: so the damping is scheduled on the speed (as a helmsman eases the tiller's checking when the boat is
#: quick). Critically damped, a turn onto a close-hauled heading does not swing back past it into the wind.
SAIL_HELM_DAMPING_RATIO = 1.0
#: the speed below which the damping stops growing (a boat stopped in irons has no steerage to damp)
SAIL_HELM_MIN_SPEED_M_S = 1.0


class SailingPhysics:
    """A sailing preset in a wind field; ``sheet_deg`` is the mainsheet the autopilot sets (deg of boom)."""

    sailing = True

    def __init__(self, preset: Any, wind: WindField, heading_cw_deg: float, dt_s: float) -> None:
        self.preset = preset
        self.wind = wind
        self.dt_s = dt_s
        self.boat = SailingBoatModel(preset, wind, heading_cw_deg=heading_cw_deg)
        self.sheet_deg = float(preset.hull.boom_max_deg)
        self.drive_m_s = 0.0  # no motor
        self.north_m = 0.0
        self.east_m = 0.0
        #: the model's heading, yaw rate and speed through the water, copied after each :meth:`run` (read
        #: many times between two), and the heading as a compass heading
        self.y1_wfn_deg = self.boat.y1_wfn_deg
        self.heading_cw_deg = angles.y1_wfn_to_heading_cw_deg(self.y1_wfn_deg)
        self.rate_wfn_deg_s = self.boat.rate_wfn_deg_s
        self.speed_m_s = self.boat.speed_through_water_m_s
        self._ground_velocity: tuple[float, float] | None = None
        k_per_m_s, t_m_s = preset.hull.nomoto(1.0)  # K = k_per_m_s V, T = t_m_s / V
        #: the yaw-rate damping (s of rudder degree per deg/s) times the speed, m
        ratio = SAIL_HELM_DAMPING_RATIO
        self._damping_m = (2.0 * ratio * math.sqrt(SAIL_HELM_GAIN * k_per_m_s * t_m_s) - 1.0) / k_per_m_s

    @property
    def state(self) -> SailState:
        """The sailing model's state after the last step (apparent wind, heel, boom ...)."""
        return self.boat.state

    @property
    def rudder_left_deg(self) -> float:
        return self.boat.rudder_left_deg

    def ground_velocity_ne_m_s(self) -> tuple[float, float]:
        velocity = self._ground_velocity
        if velocity is None:  # first read since the last run: the helm and telemetry read it in one tick
            velocity = self._ground_velocity = self.boat.ground_velocity_ne_m_s()
        return velocity

    def ground_speed_m_s(self) -> float:
        return self.boat.sog_m_s

    def course_cw_deg(self) -> float:
        return self.boat.cog_cw_deg

    def roll_deg(self) -> float:
        return self.boat.roll_deg

    def run(self, n: int, setpoint_wfn_deg: float | None, rudder_left_deg: float) -> None:
        boat = self.boat
        if setpoint_wfn_deg is not None:
            error = setpoint_wfn_deg - self.y1_wfn_deg
            speed = self.speed_m_s
            # the yaw-rate damping at this speed (rudder deg per deg/s): scheduled on the speed through the
            # water, held below SAIL_HELM_MIN_SPEED_M_S
            speed_abs = abs(speed)
            damping = self._damping_m / (SAIL_HELM_MIN_SPEED_M_S if SAIL_HELM_MIN_SPEED_M_S > speed_abs
                                         else speed_abs)
            rudder_left_deg = SAIL_HELM_GAIN * error - damping * self.rate_wfn_deg_s
            if speed < 0.0:
                rudder_left_deg = -rudder_left_deg  # going astern (in irons) the rudder works the other way
        boat.advance_steps(n, self.dt_s, rudder_left_deg, self.sheet_deg)
        self._ground_velocity = None
        self.north_m, self.east_m = boat.north_m, boat.east_m
        self.y1_wfn_deg = y1 = boat.y1_wfn_deg
        self.heading_cw_deg = angles.y1_wfn_to_heading_cw_deg(y1)
        self.rate_wfn_deg_s = boat.rate_wfn_deg_s
        self.speed_m_s = boat.speed_through_water_m_s

    def set_wind(self, direction_from_deg: float, speed_m_s: float) -> None:
        """The base true wind from now on (a live parameter)."""
        self.wind.set_base(direction_from_deg, speed_m_s)

    def set_current(self, set_deg: float, drift_m_s: float) -> None:
        """The surface current from now on (a live parameter)."""
        self.wind.set_current(Current(set_deg=set_deg, drift_m_s=drift_m_s))
