"""Many boats at once: the stepper's scheme on numpy arrays, for sweeps of gains, latency, speed, wind.

:class:`BatchYawStepper` runs the same fixed-step scheme as :class:`~mavsail.model.stepper.YawStepper`
(RK4 whose stages share the lagged inputs, cubic Hermite delay line with left and right derivatives),
one column per boat, with every per-step operation done in place on preallocated arrays. With one
latency for all boats the delay line is read as whole rows. With a latency per boat (Eq. (18) swept, as
for Figure 10) each boat's lag points sit a fixed number of steps back at fixed Hermite weights, so the
lagged values are interpolated once, when their interval is complete (one ``einsum`` over contiguous
arrays, written straight into the ring), and each step reads them with one ``np.take`` from flat
indices kept in place, into the array the step then works in (about 1.5x the cost of the one-latency
path on the benchmark's sweep of 80 lags, where gathering the Hermite inputs cost 3-4x; most of the
difference is the gather from 80 slots of a ring larger than the cache). The rudder's sine is an
odd polynomial with the gain and the rudder's acceleration folded into its coefficients, through
sin(x/3) and the triple-angle formula up to 2.5 rad, ``np.sin`` beyond. A boat in the batch follows
the same trajectory as a ``YawStepper`` with the same parameters to rounding error, a few 1e-13 deg
(``tests/model/test_model_batch.py``, ``tests/model/test_model_batch_perf_equiv.py``); only the noise
draws differ in order. The per-boat delay line is :mod:`mavsail.model.batch_lags`, the sine
:mod:`mavsail.model.polysin`, and the recorded offline run :mod:`mavsail.model.batch_run`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from mavsail.model.batch_lags import _YA, PerBoatLags
from mavsail.model.params import Boat, ParameterError, YawModel
from mavsail.model.polysin import scaled_sin
from mavsail.model.stepper import _INT_TOL, _lag_plan

__all__ = [
    "BatchYawStepper",
    "SWEEPABLE_FIELDS",
]

_DEG = math.pi / 180.0
_BOAT_FIELDS = tuple(f.name for f in dataclasses.fields(Boat))
_ENV_FIELDS = ("wind_speed_m_s",)
_CONTROLLER_FIELDS = ("gp", "gd", "limit_deg", "noise_std_deg", "latency_s")
#: Parameters that may differ from boat to boat in a batch.
SWEEPABLE_FIELDS = _BOAT_FIELDS + _ENV_FIELDS + _CONTROLLER_FIELDS


def _check_overrides(model: YawModel, n_boats: int, overrides: Mapping[str, object]) -> dict[str, np.ndarray]:
    """Per-boat arrays for each override, validated by the dataclasses' own rules at their extremes."""
    out: dict[str, np.ndarray] = {}
    for name, value in overrides.items():
        if name not in SWEEPABLE_FIELDS:
            raise ParameterError(f"cannot sweep {name!r}; sweepable fields: {', '.join(SWEEPABLE_FIELDS)}")
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            arr = np.full(n_boats, float(arr))
        if arr.shape != (n_boats,):
            raise ParameterError(f"{name} must be a scalar or have shape ({n_boats},), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            bad = arr[~np.isfinite(arr)][0]
            raise ParameterError(f"{name} must be finite for every boat, got {bad!r}")
        for extreme in (float(arr.min()), float(arr.max())):
            if name in _BOAT_FIELDS:
                dataclasses.replace(model.boat, **{name: extreme})
            elif name in _ENV_FIELDS:
                dataclasses.replace(model.env, **{name: extreme})
            else:
                dataclasses.replace(model.controller, **{name: extreme})
        out[name] = arr.copy()
    return out


def _check_arguments(model: YawModel, dt_s: float, n_boats: int) -> None:
    """Refuse what a batch cannot step, before anything is built."""
    if not isinstance(model, YawModel):
        raise ParameterError(f"model must be a YawModel, got {type(model).__name__}")
    if not (isinstance(n_boats, (int, np.integer)) and n_boats >= 1):
        raise ParameterError(f"n_boats must be an int >= 1, got {n_boats!r}")
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
        raise ParameterError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    if model.controller.gi != 0.0:
        raise ParameterError("Controller.gi must be 0 in a batch (the integral term is single-boat only)")


def _linear_coefficients(
    boat: Mapping[str, np.ndarray], wind_m_s: np.ndarray, sail_drag: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Per boat, the yaw acceleration per unit sin(R_a), deg/s^2, and the linear yaw damping, 1/s.

    The products of :attr:`YawModel.rudder_accel_deg_s2` and :attr:`YawModel.damping_per_s`, over arrays.
    """
    accel = (boat["water_density_kg_m3"] / boat["inertia_kg_m2"] * boat["rudder_arm_m"]
             * boat["rudder_force_k"] * boat["rudder_area_m2"] * boat["speed_m_s"] ** 2)
    damp = (boat["water_density_kg_m3"] / boat["inertia_kg_m2"] * 0.5 * boat["stern_arm_m"]
            * boat["speed_m_s"] * boat["water_drag_coeff"])
    if sail_drag:
        damp = damp + (boat["water_density_kg_m3"] / boat["inertia_kg_m2"] * 0.5 * boat["sail_drag_coeff"]
                       * boat["air_density_kg_m3"] * (boat["speed_m_s"] + wind_m_s) * boat["sail_area_m2"])
    return accel, damp


def _initial_headings(y1_wfn_deg: float | np.ndarray, n: int) -> np.ndarray:
    y0 = np.asarray(y1_wfn_deg, dtype=float)
    if y0.ndim == 0:
        y0 = np.full(n, float(y0))
    if y0.shape != (n,) or not np.all(np.isfinite(y0)):
        raise ParameterError(f"y1_wfn_deg must be finite, a scalar or shape ({n},)")
    return y0


def _delay_kind(tau_s: np.ndarray, dt_s: float) -> str:
    """How the delay line is read: no delay, one latency for every boat, or a latency per boat."""
    if np.all(tau_s == 0.0):
        return "nodelay"
    if np.all(tau_s / dt_s >= 1.0 - _INT_TOL):
        return "common" if np.all(tau_s == tau_s[0]) else "per_boat"
    raise ParameterError(f"every latency_s must be 0 (all boats) or >= dt_s = {dt_s} in a batch")


def _scalar_if_uniform(values: np.ndarray) -> np.ndarray | float:
    return float(values[0]) if np.all(values == values[0]) else values


class BatchYawStepper(PerBoatLags):
    """Step ``n_boats`` boats of one model, some parameters swept per boat, as numpy arrays.

    Parameters
    ----------
    model : YawModel
        The shared model; ``limit_mode``, ``delay_mode``, ``noise_hold_s`` and ``sail_drag`` are common.
    dt_s : float
        Fixed step, s. Every boat's latency must be 0 (then all of them) or >= ``dt_s``.
    n_boats : int
        Number of boats (columns).
    y1_wfn_deg : float or array
        Initial headings (degrees west of north); the history is y1 = initial, rate = 0.
    overrides : mapping, optional
        Per-boat values (arrays of shape ``(n_boats,)`` or scalars) for any of :data:`SWEEPABLE_FIELDS`.
    rng : numpy.random.Generator, optional
        Noise source (one draw per boat per hold interval).
    """

    def __init__(
        self,
        model: YawModel,
        dt_s: float,
        n_boats: int,
        y1_wfn_deg: float | np.ndarray = 0.0,
        overrides: Mapping[str, object] | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        _check_arguments(model, dt_s, n_boats)
        c = model.controller
        n = int(n_boats)
        self._n = n
        self._dt = float(dt_s)
        self._model = model
        ov = _check_overrides(model, n, overrides or {})
        self.overrides = ov

        def param(name: str, default: float) -> np.ndarray:
            return ov[name] if name in ov else np.full(n, float(default))

        boat = {f: param(f, getattr(model.boat, f)) for f in _BOAT_FIELDS}
        wind = param("wind_speed_m_s", model.env.wind_speed_m_s)
        self._accel, self._damp = _linear_coefficients(boat, wind, model.env.sail_drag)
        self._gp = param("gp", c.gp)
        self._gd = param("gd", c.gd)
        self._lim = param("limit_deg", c.limit_deg)
        self._noise_std = param("noise_std_deg", c.noise_std_deg)
        self._has_noise = bool(np.any(self._noise_std > 0.0))
        self._hold = c.noise_hold_s
        self._mode = c.limit_mode
        self._sensor = c.delay_mode == "sensor"
        tau = param("latency_s", c.latency_s)
        self._tau = tau
        if self._has_noise and rng is None:
            rng = np.random.default_rng()
        self._rng = rng
        self._noise = np.zeros(n)
        self._noise_next_t = -math.inf

        y0 = _initial_headings(y1_wfn_deg, n)
        dt = self._dt
        u = tau / dt
        self._kind = _delay_kind(tau, dt)
        size = int(math.ceil(float(tau.max()) / dt)) + 4
        self._size = size
        # rows: slots of the delay line; columns: boats
        if self._kind != "per_boat":
            self._ry = np.repeat(y0[None, :], size, axis=0)
            self._rr = np.zeros((size, n))
            self._fyl = np.zeros((size, n))
            self._frl = np.zeros((size, n))
            self._fyr = np.zeros((size, n))
            self._frr = np.zeros((size, n))
        self._k = 0
        if self._kind == "common":
            self._plans = [_lag_plan(float(u[0]) - cf, dt) for cf in (0.0, 0.5, 1.0)]
        elif self._kind == "per_boat":
            self._init_per_boat(u, y0)
        # constants of the law, in radians of rudder
        self._has_gd = bool(np.any(self._gd != 0.0))
        # a parameter equal for every boat is a Python float: one array fewer to stream through each op
        for name in ("_accel", "_damp", "_gp", "_gd", "_lim"):
            setattr(self, name, _scalar_if_uniform(getattr(self, name)))
        self._gp_rad = self._gp * _DEG
        self._lim_rad = self._lim * _DEG
        self._neg_lim_rad = -self._lim_rad
        self._neg_lim = -self._lim
        # the largest |R_a| (radians) the clamp allows: the sine's polynomial degree needs no scan
        bound = {"paper": np.max(self._gp_rad * self._lim), "rudder": np.max(self._lim_rad)}.get(c.limit_mode)
        self._sin_bound = None if bound is None else float(bound)
        self._cache: object = None
        self._cache_sp: object = None
        self._impl = {"nodelay": self._step_nodelay, "common": self._step_history,
                      "per_boat": self._step_per_boat}[self._kind]
        self._allocate_scratch(n)

    def _allocate_scratch(self, n: int) -> None:
        """The work arrays every step writes in place, so a step allocates (almost) nothing."""
        names = ("ylh", "rlh", "yl1", "rl1", "yl0", "rl0", "e", "tmp", "t4")
        self._buf = {name: np.empty(n) for name in names}
        self._nd = {name: np.empty(n) for name in ("e", "tmp", "ys", "rs", "acc_y", "acc_r", "kr")}
        self._t_law = np.empty(n)
        self._t_sin = np.empty(n)
        # the two later stages' errors, noise and laws as one (2, n) pass
        self._e2, self._t2, self._s2, self._a2, self._x2 = np.empty((5, 2, n))
        self._t_lag = np.empty(n)
        self._t_err = np.empty(n)

    @property
    def n_boats(self) -> int:
        """Number of boats."""
        return self._n

    @property
    def t_s(self) -> float:
        """Simulated time, s."""
        return self._k * self._dt

    @property
    def y1_wfn_deg(self) -> np.ndarray:
        """Headings, degrees west of north (a copy)."""
        if self._kind == "per_boat":
            return self._stage[_YA, 0].copy()
        return self._ry[self._k % self._size].copy()

    @property
    def rate_wfn_deg_s(self) -> np.ndarray:
        """Yaw rates, deg/s (a copy)."""
        if self._kind == "per_boat":
            return self._stage[_YA, 1].copy()
        return self._rr[self._k % self._size].copy()

    # ------------------------------------------------------------------ the rudder law, in place
    def _law_accel(
        self, err: np.ndarray, noise: np.ndarray | None, out: np.ndarray, scratch: tuple | None = None
    ) -> np.ndarray:
        """``accel * sin(R_a)`` for errors ``err`` (read only), Eq. (13)/(17) as in ``rudder_left_deg``.

        ``err`` is ``(n,)`` or ``(stages, n)`` (one call for several stages); ``scratch`` is two arrays
        of its shape (default: the ``(n,)`` ones).
        """
        t, t2 = (self._t_law, self._t_sin) if scratch is None else scratch
        if self._mode == "paper":
            if noise is None:
                # sign(e) * min(|e|, L) == clip(e, -L, L)
                np.minimum(err, self._lim, out=out)
                np.maximum(out, self._neg_lim, out=out)
            else:
                np.add(err, noise, out=t)
                np.abs(t, out=t)
                np.minimum(t, self._lim, out=t)
                np.copysign(t, err, out=out)
                if not err.all():  # MATLAB's sign(0) = 0
                    out[err == 0.0] = 0.0
            src, gain = out, self._gp_rad
        else:
            src = err
            if noise is not None:
                src = np.add(err, noise, out=out)
            gain = self._gp_rad
            if self._mode == "rudder":
                src = np.multiply(src, gain, out=out)
                np.minimum(out, self._lim_rad, out=out)
                np.maximum(out, self._neg_lim_rad, out=out)
                gain = 1.0
        # the gain to radians and accel folded into the sine's polynomial: two passes fewer
        return scaled_sin(src, out, t, t2, gain, self._accel, self._sin_bound)

    def _noise_at(self, t: float) -> np.ndarray | None:
        if not self._has_noise:
            return None
        if t >= self._noise_next_t:
            self._noise = self._noise_std * self._rng.standard_normal(self._n)
            hold = self._hold
            if hold > 0.0:
                self._noise_next_t = (math.floor(t / hold + 0.5 + 1e-9) + 0.5 - 1e-9) * hold
            else:
                self._noise_next_t = t + 0.999 * self._dt
        return self._noise

    def _lag_rows(
        self, plan: tuple, base: int, oy: np.ndarray, orr: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Lagged (y1, rate) for one latency: whole rows of the delay line (views for exact step points)."""
        size = self._size
        pa, pb, wa, wfa, wb, wfb = plan
        a = (base + pa) % size
        if wb == 0.0 and wfa == 0.0 and wfb == 0.0 and wa == 1.0:
            return self._ry[a], self._rr[a]
        b = (base + pb) % size
        t = self._t_lag
        for ring_y, ring_fa, ring_fb, out in ((self._ry, self._fyr, self._fyl, oy),
                                              (self._rr, self._frr, self._frl, orr)):
            if wa == 0.5 and wb == 0.5:
                # midpoint: (ya + yb) / 2 + dt / 8 (fa - fb)
                np.add(ring_y[a], ring_y[b], out=out)
                out *= 0.5
                np.subtract(ring_fa[a], ring_fb[b], out=t)
                t *= wfa
                out += t
            else:
                np.multiply(ring_y[a], wa, out=out)
                np.multiply(ring_fa[a], wfa, out=t)
                out += t
                np.multiply(ring_y[b], wb, out=t)
                out += t
                np.multiply(ring_fb[b], wfb, out=t)
                out += t
        return oy, orr

    # ------------------------------------------------------------------ stepping
    def _checked_setpoint(self, setpoint_wfn_deg: float | np.ndarray) -> float | np.ndarray:
        """A finite float, or a finite ``(n,)`` float array of our own (a copy: callers may reuse theirs)."""
        sp = setpoint_wfn_deg
        if isinstance(sp, (int, float)) or np.ndim(sp) == 0:
            if not math.isfinite(float(sp)):  # type: ignore[arg-type]
                raise ParameterError(f"setpoint_wfn_deg must be finite, got {sp!r}")
            return float(sp)  # type: ignore[arg-type]
        arr = np.array(sp, dtype=float)
        if arr.shape != (self._n,) or not np.all(np.isfinite(arr)):
            raise ParameterError(f"setpoint_wfn_deg must be finite, a scalar or shape ({self._n},)")
        return arr

    def _same_setpoint(self, sp: float | np.ndarray) -> bool:
        """Whether the FSAL stage of the last step still holds: the set point is the cached one."""
        cached = self._cache_sp
        if self._cache is None or cached is None:
            return False
        if sp is cached:
            return True
        if isinstance(sp, float):
            return isinstance(cached, float) and sp == cached
        return isinstance(cached, np.ndarray) and np.array_equal(sp, cached)

    def step(self, setpoint_wfn_deg: float | np.ndarray) -> None:
        """Advance every boat one ``dt_s`` toward its set point (scalar or one per boat)."""
        self._impl(self._checked_setpoint(setpoint_wfn_deg))

    def run(self, setpoint_wfn_deg: float | np.ndarray, n_steps: int) -> None:
        """Take ``n_steps`` steps toward fixed set points."""
        sp = self._checked_setpoint(setpoint_wfn_deg)
        impl = self._impl
        for _ in range(n_steps):
            impl(sp)

    def _error(self, sp: float | np.ndarray, yl: np.ndarray, rl: np.ndarray, out: np.ndarray) -> np.ndarray:
        """``SP - y1_seen - gd * rate_seen`` into ``out``."""
        np.subtract(sp, yl, out=out)
        if self._has_gd:
            np.multiply(rl, self._gd, out=self._t_err)
            out -= self._t_err
        return out

    def _law_2stages(self, sp: float | np.ndarray, t: float, y_seen: object, rate_seen: object) -> np.ndarray:
        """``accel * sin(R_a)`` at the stages t + dt/2 and t + dt in one ``(2, n)`` pass (rows 0 and 1).

        ``y_seen`` and ``rate_seen`` are the lagged values of both stages: a ``(2, n)`` array or a pair.
        """
        err = self._e2
        if isinstance(y_seen, np.ndarray):
            np.subtract(sp, y_seen, out=err)
            if self._has_gd:
                np.multiply(rate_seen, self._gd, out=self._t2)
                err -= self._t2
        else:
            for i in (0, 1):
                self._error(sp, y_seen[i], rate_seen[i], err[i])  # type: ignore[index]
        return self._law_accel(err, self._noise_2stages(t), self._a2, (self._t2, self._s2))

    def _noise_2stages(self, t: float) -> np.ndarray | None:
        """The noise at the stages t + dt/2 and t + dt: None, one shared draw, or both rows of ``_x2``."""
        xh = self._noise_at(t + 0.5 * self._dt)
        x1 = self._noise_at(t + self._dt)
        if xh is not None and xh is not x1:  # a new draw between the two stages
            self._x2[0] = xh
            self._x2[1] = x1
            xh = self._x2
        return xh

    def _rows(self, k: int) -> tuple[int, int]:
        """The delay line's rows of step ``k``'s start and end (the line is a ring of ``_size`` rows)."""
        return k % self._size, (k + 1) % self._size

    def _step_history(self, sp: float | np.ndarray) -> None:
        """One latency for every boat: the lagged values are whole rows of the delay line."""
        dt = self._dt
        k = self._k
        base, s1 = self._rows(k)
        buf = self._buf
        damp = self._damp
        t = k * dt
        ylh, rlh = self._lag_rows(self._plans[1], base, buf["ylh"], buf["rlh"])
        yl1, rl1 = self._lag_rows(self._plans[2], base, buf["yl1"], buf["rl1"])
        # the stage at t is the previous step's stage at t + dt (same lag point, same noise) when the set
        # point is unchanged (FSAL); recomputed otherwise
        cache = self._cache
        if self._same_setpoint(sp):
            k1r, rl0 = cache
        else:
            yl0, rl0 = self._lag_rows(self._plans[0], base, buf["yl0"], buf["rl0"])
            rl0 = rl0.copy()
            k1r = self._law_accel(self._error(sp, yl0, rl0, buf["e"]), self._noise_at(t), np.empty(self._n))
            if not self._sensor:
                k1r -= damp * rl0
        acc = self._law_2stages(sp, t, (ylh, yl1), (rlh, rl1))
        ah, a1 = acc[0], acc[1]
        h6 = dt / 6.0
        tmp = buf["tmp"]
        ry, rr, fyr, frr, fyl, frl = self._ry, self._rr, self._fyr, self._frr, self._fyl, self._frl
        y, r = ry[base], rr[base]
        y_new, r_new = ry[s1], rr[s1]
        # A deliberate twin of YawStepper's RK4 (_step_history, _rk4_sensor: the same stages, on arrays; one
        # shared kernel would cost the scalar stepper a call per stage): test_batch_boat_equals_single_stepper
        # (tests/model/test_model_batch.py) checks every boat against its scalar stepper.
        if self._sensor:
            # k1r held accel*sin(R_a0) only; the drag acts on the plant's own rate
            a0 = k1r
            k1r = a0 - damp * r
            k2y = r + 0.5 * dt * k1r
            k2r = ah - damp * k2y
            k3y = r + 0.5 * dt * k2r
            k3r = ah - damp * k3y
            k4y = r + dt * k3r
            k4r = a1 - damp * k4y
            fy0, fr0 = r.copy(), k1r
            np.add(y, h6 * (r + 2.0 * (k2y + k3y) + k4y), out=y_new)
            np.add(r, h6 * (k1r + 2.0 * (k2r + k3r) + k4r), out=r_new)
            fyr[base] = fy0
            frr[base] = fr0
            fyl[s1] = r_new
            frl[s1] = a1 - damp * r_new
            self._cache = (a1.copy(), rl1.copy())
        else:
            # appendix 5.2: f(1) = ylag(2), drag on ylag(2); the stages see lagged values only
            np.multiply(rl1, damp, out=tmp)
            # k4 is the left derivative at t + dt: written straight into the delay line's row
            k4r = np.subtract(a1, tmp, out=frl[s1])
            np.multiply(rlh, damp, out=tmp)
            ah -= tmp  # = khr
            np.add(rl0, rl1, out=tmp)
            np.multiply(rlh, 4.0, out=buf["t4"])
            tmp += buf["t4"]
            tmp *= h6
            np.add(y, tmp, out=y_new)
            np.add(k1r, k4r, out=tmp)
            ah *= 4.0
            tmp += ah
            tmp *= h6
            np.add(r, tmp, out=r_new)
            fyr[base] = rl0
            frr[base] = k1r
            fyl[s1] = rl1
            # k4 already sits in frl[s1]; rows of the delay line stay put for `size` steps, so the
            # cache holds views of them
            self._cache = (frl[s1], fyl[s1])
        self._cache_sp = sp
        self._k = k + 1

    def _step_nodelay(self, sp: float | np.ndarray) -> None:
        """tau == 0 for every boat: classical RK4, the controller sees each stage state (in place)."""
        dt = self._dt
        k = self._k
        base, s1 = self._rows(k)
        t = k * dt
        damp = self._damp
        buf = self._nd
        y = self._ry[base]
        r = self._rr[base]
        hh = 0.5 * dt
        e, tmp = buf["e"], buf["tmp"]
        ys, rs = buf["ys"], buf["rs"]
        acc_y, acc_r = buf["acc_y"], buf["acc_r"]
        kr = buf["kr"]
        # stage 1 at (y, r)
        self._law_accel(self._error(sp, y, r, e), self._noise_at(t), kr)
        np.multiply(r, damp, out=tmp)
        kr -= tmp
        np.copyto(acc_y, r)
        np.copyto(acc_r, kr)
        for i, (h, weight, t_stage) in enumerate(((hh, 2.0, t + hh), (hh, 2.0, t + hh), (dt, 1.0, t + dt))):
            # stage state from the previous stage's slopes: y + h * k_y (k_y = the previous stage's rate)
            prev_rate = r if i == 0 else rs
            np.multiply(prev_rate, h, out=tmp)
            np.add(y, tmp, out=ys)
            np.multiply(kr, h, out=tmp)
            np.add(r, tmp, out=rs)
            self._law_accel(self._error(sp, ys, rs, e), self._noise_at(t_stage), kr)
            np.multiply(rs, damp, out=tmp)
            kr -= tmp
            np.multiply(rs, weight, out=tmp)
            acc_y += tmp
            np.multiply(kr, weight, out=tmp)
            acc_r += tmp
        acc_y *= dt / 6.0
        acc_r *= dt / 6.0
        np.add(y, acc_y, out=self._ry[s1])
        np.add(r, acc_r, out=self._rr[s1])
        self._k = k + 1
