"""The critical latency: the smallest delay at which the heading loop stops settling (Eq. (18), Fig. 10).

Linearised about the set point (``x = y1 - SP``, ``sind(R_a) ~ R_a pi/180``, no limit bound, no noise) with
stiffness ``a = rudder_accel * gp * pi/180``, derivative ``a * gd`` and damping ``b``, the loop is a
linear delay equation whose characteristic equation in ``E = exp(-s tau)`` is a polynomial:

- ``delay_mode="appendix"`` (appendix 5.2: dy1/dt = rate(t - tau), drag on the lagged rate)::

      s^2 + (a gd + b) s E + a E^2 = 0

- ``delay_mode="sensor"`` (only the controller sees stale data)::

      s^2 + b s + a (1 + gd s) E = 0

With the integral gain ``gi`` (the integral sums the heading the controller sees) ``a`` becomes
``a (1 + gi / s)`` in both.

A root crosses the imaginary axis at ``s = i w`` when a solution ``E(i w)`` of that polynomial has
``|E| = 1``; then ``tau = -arg(E) / w`` (mod ``2 pi / w``). :func:`critical_delay` finds the crossing
frequencies with ``scipy.optimize.brentq`` and returns the smallest such tau (at tau = 0 the loop is
stable for positive gains and no integral gain, so the first crossing is the onset of instability);
:func:`critical_latency_s` finds them in closed form, at every frequency.

:func:`simulated_critical_delay` confirms it without the linear algebra: it bisects on the sign of the
growth rate of a small (linear-regime) oscillation simulated by :class:`~mavsail.model.stepper.YawStepper`.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mavsail.model.dynamics import linear_coefficients
from mavsail.model.params import ParameterError, YawModel
from mavsail.model.stepper import YawStepper

__all__ = [
    "CriticalDelay",
    "characteristic",
    "critical_delay",
    "critical_latency_s",
    "crossings",
    "growth_rate_per_s",
    "rightmost_root",
    "simulated_critical_delay",
]


@dataclass(frozen=True)
class CriticalDelay:
    """Where the linearised loop loses stability.

    ``latency_s``: the critical delay; ``crossing_rad_s``: the frequency of the root on the imaginary axis
    (the oscillation the boat settles into at onset); ``period_s``: ``2 pi / crossing_rad_s``.
    """

    latency_s: float
    crossing_rad_s: float
    period_s: float
    delay_mode: str


def _e_roots(model: YawModel, s: complex) -> list[complex]:
    """The values of E = exp(-s tau) that solve the characteristic polynomial at s, the smaller first."""
    a, a_gd, b = linear_coefficients(model)
    gi = model.controller.gi
    if model.controller.delay_mode == "appendix":
        c = a_gd + b
        if gi == 0.0:
            # a E^2 + (a gd + b) s E + s^2 = 0
            disc = cmath.sqrt((c * s) ** 2 - 4.0 * a * s * s)
            big = -c * s - disc  # at s = i w: -i w (c + sqrt(c^2 - 4a)) or -i w c - w sqrt(4a - c^2)
            # the other root from the product of the two (s^2 / a): -c s + disc cancels when 4a << c^2
            return [2.0 * s * s / big, big / (2.0 * a)]
        # a (s + gi) E^2 + c s^2 E + s^3 = 0: the larger root from the sum without cancellation, the
        # smaller from the product
        qa, qb, qc = a * (s + gi), c * s * s, s * s * s
        disc = cmath.sqrt(qb * qb - 4.0 * qa * qc)
        big = -0.5 * (qb + disc) if abs(qb + disc) >= abs(qb - disc) else -0.5 * (qb - disc)
        return [qc / big, big / qa]
    # (a + a gd s + a gi / s) E + s^2 + b s = 0
    if gi == 0.0:
        return [-(s * s + b * s) / (a + a_gd * s)]
    return [-(s * s + b * s) * s / ((a + a_gd * s) * s + a * gi)]


def characteristic(model: YawModel, s: complex, latency_s: float) -> complex:
    """The characteristic function D(s) at latency ``latency_s``; its zeros are the loop's eigenvalues."""
    a, a_gd, b = linear_coefficients(model)
    integral = a * model.controller.gi / s if model.controller.gi != 0.0 else 0.0
    e = cmath.exp(-s * latency_s)
    if model.controller.delay_mode == "appendix":
        return s * s + (a_gd + b) * s * e + (a + integral) * e * e
    return s * s + b * s + (a + a_gd * s + integral) * e


