"""The yaw stepper's history scheme (latency >= one step): the run of many steps, in Python and compiled.

:class:`~mavsail.model.stepper.YawStepper` hands every run of steps under this scheme to :func:`run_history`,
which is one of two implementations of the same arithmetic:

- :func:`run_history_py`, plain Python: the whole run in one function with the state in locals (no call
  and no attribute round trip per step);
- :func:`run_history_compiled`, the C extension ``mavsail.model._stepcore`` for every step that draws no
  noise, and :func:`run_history_py` for the steps that do (the numpy generator stays in Python).

Both give the same numbers bit for bit (``tests/model/test_stepper_core.py``). The compiled one is used
when the extension was built at install time and ``MAVSAIL_PURE_PYTHON`` is not set (see
:mod:`mavsail.compiled`); :data:`COMPILED_CORE` says which runs.

The stepper's constants for this scheme reach both through one tuple, ``YawStepper._history_consts``, in
the order :data:`CONSTS_FIELDS` names (the C code reads it by position, so the two must agree).
"""

from __future__ import annotations

import math
from math import sin
from typing import Any

from mavsail import compiled

__all__ = ["COMPILED_CORE", "CONSTS_FIELDS", "rk4_sensor", "run_history", "run_history_compiled",
           "run_history_py"]

_DEG = math.pi / 180.0
_NAN = math.nan

#: The fields of ``YawStepper._history_consts``, in order: the step, the initial time, the ring's size and
#: its six lists, the lag plans of the stages at t + dt/2 and t + dt (offsets and weights, as
#: ``stepper._lag_plan`` gives them), the plant, the law and its limits, the noise, the delay mode, and the
#: degree.
CONSTS_FIELDS = (
    "dt", "t0", "size", "ry", "rr", "fyl", "frl", "fyr", "frr",
    "pa1", "pb1", "wa1", "wfa1", "wb1", "wfb1", "pa2", "pb2", "wa2", "wfa2", "wb2", "wfb2",
    "accel", "damp", "h6", "mode", "gp", "gd", "gi", "lim", "ilim", "noise_std", "sensor", "deg",
)


def rk4_sensor(y: float, r: float, a0: float, ah: float, a1: float, damp: float,
               dt: float) -> tuple[float, float, float, float, float, float]:
    """RK4 of the "sensor" delay mode (the plant on its own rate, the lag only in the controller's inputs).

    Returns the new heading and rate and the derivatives (y', r') at the step's start and end. A deliberate
    twin of the batch's RK4 (``BatchYawStepper._step_history``, ``PerBoatLags._step_per_boat``): this one on
    floats, that one on arrays in place; ``tests/model/test_model_batch.py`` checks them equal.
    """
    h6 = dt / 6.0
    k1r = a0 - damp * r
    k2y = r + 0.5 * dt * k1r
    k2r = ah - damp * k2y
    k3y = r + 0.5 * dt * k2r
    k3r = ah - damp * k3y
    k4y = r + dt * k3r
    k4r = a1 - damp * k4y
    y_new = y + h6 * (r + 2.0 * (k2y + k3y) + k4y)
    r_new = r + h6 * (k1r + 2.0 * (k2r + k3r) + k4r)
    return y_new, r_new, r, k1r, r_new, a1 - damp * r_new


def _draws(st: Any, t: float, dt: float) -> tuple[float, float, float]:
    """The noise of a step's three stages when a draw is due in it (each stage draws if its time has come)."""
    x0 = st._noise if t < st._noise_next_t else st._noise_at(t)
    xh = st._noise if t + 0.5 * dt < st._noise_next_t else st._noise_at(t + 0.5 * dt)
    x1 = st._noise if t + dt < st._noise_next_t else st._noise_at(t + dt)
    return x0, xh, x1


