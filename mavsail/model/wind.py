"""Wind and water for the sailing boat: true wind with seeded gusts and shifts, scheduled changes, current.

The true wind is given over the ground, meteorologically: ``direction_from_deg`` is where it blows
from (0 = from the north, clockwise), ``speed_m_s`` its speed. On top of the base wind two independent
Ornstein-Uhlenbeck processes act, each with a standard deviation and a correlation time:

- gusts: ``speed = base_speed + g``, ``g`` an OU process of std ``gust_std_m_s`` and correlation time
  ``gust_tau_s`` (the speed is floored at 0);
- shifts: ``direction = base_direction + s``, ``s`` of std ``shift_std_deg`` and time ``shift_tau_s``.

Each is advanced by the exact OU transition over a step of ``dt``:
``x <- x * exp(-dt / tau) + std * sqrt(1 - exp(-2 dt / tau)) * N(0, 1)``, so its statistics do not
depend on the step size. The normal draws come from the injected ``numpy.random.Generator`` in blocks,
so a step costs a few plain-float operations. A schedule of ``(t_s, direction_from_deg, speed_m_s)``
steps replaces the base wind at those times.

The surface current moves the water over the ground: ``set_deg`` is where it flows TO (clockwise from
north) and ``drift_m_s`` its speed. The boat sails through the water, so the wind it feels is the
wind over the water, the true wind less the current (``wind_over_water``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

# the model parameters' own checks, so a bad wind reads like a bad boat
from mavsail.model.params import ParameterError, _finite, _finite_nonneg, _finite_pos, _require

__all__ = ["Wind", "Current", "WindField", "OrnsteinUhlenbeck", "wind_over_water"]

_DEG = math.pi / 180.0
_BLOCK = 256


@dataclass(frozen=True)
class Wind:
    """Base true wind and its random processes (all >= 0; a tau of 0 with a std of 0 means off)."""

    direction_from_deg: float = 0.0
    speed_m_s: float = 0.0
    gust_std_m_s: float = 0.0
    gust_tau_s: float = 10.0
    shift_std_deg: float = 0.0
    shift_tau_s: float = 120.0
    schedule: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        d = self.direction_from_deg
        _require(_finite(d), Wind, "direction_from_deg", "finite", d)
        _finite_nonneg(self, ("speed_m_s", "gust_std_m_s", "shift_std_deg"))
        _finite_pos(self, ("gust_tau_s", "shift_tau_s"))
        last = -math.inf
        _require(isinstance(self.schedule, (list, tuple)), Wind, "schedule", "a list of steps", self.schedule)
        for i, step in enumerate(self.schedule):
            ok = (isinstance(step, (list, tuple)) and len(step) == 3 and all(_finite(x) for x in step)
                  and step[0] >= last and step[2] >= 0.0)
            _require(ok, Wind, f"schedule[{i}]", "(t_s >= previous t_s, direction_from_deg, speed_m_s >= 0)",
                     step)
            last = step[0]
        # plain float tuples (a scenario file gives lists; numpy scalars would slow the step)
        object.__setattr__(self, "schedule", tuple(tuple(float(x) for x in s) for s in self.schedule))


@dataclass(frozen=True)
class Current:
    """Surface current: ``set_deg`` where it flows to (clockwise from north), ``drift_m_s`` its speed."""

    set_deg: float = 0.0
    drift_m_s: float = 0.0

    def __post_init__(self) -> None:
        _require(_finite(self.set_deg), Current, "set_deg", "finite", self.set_deg)
        _finite_nonneg(self, ("drift_m_s",))

    @property
    def north_east_m_s(self) -> tuple[float, float]:
        """Water velocity over the ground (north, east), m/s."""
        a = self.set_deg * _DEG
        return self.drift_m_s * math.cos(a), self.drift_m_s * math.sin(a)


class OrnsteinUhlenbeck:
    """A zero-mean OU process with standard deviation ``std`` and correlation time ``tau_s``."""

    def __init__(self, std: float, tau_s: float, rng: np.random.Generator | None) -> None:
        self.std = float(std)
        self.tau_s = float(tau_s)
        self.value = 0.0
        self._rng = rng
        self._draws: list[float] = []
        self._dt = -1.0
        self._a = 0.0
        self._b = 0.0

    def advance(self, dt_s: float) -> float:
        """Advance by ``dt_s`` and return the new value (0 if the std is 0)."""
        if self.std == 0.0:
            return 0.0
        if dt_s != self._dt:
            self._dt = dt_s
            self._a = math.exp(-dt_s / self.tau_s)
            self._b = self.std * math.sqrt(1.0 - self._a * self._a)
        if not self._draws:
            if self._rng is None:
                raise ParameterError("a wind process with a std > 0 needs an rng (numpy.random.Generator)")
            self._draws = self._rng.standard_normal(_BLOCK).tolist()
        self.value = self.value * self._a + self._b * self._draws.pop()
        return self.value


class WindField:
    """The wind over the ground at the boat, advanced step by step (seeded, no clock).

    Parameters
    ----------
    wind : Wind
        Base wind, its gusts and shifts and the schedule of changes.
    current : Current
        The surface current.
    rng : numpy.random.Generator, optional
        Source of the gust and shift draws; needed only when a std is > 0. The gust process draws
        first from it, then the shift process, each in blocks of 256.
    """

    def __init__(self, wind: Wind | None = None, current: Current | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self.wind = wind if wind is not None else Wind()
        self.current = current if current is not None else Current()
        if not isinstance(self.wind, Wind) or not isinstance(self.current, Current):
            raise ParameterError("WindField needs a Wind and a Current")
        #: the current's (north, east) velocity, m/s, kept so a step needs no trigonometry for it
        self.current_north_east_m_s = self.current.north_east_m_s
        self._gust = OrnsteinUhlenbeck(self.wind.gust_std_m_s, self.wind.gust_tau_s, rng)
        self._shift = OrnsteinUhlenbeck(self.wind.shift_std_deg, self.wind.shift_tau_s, rng)
        self._base_dir = float(self.wind.direction_from_deg)
        self._base_speed = float(self.wind.speed_m_s)
        self._next = 0
        self.t_s = 0.0
        self.direction_from_deg = self._base_dir
        self.speed_m_s = self._base_speed
        self._apply_schedule()

    def _apply_schedule(self) -> None:
        sched = self.wind.schedule
        # within a nanosecond counts as reached: a time summed from steps of 0.01 falls short of 10.0
        while self._next < len(sched) and sched[self._next][0] <= self.t_s + 1e-9:
            _, self._base_dir, self._base_speed = sched[self._next]
            self._next += 1
        self._next_change_s = sched[self._next][0] if self._next < len(sched) else math.inf
        self.direction_from_deg = self._base_dir + self._shift.value
        s = self._base_speed + self._gust.value
        self.speed_m_s = s if s > 0.0 else 0.0

    def advance(self, dt_s: float) -> tuple[float, float]:
        """Advance by ``dt_s``; return the true wind (direction_from_deg, speed_m_s) at the new time."""
        self.t_s += dt_s
        if self._gust.std == 0.0 and self._shift.std == 0.0 and self.t_s + 1e-9 < self._next_change_s:
            # a steady wind: nothing moves, so the values _apply_schedule would compute are those it last did
            return self.direction_from_deg, self.speed_m_s
        gust = self._gust
        shift = self._shift
        gust.advance(dt_s)
        shift.advance(dt_s)
        if self.t_s + 1e-9 >= self._next_change_s:
            self._apply_schedule()
        else:  # no scheduled change due: what _apply_schedule would set, without its search
            self.direction_from_deg = self._base_dir + shift.value
            s = self._base_speed + gust.value
            self.speed_m_s = s if s > 0.0 else 0.0
        return self.direction_from_deg, self.speed_m_s

    def set_base(self, direction_from_deg: float, speed_m_s: float) -> None:
        """Replace the base wind now (a live parameter change); gusts and shifts carry on."""
        if not (_finite(direction_from_deg) and _finite(speed_m_s) and speed_m_s >= 0.0):
            raise ParameterError(f"wind must be finite with speed >= 0, got {direction_from_deg!r}, "
                                 f"{speed_m_s!r}")
        self._base_dir = float(direction_from_deg)
        self._base_speed = float(speed_m_s)
        self._apply_schedule()

    def set_gusts(self, std_m_s: float, tau_s: float) -> None:
        """Change the gusts' standard deviation and correlation time now (the gust itself carries on)."""
        if not (_finite(std_m_s) and std_m_s >= 0.0 and _finite(tau_s) and tau_s > 0.0):
            raise ParameterError(f"gusts need a std >= 0 and a tau > 0, got {std_m_s!r}, {tau_s!r}")
        if std_m_s == self._gust.std and tau_s == self._gust.tau_s:
            return
        if std_m_s > 0.0 and self._gust._rng is None:
            raise ParameterError("gusts with a std > 0 need the WindField built with an rng")
        self._gust.std = float(std_m_s)
        self._gust.tau_s = float(tau_s)
        self._gust._dt = -1.0  # recompute the transition at the next step

    def set_current(self, current: Current) -> None:
        """Replace the current now."""
        if not isinstance(current, Current):
            raise ParameterError(f"current must be a Current, got {type(current).__name__}")
        self.current = current
        self.current_north_east_m_s = current.north_east_m_s


def wind_over_water(direction_from_deg: float, speed_m_s: float,
                    current_north_east_m_s: Sequence[float]) -> tuple[float, float]:
    """The wind the water feels, (direction_from_deg, speed_m_s): the ground wind less the current."""
    a = direction_from_deg * _DEG
    # the air moves towards direction + 180: velocity = -speed * (cos a, sin a)
    vn = -speed_m_s * math.cos(a) - current_north_east_m_s[0]
    ve = -speed_m_s * math.sin(a) - current_north_east_m_s[1]
    s = math.hypot(vn, ve)
    if s == 0.0:
        return direction_from_deg, 0.0
    return math.atan2(-ve, -vn) / _DEG % 360.0, s