def _crossing_bracket_rad_s(model: YawModel) -> tuple[float, float]:
    """Frequencies below and above every crossing, from bounds on the polynomials' coefficients alone.

    Appendix (``c = a gd + b``): ``|E| = 1`` needs ``w = sqrt(a)`` or ``w |c +- sqrt(c^2 - 4a)| = 2a``,
    which lies between ``a / c`` and ``c``. Sensor: ``w^2 (w^2 + b^2) = a^2 (1 + gd^2 w^2)`` puts ``w^2``
    between ``a^2 / (|p| + a)`` and ``|p| + a`` with ``p = (a gd)^2 - b^2``. With an integral gain, Fujiwara's
    bounds on the roots of :func:`_crossing_polynomial` and of its reverse. A factor of 2 either side.
    """
    a, a_gd, b = linear_coefficients(model)
    if model.controller.gi != 0.0:
        coefs = _crossing_polynomial(model)  # lowest power first, constant term non-zero
        if coefs.size < 2:
            return 1.0, 1.0  # no crossing: an empty scan
        lo, hi = 1.0 / math.sqrt(_fujiwara_bound(coefs)), math.sqrt(_fujiwara_bound(coefs[::-1]))
    elif model.controller.delay_mode == "appendix":
        c = a_gd + b
        root_a = math.sqrt(a)
        lo, hi = (min(root_a, a / c), max(root_a, c)) if c > 0.0 else (root_a, root_a)
    else:
        span = abs(a_gd * a_gd - b * b) + a
        lo, hi = a / math.sqrt(span), math.sqrt(span)
    return 0.5 * lo, 2.0 * hi


def _fujiwara_bound(coefs_high_first: np.ndarray) -> float:
    """An upper bound on the moduli of a polynomial's roots (Fujiwara), coefficients highest power first."""
    lead = coefs_high_first[0]
    n = coefs_high_first.size - 1
    terms = [abs(coefs_high_first[k] / lead) ** (1.0 / k) for k in range(1, n + 1)]
    terms[-1] = abs(coefs_high_first[n] / (2.0 * lead)) ** (1.0 / n)
    return 2.0 * max(terms)


def critical_delay(model: YawModel, w_max_rad_s: float | None = None) -> CriticalDelay:
    """The smallest latency at which a root of the linearised loop reaches the imaginary axis.

    A scan of ``|E(i w)| - 1`` with brentq at each sign change: the reference :func:`critical_latency_s`'s
    closed form is checked against.

    Parameters
    ----------
    model : YawModel
        Boat, environment and controller (``gp > 0``); its own ``latency_s`` is ignored.
    w_max_rad_s : float, optional
        Upper end of the frequency scan; by default a bound above every crossing
        (:func:`_crossing_bracket_rad_s`), so none is missed.

    Returns
    -------
    CriticalDelay
        ``latency_s = inf`` if no root crosses below ``w_max_rad_s``.
    """
    from scipy.optimize import brentq  # here, not at import: the live boat uses critical_latency_s only

    a, a_gd, b = linear_coefficients(model)
    if not a > 0.0:
        raise ParameterError("critical_delay needs a positive loop gain (gp > 0 and a moving boat)")
    if not a_gd + b > model.controller.gi:  # Routh-Hurwitz on s^3 + c s^2 + a s + a gi: unstable undelayed
        return CriticalDelay(0.0, math.nan, math.nan, model.controller.delay_mode)
    n_roots = 2 if model.controller.delay_mode == "appendix" else 1

    def mag(w: float, i: int) -> float:
        return abs(_e_roots(model, complex(0.0, w))[i]) - 1.0

    w_lo, w_hi = _crossing_bracket_rad_s(model)
    if w_max_rad_s is not None:
        w_hi = min(w_hi, w_max_rad_s)
    if not w_hi > w_lo:
        return CriticalDelay(math.inf, math.nan, math.nan, model.controller.delay_mode)
    # ~570 points a decade (4000 over 1e-4..1e3 before): each branch's |E| - 1 changes sign once in all
    grid = np.geomspace(w_lo, w_hi, max(4000, round(570 * math.log10(w_hi / w_lo))))
    best: tuple[float, float] | None = None
    for i in range(n_roots):
        values = [mag(w, i) for w in grid]
        for w_lo, w_hi, v_lo, v_hi in zip(grid, grid[1:], values, values[1:], strict=False):
            if v_lo == 0.0 or v_lo * v_hi < 0.0:
                w = w_lo if v_lo == 0.0 else brentq(mag, w_lo, w_hi, args=(i,), xtol=1e-14, rtol=1e-14)
                e = _e_roots(model, complex(0.0, w))[i]
                tau = (-cmath.phase(e)) % (2.0 * math.pi) / w
                if best is None or tau < best[0]:
                    best = (tau, w)
            elif abs(v_lo) < 1e-12 and abs(v_hi) < 1e-12:
                # |E| = 1 on a whole band (the appendix P loop with c^2 < 4a has |E| = w / sqrt(a) exactly,
                # so this does not arise; kept so a degenerate model cannot loop silently)
                raise ParameterError("degenerate characteristic equation: |E| = 1 on a frequency band")
    if best is None:
        return CriticalDelay(math.inf, math.nan, math.nan, model.controller.delay_mode)
    tau, w = best
    return CriticalDelay(float(tau), float(w), 2.0 * math.pi / w, model.controller.delay_mode)