def run_history_py(st: Any, sp: float, cmd: float | None, n: int) -> None:
    """Take ``n`` steps of the history scheme toward ``sp``, or with the rudder held at ``cmd`` if not None.

    Every lagged value lies in the stored history, and the RK4 stages share lagged inputs. The stage at t
    is usually the last step's stage at t + dt (same lagged inputs and noise), so it reuses that stage's
    rudder sine when the angle is the same (a NaN angle stands for none, equal to nothing); a held rudder
    takes one sine for the whole run.
    """
    if n <= 0:
        return
    (dt, t0, size, ry, rr, fyl, frl, fyr, frr, pa1, pb1, wa1, wfa1, wb1, wfb1, pa2, pb2, wa2, wfa2, wb2, wfb2,
     accel, damp, h6, mode, gp, gd, gi, lim, ilim, noise_std, sensor, deg) = st._history_consts
    k0, y, r, integral = st._k, st._y, st._r, st._integral
    yl0, rl0, ra_last, a_last = st._yl0, st._rl0, st._ra_last, st._a_last
    noise, noise_next_t = st._noise, st._noise_next_t
    a_held = 0.0 if cmd is None else accel * sin(cmd * deg)
    ra0 = ie0 = 0.0
    for k in range(k0, k0 + n):
        # a plan's offsets lie in [-size, 0]: negative list indices wrap the ring without a modulo
        base = k % size
        a, b = base + pa1, base + pb1
        ylh = ry[a] * wa1 + fyr[a] * wfa1 + ry[b] * wb1 + fyl[b] * wfb1
        rlh = rr[a] * wa1 + frr[a] * wfa1 + rr[b] * wb1 + frl[b] * wfb1
        a, b = base + pa2, base + pb2
        yl1 = ry[a] * wa2 + fyr[a] * wfa2 + ry[b] * wb2 + fyl[b] * wfb2
        rl1 = rr[a] * wa2 + frr[a] * wfa2 + rr[b] * wb2 + frl[b] * wfb2
        if cmd is None:
            iz = gi * integral
            e0 = sp - yl0 - gd * rl0 + iz
            eh = sp - ylh - gd * rlh + iz
            e1 = sp - yl1 - gd * rl1 + iz
            ie0 = sp - yl0  # what the integral sums: the heading error the controller sees
            if noise_std == 0.0:
                x0 = xh = x1 = 0.0
            elif (t := t0 + k * dt) + dt < noise_next_t:  # no draw due in this step
                x0 = xh = x1 = noise
            else:
                x0, xh, x1 = _draws(st, t, dt)
                noise, noise_next_t = st._noise, st._noise_next_t
            if mode == 1:
                # appendix 5.2: sign(e) * Gp * min(|e + X|, 35); the noise only inside abs()
                m0, mh, m1 = abs(e0 + x0), abs(eh + xh), abs(e1 + x1)
                ra0 = (gp if e0 > 0.0 else (-gp if e0 < 0.0 else 0.0)) * (lim if m0 > lim else m0)
                ra_h = (gp if eh > 0.0 else (-gp if eh < 0.0 else 0.0)) * (lim if mh > lim else mh)
                ra1 = (gp if e1 > 0.0 else (-gp if e1 < 0.0 else 0.0)) * (lim if m1 > lim else m1)
            else:
                ra0, ra_h, ra1 = gp * (e0 + x0), gp * (eh + xh), gp * (e1 + x1)
                if mode == 2:  # the rudder stop
                    ra0 = lim if ra0 > lim else (-lim if ra0 < -lim else ra0)
                    ra_h = lim if ra_h > lim else (-lim if ra_h < -lim else ra_h)
                    ra1 = lim if ra1 > lim else (-lim if ra1 < -lim else ra1)
            a0 = a_last if ra_last == ra0 else accel * sin(ra0 * deg)
            ah, a1 = accel * sin(ra_h * deg), accel * sin(ra1 * deg)
            ra_last, a_last = ra1, a1
        else:
            ra0 = cmd  # a held rudder (MANUAL, disarmed): no law, no noise, the integral stands still
            a0 = ah = a1 = a_held
            ra_last = _NAN
        if sensor:
            y_new, r_new, fy0, fr0, fy1, fr1 = rk4_sensor(y, r, a0, ah, a1, damp, dt)
        else:
            # appendix 5.2: f(1) = ylag(2), drag on ylag(2): the stages depend only on lagged values
            k1r = a0 - damp * rl0
            k4r = a1 - damp * rl1
            y_new = y + h6 * (rl0 + 4.0 * rlh + rl1)
            r_new = r + h6 * (k1r + 4.0 * (ah - damp * rlh) + k4r)
            fy0, fr0 = rl0, k1r
            fy1, fr1 = rl1, k4r
        # pairs, not a 4-tuple assignment: that one builds and unpacks a tuple
        fyr[base], frr[base] = fy0, fr0
        s1 = base + 1 - size  # the next slot as a negative index (0 after the last slot)
        ry[s1], rr[s1] = y_new, r_new
        fyl[s1], frl[s1] = fy1, fr1
        y, r = y_new, r_new
        yl0, rl0 = yl1, rl1
        if gi != 0.0:
            z = integral + ie0 * dt
            integral = ilim if z > ilim else (-ilim if z < -ilim else z)
    st._k, st._y, st._r, st._rudder, st._integral = k0 + n, y, r, ra0, integral
    st._yl0, st._rl0, st._ra_last, st._a_last = yl0, rl0, ra_last, a_last


def _load_core() -> Any:
    if not compiled.ALLOWED:
        return None
    try:
        from mavsail.model import _stepcore  # type: ignore[attr-defined]
    except ImportError:
        return None
    return _stepcore


_core = _load_core()
#: True when the history scheme runs in the compiled core (:func:`run_history_compiled`), False when in
#: plain Python (the extension not built, or ``MAVSAIL_PURE_PYTHON=1``).
COMPILED_CORE: bool = _core is not None


def run_history_compiled(st: Any, sp: float, cmd: float | None, n: int) -> None:
    """:func:`run_history_py`'s steps in C, except each step that draws noise, which Python takes."""
    run_c = _core.run_history
    while n > 0:
        done = run_c(st, sp, cmd, n)
        if done < n:  # the next step draws
            run_history_py(st, sp, cmd, 1)
            done += 1
        n -= done


#: The implementation the stepper uses for the history scheme (read when a stepper is configured).
run_history = run_history_compiled if COMPILED_CORE else run_history_py
