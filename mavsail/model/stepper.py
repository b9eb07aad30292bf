"""The fixed-step RK4 stepper with a delay line: one boat, stepped live or offline by the same code.

The delay line stores, at every step point t_k, the state (y1, rate) and the derivative on either side
of t_k (left: the end of step k-1; right: the start of step k, which differ when the set point, the
noise or the model jumps). A lagged value at ``t - tau`` is the cubic Hermite interpolant on its
interval, so delays that are not a multiple of ``dt`` are interpolated, not rounded.

Accuracy (measured in ``tests/model/test_stepper*.py``): ``latency_s == 0`` is classical RK4 (fourth order);
``latency_s`` a multiple of ``dt_s`` is fourth order too (the derivative jumps that the history junction
at t0 propagates to t0 + tau, t0 + 2 tau, ... fall on step points). For other delays those jumps fall
inside steps and cost O(dt^2) there (about 1e-5 degrees at dt = 1 ms). For ``0 < latency_s < dt_s``
the lagged values that fall inside the current step are extrapolated from the stage state to first
order (local error O(tau^2)). Offline reproductions therefore pick a ``dt_s`` that divides ``latency_s``.

History for t <= t0 (Eq. (18)): y1 = the initial heading and rate = 0, as appendix 5.2 codes it
(``dde23(..., [0 0]', ...)``). A nonzero initial rate is taken as a steady turn already under way
(y1 = y1_0 + rate_0 (t - t0), rate = rate_0), which reduces to the paper's history for rate_0 = 0.
"""

from __future__ import annotations

import math
from math import sin

import numpy as np

from mavsail.model import stepper_history
from mavsail.model.params import ParameterError, YawModel
from mavsail.model.stepper_history import COMPILED_CORE

__all__ = ["YawStepper", "MIN_HISTORY_S", "COMPILED_CORE"]

_DEG = stepper_history._DEG
_LIMIT_CODES = {"none": 0, "paper": 1, "rudder": 2}
#: The delay line always spans at least this much time, so a later latency increase up to this value
#: (``set_model``) still finds the true history rather than an extrapolated one.
MIN_HISTORY_S = 1.0
# offsets this close to an integer are exact step points (0.05 / 0.005 gives 10.000000000000002)
_INT_TOL = 1e-9


def _make_law(mode: int, gp: float, lim: float):  # type: ignore[no-untyped-def]
    """The rudder law of Eq. (13)/(17) for one mode with its constants bound (see ``rudder_left_deg``)."""
    if mode == 0:
        def law(e: float, x: float) -> float:
            return gp * (e + x)
    elif mode == 1:
        def law(e: float, x: float) -> float:
            m = abs(e + x)
            if m > lim:
                m = lim
            return gp * m if e > 0.0 else (-gp * m if e < 0.0 else 0.0)
    else:
        def law(e: float, x: float) -> float:
            ra = gp * (e + x)
            return lim if ra > lim else (-lim if ra < -lim else ra)
    return law


def _lag_plan(u_steps: float, dt_s: float) -> tuple[int, int, float, float, float, float]:
    """Weights of the lagged value ``u_steps`` steps before t_k: (offset_a, offset_b, wa, wfa, wb, wfb).

    value = y[a] * wa + f_right[a] * wfa + y[b] * wb + f_left[b] * wfb (cubic Hermite, dt folded in).
    """
    n = round(u_steps)
    if abs(u_steps - n) < _INT_TOL:
        return (-n, -n, 1.0, 0.0, 0.0, 0.0)
    m = math.ceil(u_steps)
    th = m - u_steps  # position of the lag point in [t_{k-m}, t_{k-m+1}], in (0, 1)
    th2 = th * th
    th3 = th2 * th
    return (-m, -m + 1, 2.0 * th3 - 3.0 * th2 + 1.0, (th3 - 2.0 * th2 + th) * dt_s,
            -2.0 * th3 + 3.0 * th2, (th3 - th2) * dt_s)