def _loop_coefficients(model: YawModel) -> tuple[float, float, float]:
    """:func:`linear_coefficients`, or ParameterError without a positive loop gain."""
    a, a_gd, b = linear_coefficients(model)
    if not a > 0.0:
        raise ParameterError("the critical latency needs a positive loop gain (gp > 0 and a moving boat)")
    return a, a_gd, b


def crossings(model: YawModel) -> list[tuple[float, float]]:
    """Every point where a root of the linearised loop meets the imaginary axis, as ``(w, tau)`` pairs.

    At ``s = i w`` a solution ``E`` of the characteristic polynomial has ``|E| = 1`` and
    ``tau = -arg(E) / w`` (the smallest non-negative one). Without an integral gain each solution's
    ``|E(i w)|`` grows monotonically with ``w`` and passes 1 exactly once, so the list is complete at every
    frequency: nothing above or below a scan's range can be left out. Raises ParameterError without a
    positive loop gain.

    - appendix, ``c = a gd + b``: ``E = i w (-c +- sqrt(c^2 - 4a)) / (2a)``. When ``c^2 < 4a`` both have
      ``|E| = w / sqrt(a)``; at ``w = sqrt(a)``, ``E = (+-q - i c) / (2 sqrt(a))`` with
      ``q = sqrt(4a - c^2)``, so ``w tau = atan2(c, q)`` or ``pi - atan2(c, q)``. Otherwise each ``|E|`` is
      ``w`` times a constant, the frequencies are ``(c + r) / 2`` and ``2a / (c + r)`` with
      ``r = sqrt(c^2 - 4a)`` (their product is ``a``; so written neither cancels when ``4a`` is tiny beside
      ``c^2``) and ``E = -i`` at both: ``w tau = pi / 2``.
    - sensor: ``E = (w^2 - i b w) / (a + i a gd w)``; ``|E| = 1`` where
      ``w^2 (w^2 + b^2) = a^2 (1 + gd^2 w^2)``, a quadratic in ``w^2`` whose one positive root is
      ``(p + sqrt(p^2 + 4a^2)) / 2`` with ``p = (a gd)^2 - b^2`` (taken as ``2a^2 / (sqrt(p^2 + 4a^2) - p)``
      when ``p < 0``), and ``w tau = atan2(b, w) + atan2(a gd w, a)``.

    With an integral gain ``gi`` (multiplied through by ``s``) the equations are ``s^3 + c s^2 E + a (s + gi)
    E^2 = 0`` and ``s^3 + b s^2 + a (gd s^2 + s + gi) E = 0``, and the frequencies are the positive roots of
    :func:`_crossing_polynomial` in ``w^2`` (up to six, not all with ``|E| = 1``), each polished on
    ``log |E(i w)|`` and kept only where a solution lies on the unit circle.
    """
    a, a_gd, b = _loop_coefficients(model)
    if model.controller.gi != 0.0:
        return _integral_crossings(model)
    if model.controller.delay_mode == "appendix":
        c = a_gd + b
        disc = c * c - 4.0 * a
        if disc < 0.0:
            w = math.sqrt(a)
            phase = math.atan2(c, math.sqrt(-disc))
            return [(w, phase / w), (w, (math.pi - phase) / w)]
        big = c + math.sqrt(disc)
        return [(w, 0.5 * math.pi / w) for w in (0.5 * big, 2.0 * a / big)]
    p = a_gd * a_gd - b * b
    q = math.hypot(p, 2.0 * a)
    w = math.sqrt(0.5 * (p + q) if p >= 0.0 else 2.0 * a * a / (q - p))
    return [(w, (math.atan2(b, w) + math.atan2(a_gd * w, a)) / w)]


