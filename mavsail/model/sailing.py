"""A boat that sails: surge from a polar, sail trim, leeway, heel, current, and the paper's yaw equation.

Frames: north/east over the ground; the body frame has x forward and y to starboard. Angles of the
wind relative to the boat are signed, positive when the wind comes over the starboard side. Headings
are clockwise from north; inside, the yaw is integrated as the paper's y1 (degrees west of north) with
the rudder positive to the left, so the paper's boat can be reproduced bit for bit.

Per step of ``dt`` (all forces from the state at the step's start):

1. the rudder moves toward its command at most ``rudder_rate_deg_s * dt`` (stop at the limit);
2. the wind over the water is the true wind less the current; the apparent wind is that less the
   boat's velocity through the water (surge ``u`` and leeway drift ``v``);
3. the polar gives the speed ``u_p`` for the true wind angle off the heading and the true wind speed;
4. the sheet lets the boom out to ``min(sheet, |AWA|, boom_max)``; the angle of attack is
   ``|AWA| - boom``; from lift and drag coefficients of that angle the drive coefficient
   ``C_L sin|AWA| - C_D cos|AWA|`` over its value at the ideal attack is the trim efficiency ``eta``;
5. surge: ``m (1 + a) du/dt = eta (R(u_p) - W(u_p)) - R(u) + W(u) - D_rudder(u)`` with hull resistance
   ``R(u) = 0.5 rho_w S C_T u|u|`` (times a factor astern), windage ``W`` and rudder drag ``D_rudder``; at
   ``u = u_p`` with the sail trimmed the force is zero, so the steady speed is the polar's, and the
   time constant ``m (1 + a) / (rho_w S C_T u)`` follows from the mass;
6. side force ``C_L cos|AWA| + C_D sin|AWA|`` heels the boat against ``m g GM`` (capped smoothly at
   ``heel_max`` as a crew depowers) and is carried by the keel: the drift ``v`` solves
   ``0.5 rho_w A_lat (a_lat |u| v + C_lat v^2) = F_side``, the leeway is ``atan(v / |u|)``;
7. yaw: the paper's equation with ``V = u``, classical RK4 with the rudder held over the step
   (the arithmetic of ``YawStepper.step_rudder``); position by the step's mean heading, plus the current.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from math import atan, atan2, cos, hypot, sin, sqrt, tan, tanh

from mavsail.angles import wrap_360, y1_wfn_to_heading_cw_deg
from mavsail.model.boats import BoatPreset, YawHull
from mavsail.model.params import Boat, ParameterError
from mavsail.model.wind import WindField

__all__ = ["SailState", "SailingBoatModel", "apparent_wind", "ideal_sheet_deg", "KN_M_S"]

_DEG = math.pi / 180.0
_G = 9.80665
#: One knot in m/s.
KN_M_S = 1852.0 / 3600.0
# the yaw damping uses at least this speed, so a boat stopped in irons does not spin for ever
_MIN_DAMP_SPEED_M_S = 0.3
#: floats as their bytes: equal bytes are the same float bit for bit (0.0 and -0.0 differ, as in the sums);
#: a step's inputs (dt, rudder command, sheet, wind direction and speed, current north and east) and its
#: state (surge, drift, y1, yaw rate, rudder)
_pack_inputs = struct.Struct("<7d").pack
_pack_state = struct.Struct("<5d").pack


@dataclass(frozen=True, slots=True)
class SailState:
    """The sailing boat after a step. Wind angles are signed, positive = wind over the starboard side."""

    t_s: float
    north_m: float
    east_m: float
    heading_cw_deg: float
    yaw_rate_cw_deg_s: float
    rudder_left_deg: float
    boom_deg: float
    speed_through_water_m_s: float
    leeway_deg: float
    sog_m_s: float
    cog_cw_deg: float
    heel_deg: float
    roll_deg: float
    aws_m_s: float
    awa_deg: float
    tws_m_s: float
    twd_from_deg: float
    twa_deg: float
    polar_speed_m_s: float
    sail_efficiency: float


def apparent_wind(tws: float, twa_deg: float, boat_speed: float) -> tuple[float, float]:
    """Apparent wind (speed in the unit of the inputs, angle deg) for a boat sailing straight at a TWA."""
    a = twa_deg * _DEG
    x = tws * cos(a) + boat_speed  # along the bow, from ahead
    y = tws * sin(a)
    return hypot(x, y), atan2(y, x) / _DEG


def ideal_sheet_deg(awa_deg: float, ideal_attack_deg: float, boom_max_deg: float = 90.0) -> float:
    """The sheet (boom) angle that sets the sail at its ideal angle of attack: ``|AWA| - ideal``, clamped."""
    b = abs(awa_deg) - ideal_attack_deg
    return 0.0 if b < 0.0 else (boom_max_deg if b > boom_max_deg else b)


class SailingBoatModel:
    """One sailing boat, stepped by ``step(dt_s, rudder_left_deg, sheet_deg)``.

    Parameters
    ----------
    preset : BoatPreset
        Hull and polar (``load_boat_text``).
    wind : WindField, optional
        Wind and current; calm and slack water if omitted.
    heading_cw_deg, speed_m_s, north_m, east_m, t_s : float
        Initial heading, surge speed through the water, position and time.
    fixed_speed_m_s : float, optional
        Hold the surge speed at this value (towed or motoring: the manoeuvring tests, and the paper's
        boat); the polar, sail and leeway then do not act.
    paper_boat : Boat, optional
        With ``fixed_speed_m_s`` and no wind: use the paper's boat for the yaw equation, read as the
        paper's code reads it, with no rudder rate limit (``preset`` may then be None).
    """

    def __init__(self, preset: BoatPreset | None, wind: WindField | None = None, *,
                 heading_cw_deg: float = 0.0, speed_m_s: float = 0.0, north_m: float = 0.0,
                 east_m: float = 0.0, t_s: float = 0.0, fixed_speed_m_s: float | None = None,
                 paper_boat: Boat | None = None, rudder_limit_deg: float | None = None) -> None:
        for name, v in (("heading_cw_deg", heading_cw_deg), ("speed_m_s", speed_m_s), ("north_m", north_m),
                        ("east_m", east_m), ("t_s", t_s)):
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ParameterError(f"{name} must be a finite number, got {v!r}")
        if wind is not None and not isinstance(wind, WindField):
            raise ParameterError(f"wind must be a WindField, got {type(wind).__name__}")
        if paper_boat is not None:
            if fixed_speed_m_s is None or wind is not None:
                raise ParameterError("paper_boat needs fixed_speed_m_s and no wind (that boat does not sail)")
            self._yaw = YawHull.from_paper(paper_boat)
            self._rate = math.inf
            self._lim = 35.0 if rudder_limit_deg is None else float(rudder_limit_deg)
        elif isinstance(preset, BoatPreset):
            self._yaw = preset.hull.yaw()
            self._rate = preset.hull.rudder_rate_deg_s
            self._lim = preset.hull.rudder_limit_deg if rudder_limit_deg is None else float(rudder_limit_deg)
        else:
            raise ParameterError("SailingBoatModel needs a BoatPreset (or paper_boat with a fixed speed)")
        lim = rudder_limit_deg
        if lim is not None and not (math.isfinite(lim) and 0.0 < lim <= 90.0):
            raise ParameterError(f"rudder_limit_deg must be in (0, 90], got {rudder_limit_deg!r}")
        if fixed_speed_m_s is not None and not (math.isfinite(fixed_speed_m_s) and fixed_speed_m_s >= 0.0):
            raise ParameterError(f"fixed_speed_m_s must be a finite number >= 0, got {fixed_speed_m_s!r}")
        self.preset = preset
        self.wind = wind
        self._fixed = None if fixed_speed_m_s is None else float(fixed_speed_m_s)
        self._t = float(t_s)
        self._y1 = -float(heading_cw_deg)
        self._r = 0.0
        self._u = float(speed_m_s) if self._fixed is None else self._fixed
        self._v = 0.0
        self._n = float(north_m)
        self._e = float(east_m)
        self._rud = 0.0
        self._c_acc = self._yaw.accel_coeff
        self._c_damp = self._yaw.damp_coeff
        self._drag = self._yaw.drag_coeff
        if preset is not None:
            self._configure_hull(preset)
        h0 = heading_cw_deg * _DEG
        self._vn = self._u * cos(h0)
        self._ve = self._u * sin(h0)
        self._env: tuple[float, ...] = (0.0,) * 9
        #: the packed inputs of the last step when it left the state as it found it (a fixed point)
        self._still: bytes | None = None
        self._state_cache: SailState | None = None

    def _configure_hull(self, preset: BoatPreset) -> None:
        h = preset.hull
        self._polar = preset.polar
        self._m_eff = h.mass_kg * (1.0 + h.surge_added_mass_fraction)
        self._k_res = 0.5 * h.water_density_kg_m3 * h.wetted_area_m2 * h.resistance_coeff
        self._astern = h.astern_resistance_factor
        self._k_rud = 0.5 * h.water_density_kg_m3 * h.rudder_area_m2 * h.rudder_drag_coeff
        self._k_wind = 0.5 * h.air_density_kg_m3 * h.windage_area_m2
        self._q_sail = 0.5 * h.air_density_kg_m3 * h.sail_area_m2
        self._rm = h.mass_kg * _G * h.metacentric_height_m  # righting moment per radian, N m
        self._arm = h.heeling_arm_m
        self._phi_max = h.heel_max_deg * _DEG
        self._q_lat = 0.5 * h.water_density_kg_m3 * h.lateral_area_m2
        self._a_lat = h.lateral_lift_slope
        self._c_lat = h.lateral_drag_coeff
        self._ideal = h.ideal_attack_deg
        self._cl_max = h.sail_lift_max
        self._cd_min = h.sail_drag_min
        self._cd_span = h.sail_drag_max - h.sail_drag_min
        self._boom_max = h.boom_max_deg
        #: the coefficients at the ideal attack, the usual reference of the trim efficiency
        self._ideal_coeffs = self._coeffs(self._ideal)
        nan = math.nan  # never equal to anything: the first step computes
        self._memo_twa = self._memo_tws = self._memo_awa = self._memo_sheet = nan
        self._memo_up = 0.0
        #: the wind's and the current's floats the air's velocity over the water was last worked out from
        self._memo_wdir = self._memo_wspd = self._memo_cn = self._memo_ce = None
        self._memo_air = (0.0, 0.0)
        self._memo_sail = (0.0, 0.0, 0.0)

    # ------------------------------------------------------------------ read-only state
    @property
    def t_s(self) -> float:
        """Simulated time, s."""
        return self._t

    @property
    def y1_wfn_deg(self) -> float:
        """Heading as the paper's y1: degrees west of north, continuous (not wrapped)."""
        return self._y1

    @property
    def rate_wfn_deg_s(self) -> float:
        """Yaw rate in the paper's sense (counter-clockwise positive), deg/s."""
        return self._r

    @property
    def north_m(self) -> float:
        """Position north of the start, m."""
        return self._n

    @property
    def east_m(self) -> float:
        """Position east of the start, m."""
        return self._e

    @property
    def speed_through_water_m_s(self) -> float:
        """Surge speed through the water now, m/s (``state.speed_through_water_m_s`` without the state)."""
        return self._u

    # the fields of ``state`` a caller reads every tick, each without building the state (the same numbers)
    @property
    def heading_cw_deg(self) -> float:
        """Compass heading now, degrees in [0, 360)."""
        return y1_wfn_to_heading_cw_deg(self._y1)

    @property
    def rudder_left_deg(self) -> float:
        """The rudder's angle now, degrees, positive left."""
        return self._rud

    @property
    def awa_deg(self) -> float:
        """Apparent wind angle at the last step, degrees, positive over starboard."""
        return self._env[3]

    @property
    def roll_deg(self) -> float:
        """Roll (heel) at the last step, degrees, positive to starboard."""
        return self._env[1] / _DEG

    @property
    def heel_deg(self) -> float:
        """Heel at the last step, degrees (>= 0)."""
        return abs(self._env[1]) / _DEG

    @property
    def sog_m_s(self) -> float:
        """Speed over the ground, m/s."""
        return hypot(self._vn, self._ve)

    @property
    def cog_cw_deg(self) -> float:
        """Course over the ground, compass degrees in [0, 360) (the heading when not moving)."""
        vn, ve = self._vn, self._ve
        if vn != 0.0 or ve != 0.0:
            return wrap_360(atan2(ve, vn) / _DEG)
        return y1_wfn_to_heading_cw_deg(self._y1)

    def ground_velocity_ne_m_s(self) -> tuple[float, float]:
        """(north, east) over the ground, m/s, as ``sog_m_s`` along ``cog_cw_deg`` (the same bits as from
        those two, which the reports give, not the raw components)."""
        vn, ve = self._vn, self._ve
        sog = hypot(vn, ve)
        if vn != 0.0 or ve != 0.0:
            h = wrap_360(atan2(ve, vn) / _DEG) * _DEG
        else:
            h = y1_wfn_to_heading_cw_deg(self._y1) * _DEG
        return sog * cos(h), sog * sin(h)

    # ------------------------------------------------------------------ physics
    def _coeffs(self, attack_deg: float) -> tuple[float, float]:
        """Sail lift and drag coefficients at an angle of attack (deg, >= 0)."""
        if attack_deg <= 0.0:
            return 0.0, self._cd_min
        ideal = self._ideal
        if attack_deg <= ideal:
            cl = self._cl_max * sin(0.5 * math.pi * attack_deg / ideal)
        elif attack_deg < 90.0:
            cl = self._cl_max * cos(0.5 * math.pi * (attack_deg - ideal) / (90.0 - ideal))
        else:
            cl = 0.0
        s = sin(attack_deg * _DEG)
        return cl, self._cd_min + self._cd_span * s * s

    def _sail(self, awa_abs_deg: float, sheet_deg: float) -> tuple[float, float, float]:
        """(boom_deg, trim efficiency eta, side-force coefficient) for |AWA| and the sheet."""
        bmax = self._boom_max
        boom = sheet_deg if sheet_deg < awa_abs_deg else awa_abs_deg
        if boom > bmax:
            boom = bmax
        if boom < 0.0:
            boom = 0.0
        b = awa_abs_deg * _DEG
        sb = sin(b)
        cb = cos(b)
        cl, cd = self._coeffs(awa_abs_deg - boom)
        drive = cl * sb - cd * cb
        ref_attack = self._ideal
        lo = awa_abs_deg - bmax
        if ref_attack < lo:
            ref_attack = lo
        if ref_attack > awa_abs_deg:
            ref_attack = awa_abs_deg
        rcl, rcd = self._ideal_coeffs if ref_attack == self._ideal else self._coeffs(ref_attack)
        ref = rcl * sb - rcd * cb
        eta = drive / ref if ref > 1e-9 and drive > 0.0 else 0.0
        return boom, (1.0 if eta > 1.0 else eta), cl * cb + cd * sb

    def step(self, dt_s: float, rudder_left_deg: float, sheet_deg: float = 0.0) -> SailState:
        """Advance ``dt_s`` with the rudder commanded to ``rudder_left_deg`` and the sheet at ``sheet_deg``.

        The sheet is the largest boom angle (deg from the centreline) the mainsheet allows. Returns the
        new state; ``advance`` does the same without building it (the live loop reads ``state`` when
        it reports).
        """
        self.advance(dt_s, rudder_left_deg, sheet_deg)
        return self.state

    def advance(self, dt_s: float, rudder_left_deg: float, sheet_deg: float = 0.0) -> None:
        """``step`` without building the state (it is built when ``state`` is next read)."""
        self.advance_steps(1, dt_s, rudder_left_deg, sheet_deg)

    def advance_steps(self, n: int, dt_s: float, rudder_left_deg: float, sheet_deg: float = 0.0) -> None:
        """``n`` calls of ``advance`` with the same commands (the live loop's chunk between two guidance
        ticks), checked once: the same arithmetic, bit for bit. ParameterError for a bad count, a step
        that is not > 0 or a command that is not finite; the rudder command is held within its stop."""
        if not (isinstance(n, int) and n >= 0):
            raise ParameterError(f"advance_steps needs a step count n >= 0, got {n!r}")
        if not (dt_s > 0.0 and dt_s - dt_s == 0.0 and rudder_left_deg - rudder_left_deg == 0.0
                and sheet_deg - sheet_deg == 0.0):
            raise ParameterError(f"step needs dt_s > 0 and finite commands, got {dt_s!r}, "
                                 f"{rudder_left_deg!r}, {sheet_deg!r}")
        lim = self._lim
        cmd = lim if rudder_left_deg > lim else (-lim if rudder_left_deg < -lim else float(rudder_left_deg))
        # plain floats: a numpy scalar would slow every later operation
        dt = float(dt_s)
        sheet = float(sheet_deg)
        if n == 1:  # the live loop's chunk (the sailing boat steps once per guidance tick)
            self._step(dt, cmd, sheet)
        else:
            step = self._step
            for _ in range(n):
                step(dt, cmd, sheet)
        self._state_cache = None

    def _step(self, dt_s: float, cmd: float, sheet_deg: float) -> None:
        """One step with checked commands: rudder, wind, surge and leeway, yaw (RK4), position."""
        wind = self.wind
        if wind is not None:
            wdir, wspd = wind.advance(dt_s)
            cn, ce = wind.current_north_east_m_s
        else:
            wdir, wspd, cn, ce = 0.0, 0.0, 0.0, 0.0
        if self._still is not None and _pack_inputs(dt_s, cmd, sheet_deg, wdir, wspd, cn, ce) == self._still:
            # the last step gave back the state it started from (bit for bit) and its inputs are the same
            # again, so this one would too: only the position and the time move
            self._n += self._vn * dt_s
            self._e += self._ve * dt_s
            self._t += dt_s
            return
        max_move = self._rate * dt_s
        rud_old = rud = self._rud
        if cmd > rud + max_move:
            rud += max_move
        elif cmd < rud - max_move:
            rud -= max_move
        else:
            rud = cmd
        self._rud = rud
        u = self._u
        v = self._v
        y = self._y1
        s_rud = sin(rud * _DEG)
        if self._fixed is None:
            self._sail_step(dt_s, -y, wdir, wspd, cn, ce, sheet_deg, s_rud)
        else:
            self._env = (0.0, 0.0, 0.0, 0.0, wspd, wdir, 0.0, 0.0, 0.0)
        # the paper's yaw equation, RK4 over dt with the rudder held: a deliberate twin of
        # YawStepper.step_rudder's sums, inline for speed; tests/model/test_sailing_paper_untouched.py
        # checks the two bit for bit
        au = abs(u)
        accel = self._c_acc * (u * au)
        damp = self._c_damp * (au if au > _MIN_DAMP_SPEED_M_S else _MIN_DAMP_SPEED_M_S) * self._drag
        r = self._r
        hh = 0.5 * dt_s
        a = accel * s_rud
        k1 = a - damp * r
        r2 = r + hh * k1
        k2 = a - damp * r2
        r3 = r + hh * k2
        k3 = a - damp * r3
        r4 = r + dt_s * k3
        y_new = y + dt_s / 6.0 * (r + 2.0 * (r2 + r3) + r4)
        self._r = r + dt_s / 6.0 * (k1 + 2.0 * (k2 + k3) + (a - damp * r4))
        hm = -0.5 * (y + y_new) * _DEG
        ch, sh = cos(hm), sin(hm)
        vn = u * ch - v * sh + cn
        ve = u * sh + v * ch + ce
        self._n += vn * dt_s
        self._e += ve * dt_s
        self._vn = vn
        self._ve = ve
        self._y1 = y_new
        self._t += dt_s
        # == first (cheap, and False at once under way), then bit for bit (a zero's sign counts)
        u_new = self._u
        still = (u_new == u and y_new == y and self._v == v and self._r == r and rud == rud_old
                 and _pack_state(u_new, self._v, y_new, self._r, rud) == _pack_state(u, v, y, r, rud_old))
        self._still = _pack_inputs(dt_s, cmd, sheet_deg, wdir, wspd, cn, ce) if still else None

    @property
    def state(self) -> SailState:
        """The state after the last step (built on first read)."""
        st = self._state_cache
        if st is None:
            st = self._state_cache = self._build_state()
        return st

    def _sail_step(self, dt: float, hdg_deg: float, wdir: float, wspd: float, cn: float, ce: float,
                   sheet_deg: float, s: float) -> None:
        """Advance surge and leeway; keep (boom, roll rad, aws, awa, tws, twd, twa, u_polar, eta).
        ``s``: the sine of the rudder angle (its drag)."""
        # the air's velocity over the water, in the body frame (x forward, y starboard)
        h = hdg_deg * _DEG
        if wdir is not self._memo_wdir or wspd is not self._memo_wspd or cn is not self._memo_cn \
                or ce is not self._memo_ce:  # a steady wind hands over the same float objects every step
            self._memo_wdir, self._memo_wspd, self._memo_cn, self._memo_ce = wdir, wspd, cn, ce
            a = wdir * _DEG
            self._memo_air = (-wspd * cos(a) - cn, -wspd * sin(a) - ce)
        an, ae = self._memo_air
        ch, sh = cos(h), sin(h)
        wx = an * ch + ae * sh
        wy = -an * sh + ae * ch
        tws = hypot(wx, wy)
        twa = atan2(-wy, -wx) / _DEG  # where it comes from, relative to the bow: + = over starboard
        u = self._u
        v = self._v
        ax = wx - u
        ay = wy - v
        aws = hypot(ax, ay)
        awa = atan2(-ay, -ax) / _DEG
        awa_abs = abs(awa)
        # a boat settled on its course meets the same winds step after step: keep the last answers
        if twa != self._memo_twa or tws != self._memo_tws:
            self._memo_twa, self._memo_tws = twa, tws
            self._memo_up = self._polar.speed_kn(twa, tws / KN_M_S) * KN_M_S
        up = self._memo_up
        if awa_abs != self._memo_awa or sheet_deg != self._memo_sheet:
            self._memo_awa, self._memo_sheet = awa_abs, sheet_deg
            self._memo_sail = self._sail(awa_abs, sheet_deg)
        boom, eta, side = self._memo_sail
        k_res = self._k_res
        k_wind = self._k_wind
        drive = 0.0
        if up > 0.0 and eta > 0.0:
            # what holds the boat back at the polar's speed (hull resistance, windage), which the sail
            # overcomes when trimmed
            drive = eta * (k_res * up * up - k_wind * hypot(wx - up, ay) * (wx - up))
            if drive < 0.0:
                drive = 0.0
        res = (k_res if u >= 0.0 else k_res * self._astern) * u * abs(u)
        force = drive - res + k_wind * aws * ax - self._k_rud * s * s * u * abs(u)
        self._u = u + dt * force / self._m_eff
        # heel and leeward drift from the sail's side force
        f_raw = self._q_sail * side * aws * aws
        if f_raw <= 0.0:
            phi = drift = 0.0
        else:
            pm = self._phi_max
            rm = self._rm
            arm = self._arm
            phi = pm * tanh(atan(f_raw * arm / rm) / pm)
            f = rm * tan(phi) / arm  # the side force that heel leaves (the crew depowers above it)
            au = self._a_lat * abs(u)
            c = self._c_lat
            drift = (-au + sqrt(au * au + 4.0 * c * f / self._q_lat)) / (2.0 * c)
        self._v = -drift if awa > 0.0 else drift  # pushed to leeward
        self._env = (boom, (phi if awa <= 0.0 else -phi), aws, awa, wspd, wdir, twa, up, eta)

    def _build_state(self) -> SailState:
        u = self._u
        v = self._v
        boom, roll, aws, awa, tws, twd, twa, up, eta = self._env
        lee = atan2(v, abs(u)) / _DEG if (u != 0.0 or v != 0.0) else 0.0
        return SailState(self._t, self._n, self._e, self.heading_cw_deg, -self._r, self._rud, boom, u, lee,
                         self.sog_m_s, self.cog_cw_deg, self.heel_deg, self.roll_deg, aws, awa, tws, twd, twa,
                         up, eta)