class YawStepper:
    """Advance one boat by fixed steps of ``dt_s`` under the yaw model, with its delay line.

    Parameters
    ----------
    model : YawModel
        The model (boat, environment, controller); see :mod:`mavsail.model` for the equations.
    dt_s : float
        Fixed step, s, > 0.
    y1_wfn_deg : float
        Initial heading, degrees west of north (the paper's HP).
    rate_wfn_deg_s : float
        Initial yaw rate, deg/s in the west-of-north sense.
    rng : numpy.random.Generator, optional
        Source of the controller noise X (Eq. (17)); a fresh unseeded generator if omitted and the
        model has noise. Pass ``np.random.default_rng(seed)`` for a reproducible run.
    t_s : float
        Time of the initial state, s.

    Notes
    -----
    A step costs a few microseconds in plain Python floats. Under a latency of at least one step (the live
    boat's) the steps of :meth:`run` and :meth:`run_rudder` are taken by
    :mod:`mavsail.model.stepper_history`, in a compiled core when it was built (:data:`COMPILED_CORE`), a
    fraction of a microsecond a step and the same numbers bit for bit (see ``tools/bench_model.py``).
    """

    # slots: a step reads and writes some twenty attributes, and a slot is reached faster than an entry
    # of an instance dict this large
    __slots__ = ("_dt", "_t0", "_k", "_y", "_r", "_rudder", "_integral", "_rng", "_noise", "_noise_next_t",
                 "_size", "_ry", "_rr", "_fyl", "_frl", "_fyr", "_frr", "_model", "_y0_hist", "_r0_hist",
                 "_accel", "_damp", "_gp", "_gd", "_gi", "_ilim", "_lim", "_mode", "_noise_std", "_hold",
                 "_sensor", "_law_fn", "_ra_last", "_a_last", "_tau", "_impl", "_plans", "_yl0", "_rl0",
                 "_run", "_history_consts", "_held_accel")

    def __init__(
        self,
        model: YawModel,
        dt_s: float,
        y1_wfn_deg: float = 0.0,
        rate_wfn_deg_s: float = 0.0,
        rng: np.random.Generator | None = None,
        t_s: float = 0.0,
    ) -> None:
        if not isinstance(model, YawModel):
            raise ParameterError(f"model must be a YawModel, got {type(model).__name__}")
        for name, value in (("dt_s", dt_s), ("y1_wfn_deg", y1_wfn_deg), ("rate_wfn_deg_s", rate_wfn_deg_s),
                            ("t_s", t_s)):
            if not (isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value)):
                raise ParameterError(f"{name} must be a finite number, got {value!r}")
        if not dt_s > 0.0:
            raise ParameterError(f"dt_s must be > 0, got {dt_s!r}")
        self._dt = float(dt_s)
        self._t0 = float(t_s)
        self._k = 0
        self._y = float(y1_wfn_deg)
        self._r = float(rate_wfn_deg_s)
        self._rudder = 0.0
        self._integral = 0.0
        self._rng = rng
        self._noise = 0.0
        self._noise_next_t = -math.inf
        self._size = 0
        self._ry: list[float] = []
        self._rr: list[float] = []
        self._fyl: list[float] = []
        self._frl: list[float] = []
        self._fyr: list[float] = []
        self._frr: list[float] = []
        self._model: YawModel = model
        self._grow_history(self._needed_slots(model))
        self._configure(model)

    # ------------------------------------------------------------------ read-only state
    @property
    def t_s(self) -> float:
        """Simulated time of the current state, s."""
        return self._t0 + self._k * self._dt

    @property
    def y1_wfn_deg(self) -> float:
        """Heading, degrees west of north, continuous (not wrapped)."""
        return self._y

    @property
    def rate_wfn_deg_s(self) -> float:
        """Yaw rate, deg/s, positive = counter-clockwise (west of north rising)."""
        return self._r

    @property
    def rudder_left_deg(self) -> float:
        """Rudder angle the last step applied at its start, degrees, positive = left (boat turns ccw)."""
        return self._rudder

    @property
    def integral_deg_s(self) -> float:
        """The controller's error integral (only nonzero with ``gi > 0``), deg s."""
        return self._integral

    @property
    def model(self) -> YawModel:
        """The model in force for the next step."""
        return self._model

    @property
    def dt_s(self) -> float:
        """The fixed step, s."""
        return self._dt

    @property
    def steps(self) -> int:
        """Number of steps taken."""
        return self._k

    # ------------------------------------------------------------------ configuration
    def _needed_slots(self, model: YawModel) -> int:
        span_s = max(model.controller.latency_s, MIN_HISTORY_S)
        return int(math.ceil(span_s / self._dt)) + 4

    def _history_at(self, j: int) -> tuple[float, float]:
        """State of the pre-t0 history (Eq. (18)) at step index j <= 0."""
        return self._y0_hist + self._r0_hist * (j * self._dt), self._r0_hist

    def _grow_history(self, size: int) -> None:
        if size <= self._size:
            return
        k = self._k
        old = self._size
        if old == 0:
            # first allocation: the history of Eq. (18), a steady turn at the initial rate (0 in the paper)
            self._y0_hist = self._y
            self._r0_hist = self._r
        ry = [0.0] * size
        rr = [0.0] * size
        fyl = [0.0] * size
        frl = [0.0] * size
        fyr = [0.0] * size
        frr = [0.0] * size
        for j in range(k - size + 2, k + 1):
            s_new = j % size
            if old and j >= k - old + 1:
                s_old = j % old
                ry[s_new], rr[s_new] = self._ry[s_old], self._rr[s_old]
                fyl[s_new], frl[s_new] = self._fyl[s_old], self._frl[s_old]
                fyr[s_new], frr[s_new] = self._fyr[s_old], self._frr[s_old]
            elif j <= 0:
                yh, rh = self._history_at(j)
                ry[s_new], rr[s_new] = yh, rh
                fyl[s_new], frl[s_new] = rh, 0.0
                fyr[s_new], frr[s_new] = rh, 0.0
            else:
                # older than anything kept and after t0: hold the oldest kept sample (only reachable when
                # the latency grows past MIN_HISTORY_S mid-run)
                s_old = (k - old + 1) % old
                ry[s_new], rr[s_new] = self._ry[s_old], self._rr[s_old]
                fyl[s_new] = fyr[s_new] = 0.0
                frl[s_new] = frr[s_new] = 0.0
        if old == 0:
            s = k % size
            ry[s], rr[s] = self._y, self._r
        self._ry, self._rr, self._fyl, self._frl, self._fyr, self._frr = ry, rr, fyl, frl, fyr, frr
        self._size = size

    def _configure(self, model: YawModel) -> None:
        c = model.controller
        self._accel = model.rudder_accel_deg_s2
        self._damp = model.damping_per_s
        self._gp = c.gp
        self._gd = c.gd
        self._gi = c.gi
        self._ilim = c.integral_limit_deg_s
        self._lim = c.limit_deg
        self._mode = _LIMIT_CODES[c.limit_mode]
        self._noise_std = c.noise_std_deg
        self._hold = c.noise_hold_s
        self._sensor = c.delay_mode == "sensor"
        if self._noise_std > 0.0 and self._rng is None:
            self._rng = np.random.default_rng()
        old_c = self._model.controller
        if self._noise_std == 0.0:
            self._noise = 0.0
            self._noise_next_t = math.inf  # never draw
        elif (old_c.noise_std_deg, old_c.noise_hold_s) != (c.noise_std_deg, c.noise_hold_s) or self._k == 0:
            self._noise = 0.0
            self._noise_next_t = -math.inf  # draw afresh on the next step under the new noise settings
        self._law_fn = _make_law(self._mode, self._gp, self._lim)
        self._ra_last = math.nan  # the rudder angle of the last step's stage at t + dt, and its acceleration
        self._a_last = 0.0
        tau = c.latency_s
        dt = self._dt
        self._tau = tau
        u = tau / dt
        # lag points for the stages at t, t + dt/2, t + dt (None: inside the current step)
        self._plans = [(_lag_plan(u - cfrac, dt) if u - cfrac >= -_INT_TOL else None)
                       for cfrac in (0.0, 0.5, 1.0)]
        self._held_accel = 0.0
        self._history_consts = None  # the history scheme's constants, only when it is the scheme in force
        if tau == 0.0:
            self._impl, self._run = self._step_nodelay, _run_each
        elif u >= 1.0 - _INT_TOL:
            self._impl, self._run = self._step_history, stepper_history.run_history
            self._history_consts = (
                dt, self._t0, self._size, self._ry, self._rr, self._fyl, self._frl, self._fyr, self._frr,
                *self._plans[1], *self._plans[2], self._accel, self._damp, dt / 6.0, self._mode, self._gp,
                self._gd, self._gi, self._lim, self._ilim, self._noise_std, self._sensor, _DEG)
        else:
            self._impl, self._run = self._step_short, _run_each
        # the lagged state at the next step's start; each history step leaves the one for the step after
        self._yl0, self._rl0 = self._lag(self._plans[0], self._k % self._size)
        self._model = model

    def set_model(self, model: YawModel) -> None:
        """Change the model (gains, latency, speed, wind...) from the next step on.

        The state, the integral and the delay history are kept; the delay line grows if the new
        latency needs more of it.
        """
        if not isinstance(model, YawModel):
            raise ParameterError(f"model must be a YawModel, got {type(model).__name__}")
        self._grow_history(self._needed_slots(model))
        self._configure(model)

    # ------------------------------------------------------------------ pieces of a step
    def _lag(self, plan: tuple[int, int, float, float, float, float], base: int) -> tuple[float, float]:
        size = self._size
        a = (base + plan[0]) % size
        b = (base + plan[1]) % size
        wa, wfa, wb, wfb = plan[2], plan[3], plan[4], plan[5]
        return (self._ry[a] * wa + self._fyr[a] * wfa + self._ry[b] * wb + self._fyl[b] * wfb,
                self._rr[a] * wa + self._frr[a] * wfa + self._rr[b] * wb + self._frl[b] * wfb)

    def _noise_at(self, t: float) -> float:
        """Controller noise X at time t: a draw held over [ (n - 1/2) hold, (n + 1/2) hold ) as round(5 t)."""
        if self._noise_std == 0.0:
            return 0.0
        if t >= self._noise_next_t:
            hold = self._hold
            self._noise = self._noise_std * float(self._rng.standard_normal())
            if hold > 0.0:
                # boundaries at (n + 1/2) hold less a hair, so 30 * 0.01 meets 1.5 * 0.2 = 0.30000000000000004
                self._noise_next_t = (math.floor(t / hold + 0.5 + 1e-9) + 0.5 - 1e-9) * hold
            else:
                # a fresh draw at every step: the stage at t + dt (and the next step's first) take the next
                self._noise_next_t = t + 0.999 * self._dt
        return self._noise

    def _finish(self, y_new: float, r_new: float, fy0: float, fr0: float, fy_end: float, fr_end: float,
                rudder: float, error0: float) -> None:
        # error0: the heading error (set point minus the heading the controller sees) at the step's start,
        # which the integral term sums; not the law's input, which holds the integral itself
        size = self._size
        k = self._k
        s = k % size
        self._fyr[s] = fy0
        self._frr[s] = fr0
        s1 = (k + 1) % size
        self._ry[s1] = y_new
        self._rr[s1] = r_new
        self._fyl[s1] = fy_end
        self._frl[s1] = fr_end
        self._y = y_new
        self._r = r_new
        self._rudder = rudder
        self._k = k + 1
        if self._gi != 0.0:
            z = self._integral + error0 * self._dt
            lim = self._ilim
            self._integral = lim if z > lim else (-lim if z < -lim else z)

    # ------------------------------------------------------------------ the three schemes
    def _step_history(self, sp: float, rudder_cmd: float | None) -> None:
        """tau >= dt: every lagged value in the stored history (:mod:`~mavsail.model.stepper_history`)."""
        self._run(self, sp, rudder_cmd, 1)

    def _step_nodelay(self, sp: float, rudder_cmd: float | None) -> None:
        """tau == 0: classical RK4 of the ODE, the controller sees each stage state."""
        dt = self._dt
        accel = self._accel
        damp = self._damp
        y = self._y
        r = self._r
        hh = 0.5 * dt
        if rudder_cmd is None:
            t = self._t0 + self._k * dt
            gd = self._gd
            iz = self._gi * self._integral
            law = self._law_fn
            x0 = self._noise if t < self._noise_next_t else self._noise_at(t)
            e0 = sp - y - gd * r + iz
            ie0 = sp - y  # what the integral sums: the heading error, not the law's input
            ra0 = law(e0, x0)
            k1r = accel * sin(ra0 * _DEG) - damp * r
            y2 = y + hh * r
            r2 = r + hh * k1r
            xh = self._noise if t + hh < self._noise_next_t else self._noise_at(t + hh)
            k2r = accel * sin(law(sp - y2 - gd * r2 + iz, xh) * _DEG) - damp * r2
            y3 = y + hh * r2
            r3 = r + hh * k2r
            k3r = accel * sin(law(sp - y3 - gd * r3 + iz, xh) * _DEG) - damp * r3
            y4 = y + dt * r3
            r4 = r + dt * k3r
            x1 = self._noise if t + dt < self._noise_next_t else self._noise_at(t + dt)
            a1 = accel * sin(law(sp - y4 - gd * r4 + iz, x1) * _DEG)
            k4r = a1 - damp * r4
            y_new = y + dt / 6.0 * (r + 2.0 * (r2 + r3) + r4)
            r_new = r + dt / 6.0 * (k1r + 2.0 * (k2r + k3r) + k4r)
            # the left derivative kept for the delay line (read only if a latency is set later) uses the
            # rudder of the last stage rather than a fifth evaluation at the new state: O(dt^3) apart
            a_end = a1
        else:
            ie0 = 0.0  # a held rudder (MANUAL, disarmed): the integral stands still
            ra0 = rudder_cmd
            a = self._held_accel  # the sine of rudder_cmd, taken once by _held_rudder
            k1r = a - damp * r
            r2 = r + hh * k1r
            k2r = a - damp * r2
            r3 = r + hh * k2r
            k3r = a - damp * r3
            r4 = r + dt * k3r
            k4r = a - damp * r4
            y_new = y + dt / 6.0 * (r + 2.0 * (r2 + r3) + r4)
            r_new = r + dt / 6.0 * (k1r + 2.0 * (k2r + k3r) + k4r)
            a_end = a
        self._finish(y_new, r_new, r, k1r, r_new, a_end - damp * r_new, ra0, ie0)

    def _step_short(self, sp: float, rudder_cmd: float | None) -> None:
        """0 < tau < dt: lagged values before t_k from the history, inside the step from the stage state."""
        dt = self._dt
        tau = self._tau
        base = self._k % self._size
        plans = self._plans
        accel = self._accel
        damp = self._damp
        gd = self._gd
        iz = self._gi * self._integral
        sensor = self._sensor
        y = self._y
        r = self._r
        t = self._t0 + self._k * dt
        cfrac = (0.0, 0.5, 0.5, 1.0)
        plan_of = (plans[0], plans[1], plans[1], plans[2])
        ks_y = [0.0, 0.0, 0.0, 0.0]
        ks_r = [0.0, 0.0, 0.0, 0.0]
        ys, rs = y, r
        ie0 = 0.0
        ra0 = 0.0
        a_last = 0.0
        for i in range(4):
            if i == 1 or i == 2:
                ys = y + 0.5 * dt * ks_y[i - 1]
                rs = r + 0.5 * dt * ks_r[i - 1]
            elif i == 3:
                ys = y + dt * ks_y[2]
                rs = r + dt * ks_r[2]
            plan = plan_of[i]
            if plan is not None:
                yl, rl = self._lag(plan, base)
            else:
                # the lag point t_stage - tau lies inside this step: step back from the stage state
                yl = ys - tau * ks_y[i - 1]
                rl = rs - tau * ks_r[i - 1]
            if rudder_cmd is None:
                err = sp - yl - gd * rl + iz
                ra = self._law_fn(err, self._noise_at(t + cfrac[i] * dt))
                if i == 0:
                    ie0 = sp - yl  # what the integral sums: the heading error the controller sees
                a_last = accel * sin(ra * _DEG)
            else:
                ra = rudder_cmd
                a_last = self._held_accel  # the sine of rudder_cmd, taken once by _held_rudder
            if i == 0:
                ra0 = ra
            if sensor:
                ks_y[i] = rs
                ks_r[i] = a_last - damp * rs
            else:
                ks_y[i] = rl
                ks_r[i] = a_last - damp * rl
        y_new = y + dt / 6.0 * (ks_y[0] + 2.0 * (ks_y[1] + ks_y[2]) + ks_y[3])
        r_new = r + dt / 6.0 * (ks_r[0] + 2.0 * (ks_r[1] + ks_r[2]) + ks_r[3])
        if sensor:
            fy_end, fr_end = r_new, a_last - damp * r_new
        else:
            fy_end, fr_end = ks_y[3], ks_r[3]
        self._finish(y_new, r_new, ks_y[0], ks_r[0], fy_end, fr_end, ra0, ie0)

    # ------------------------------------------------------------------ public stepping
    def step(self, setpoint_wfn_deg: float) -> None:
        """Advance one ``dt_s`` under the model's rudder law toward ``setpoint_wfn_deg``.

        The error is the paper's raw ``SP - y1`` (no wrapping): to turn the short way, unwrap the set
        point first with ``mavsail.angles.nearest_equivalent_deg(sp, stepper.y1_wfn_deg)``.
        """
        sp = float(setpoint_wfn_deg)  # a numpy scalar would make every later operation 5x slower
        if sp - sp != 0.0:  # NaN or inf, without a function call on the hot path
            raise ParameterError(f"setpoint_wfn_deg must be finite, got {setpoint_wfn_deg!r}")
        self._impl(sp, None)

    def _held_rudder(self, rudder_left_deg: float) -> float:
        if not math.isfinite(rudder_left_deg):
            raise ParameterError(f"rudder_left_deg must be finite, got {rudder_left_deg!r}")
        lim = self._lim
        cmd = lim if rudder_left_deg > lim else (-lim if rudder_left_deg < -lim else float(rudder_left_deg))
        # the rudder's acceleration, the same at every stage of every step of the run: one sine for them all
        self._held_accel = self._accel * sin(cmd * _DEG)
        return cmd

    def step_rudder(self, rudder_left_deg: float) -> None:
        """Advance one ``dt_s`` with the rudder held at ``rudder_left_deg`` (manual; 0 when disarmed).

        The angle is clamped to +- ``controller.limit_deg``; no control law and no noise act.
        """
        self._impl(0.0, self._held_rudder(rudder_left_deg))

    def run_rudder(self, rudder_left_deg: float, n_steps: int) -> None:
        """Take ``n_steps`` steps with the rudder held: as many :meth:`step_rudder` calls, one input check."""
        self._run(self, 0.0, self._held_rudder(rudder_left_deg), n_steps)

    def run(self, setpoint_wfn_deg: float, n_steps: int) -> None:
        """Take ``n_steps`` steps toward a fixed set point (as many :meth:`step` calls, one input check)."""
        sp = float(setpoint_wfn_deg)
        if sp - sp != 0.0:
            raise ParameterError(f"setpoint_wfn_deg must be finite, got {setpoint_wfn_deg!r}")
        self._run(self, sp, None, n_steps)


def _run_each(st: YawStepper, sp: float, cmd: float | None, n: int) -> None:
    """A run of the per-step schemes (no delay, a delay shorter than a step): one ``_impl`` call a step."""
    impl = st._impl
    for _ in range(n):
        impl(sp, cmd)