def _crossing_polynomial(model: YawModel) -> np.ndarray:
    """With an integral gain: a polynomial in ``x = w^2`` (lowest power first) zero at every crossing.

    Its roots at ``x = 0`` (where ``(a gi)^2`` underflows) are divided out: the constant term is not zero.

    Sensor: ``|s^3 + b s^2|^2 = a^2 |gd s^2 + s + gi|^2`` at ``s = i w``, a cubic. Appendix: a quadratic
    ``A E^2 + B E + C`` has a root on the unit circle only where it shares one with its reciprocal
    ``conj(C) E^2 + conj(B) E + conj(A)``, that is where their resultant
    ``(|A|^2 - |C|^2)^2 - |A conj(B) - B conj(C)|^2`` vanishes:
    ``(a^2 gi^2 + a^2 x - x^3)^2 - c^2 x^2 (a^2 gi^2 + x (a - x)^2)``, a sextic (it also vanishes where the
    two roots are each other's reflection in the circle, hence the check on ``|E|``)."""
    a, a_gd, b = linear_coefficients(model)
    gi = model.controller.gi
    if model.controller.delay_mode == "sensor":
        return np.trim_zeros(np.array([-(a * gi) ** 2, a * a * (2.0 * gi * a_gd / a - 1.0),
                                       b * b - a_gd * a_gd, 1.0]), "f")
    c2 = (a_gd + b) ** 2
    g2 = (a * gi) ** 2
    u = np.array([g2, a * a, 0.0, -1.0])
    v = c2 * np.array([0.0, 0.0, g2, a * a, -2.0 * a, 1.0])
    return np.trim_zeros(np.convolve(u, u) - np.append(v, 0.0), "f")


def _integral_crossings(model: YawModel) -> list[tuple[float, float]]:
    coefs = _crossing_polynomial(model)
    if coefs.size < 2:
        return []
    scale = _fujiwara_bound(coefs[::-1])  # x = scale * y puts the largest roots near 1
    found: list[tuple[float, float]] = []
    for y in np.roots((coefs * scale ** np.arange(coefs.size))[::-1]):
        if not (y.real > 0.0 and abs(y.imag) <= 1e-4 * abs(y)):
            continue
        crossing = _polish(model, math.sqrt(y.real * scale))
        if crossing is not None and all(abs(crossing[0] - w) > 1e-9 * w for w, _ in found):
            found.append(crossing)
    return found


def _polish(model: YawModel, w: float) -> tuple[float, float] | None:
    """Newton on ``log |E(i w)|`` of the solution nearest the unit circle: ``(w, tau)``, None if off it."""
    i = min((0, 1) if model.controller.delay_mode == "appendix" else (0,),
            key=lambda k: abs(math.log(abs(_e_roots(model, complex(0.0, w))[k]))))
    for _ in range(40):
        f = math.log(abs(_e_roots(model, complex(0.0, w))[i]))
        if abs(f) <= 1e-14:
            break
        h = 1e-6 * w
        slope = (math.log(abs(_e_roots(model, complex(0.0, w + h))[i]))
                 - math.log(abs(_e_roots(model, complex(0.0, w - h))[i]))) / (2.0 * h)
        if not (slope != 0.0 and math.isfinite(slope)):
            return None
        step = f / slope
        w -= step
        if not w > 0.0:
            return None
        if abs(step) <= 1e-14 * w:
            break
    e = _e_roots(model, complex(0.0, w))[i]
    if not abs(math.log(abs(e))) <= 1e-9:
        return None
    return w, (-cmath.phase(e)) % (2.0 * math.pi) / w


def critical_latency_s(model: YawModel) -> float:
    """The critical delay of :func:`critical_delay` in closed form: no scan, no scipy, microseconds.

    The smallest delay of :func:`crossings`, at whatever frequency: a stiff derivative loop crosses at
    thousands of rad/s with a critical delay of a millisecond, and the boat's fixed step does not make such a
    crossing harmless (the heading oscillation grows until the rudder limit holds it, the boat spinning at
    hundreds of rad/s). The live boat calls it on every parameter change to warn when the latency is past it.
    With an integral gain the loop may not settle even without a delay (the cubic
    ``s^3 + c s^2 + a s + a gi`` needs ``c > gi``, Routh-Hurwitz): then 0. Raises ParameterError without a
    positive loop gain.
    """
    _, a_gd, b = _loop_coefficients(model)
    if not a_gd + b > model.controller.gi:
        return 0.0  # unsettled at no delay: the crossings cannot change that
    return min((tau for _, tau in crossings(model)), default=math.inf)


def rightmost_root(model: YawModel, latency_s: float, guess: complex) -> complex:
    """A root of the characteristic function near ``guess`` (Newton's method on D(s))."""
    s = guess
    h = 1e-7
    for _ in range(100):
        d = characteristic(model, s, latency_s)
        dd = (characteristic(model, s + h, latency_s) - characteristic(model, s - h, latency_s)) / (2 * h)
        step = d / dd
        s -= step
        if abs(step) < 1e-13 * max(1.0, abs(s)):
            break
    return s


def growth_rate_per_s(
    model: YawModel,
    latency_s: float,
    *,
    amplitude_deg: float = 1.0,
    t_end_s: float = 24.0,
    dt_s: float = 0.002,
) -> float:
    """Growth rate (1/s) of a small oscillation, simulated: < 0 settles, > 0 grows.

    The boat starts ``amplitude_deg`` off the set point at rest (history y1 = HP, rate = 0) and is
    stepped without noise; the rate is the least-squares slope of log |peak error| over the second half
    of the run. At 1 degree the rudder stays within 0.1 degree and the loop is linear to ~1e-6.
    """
    m = model.with_controller(latency_s=latency_s, noise_std_deg=0.0)
    stepper = YawStepper(m, dt_s, y1_wfn_deg=amplitude_deg)
    n = round(t_end_s / dt_s)
    err = np.empty(n)
    step = stepper.step
    for i in range(n):
        step(0.0)
        err[i] = stepper.y1_wfn_deg
    half = err[n // 2:]
    mag = np.abs(half)
    peaks = np.nonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] >= mag[2:]))[0] + 1
    if peaks.size < 3:
        # no oscillation: compare the ends of the window
        return math.log(max(mag[-1], 1e-300) / max(mag[0], 1e-300)) / (half.size * dt_s)
    t = (peaks + n // 2) * dt_s
    slope = np.polyfit(t, np.log(np.maximum(mag[peaks], 1e-300)), 1)[0]
    return float(slope)


def simulated_critical_delay(
    model: YawModel,
    lo_s: float = 0.0,
    hi_s: float | None = None,
    tol_s: float = 1e-4,
    *,
    rate: Callable[[YawModel, float], float] = growth_rate_per_s,
) -> tuple[float, int]:
    """Bisect on the simulated onset of non-settling (growth rate crossing 0); return (tau, simulations).

    ``hi_s`` defaults to doubling from 0.05 s until the oscillation grows.
    """
    if rate(model, lo_s) >= 0.0:
        raise ParameterError(f"the loop does not settle even at latency {lo_s} s")
    runs = 1
    if hi_s is None:
        hi_s = 0.05
        while rate(model, hi_s) < 0.0:
            runs += 1
            lo_s, hi_s = hi_s, 2.0 * hi_s
            if hi_s > 10.0:
                raise ParameterError("no onset of non-settling below 10 s of latency")
        runs += 1
    while hi_s - lo_s > tol_s:
        mid = 0.5 * (lo_s + hi_s)
        runs += 1
        if rate(model, mid) < 0.0:
            lo_s = mid
        else:
            hi_s = mid
    return 0.5 * (lo_s + hi_s), runs
