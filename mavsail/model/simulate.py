"""Offline runs of one boat: ``simulate()`` steps the live :class:`YawStepper` and records the trajectory.

Also the step-response measures the paper's claims are judged by (overshoot, settling time, the
number of overshoots, whether the heading settles at all).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mavsail.model.params import ParameterError, YawModel
from mavsail.model.stepper import YawStepper

__all__ = ["SimulationResult", "StepMetrics", "simulate", "step_metrics"]


@dataclass(frozen=True)
class SimulationResult:
    """A recorded trajectory: arrays of equal length, time in s, angles in degrees west of north.

    ``rudder_left_deg[i]`` is the rudder the step starting at ``t_s[i]`` applied (the last entry repeats
    the one before, as no step starts there).
    """

    t_s: np.ndarray
    y1_wfn_deg: np.ndarray
    rate_wfn_deg_s: np.ndarray
    rudder_left_deg: np.ndarray
    setpoint_wfn_deg: float
    model: YawModel


def simulate(
    model: YawModel,
    setpoint_wfn_deg: float,
    t_end_s: float,
    *,
    y1_0_wfn_deg: float = 0.0,
    dt_s: float = 0.001,
    rng: np.random.Generator | None = None,
    record_every: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> SimulationResult:
    """Run the model from rest at ``y1_0_wfn_deg`` toward a fixed set point for ``t_end_s`` seconds.

    Parameters
    ----------
    model : YawModel
        The model (see :mod:`mavsail.model` for the equations).
    setpoint_wfn_deg : float
        SP, degrees west of north; the raw error ``SP - y1`` drives the rudder as in the paper.
    t_end_s : float
        Duration, s (rounded to whole steps).
    y1_0_wfn_deg : float
        Initial heading HP; the history for t <= 0 is y1 = HP, rate = 0 (Eq. (18)).
    dt_s : float
        Fixed step. Pick one that divides the latency for fourth-order accuracy.
    rng : numpy.random.Generator, optional
        Noise source for Eq. (17); required for a reproducible run with noise.
    record_every : int
        Keep every n-th step.
    progress : callable, optional
        ``progress(done, total)`` about 200 times in a run, records done of ``total``; a long run shows
        its progress this way.

    Returns
    -------
    SimulationResult
    """
    if not (isinstance(t_end_s, (int, float)) and math.isfinite(t_end_s) and t_end_s > 0.0):
        raise ParameterError(f"t_end_s must be a finite number > 0, got {t_end_s!r}")
    if not (isinstance(record_every, int) and record_every >= 1):
        raise ParameterError(f"record_every must be an int >= 1, got {record_every!r}")
    if not math.isfinite(setpoint_wfn_deg):
        raise ParameterError(f"setpoint_wfn_deg must be finite, got {setpoint_wfn_deg!r}")
    stepper = YawStepper(model, dt_s, y1_wfn_deg=y1_0_wfn_deg, rng=rng)
    n_steps = round(t_end_s / dt_s)
    n_rec = n_steps // record_every + 1
    t = np.empty(n_rec)
    y = np.empty(n_rec)
    r = np.empty(n_rec)
    rud = np.empty(n_rec)
    t[0], y[0], r[0] = stepper.t_s, stepper.y1_wfn_deg, stepper.rate_wfn_deg_s
    step = stepper.step
    report_every = max(1, (n_rec - 1) // 200)
    for j in range(1, n_rec):
        if progress is not None and j % report_every == 0 and j < n_rec - 1:  # the caller says "done"
            progress(j, n_rec - 1)
        step(setpoint_wfn_deg)
        rud[j - 1] = stepper.rudder_left_deg
        for _ in range(record_every - 1):
            step(setpoint_wfn_deg)
        t[j], y[j], r[j] = stepper.t_s, stepper.y1_wfn_deg, stepper.rate_wfn_deg_s
    rud[n_rec - 1] = rud[n_rec - 2] if n_rec > 1 else 0.0
    j = n_rec
    return SimulationResult(t[:j], y[:j], r[:j], rud[:j], float(setpoint_wfn_deg), model)


@dataclass(frozen=True)
class StepMetrics:
    """How a step response behaved (angles in degrees, times in s).

    - ``overshoot_deg``: the largest excursion past the set point;
    - ``overshoot_count``: turning points after the first crossing of the set point outside the band;
    - ``settling_time_s``: the first time after which the heading stays within ``band_deg`` of the set
      point (``nan`` if it never does); ``settled``: within the band at the end;
    - ``rise_time_s``: first reaching 90% of the step.
    """

    overshoot_deg: float
    overshoot_count: int
    settling_time_s: float
    rise_time_s: float
    settled: bool
    band_deg: float
    final_error_deg: float
    max_abs_y1_deg: float


def step_metrics(result: SimulationResult, band_deg: float | None = None) -> StepMetrics:
    """Measure a step response: overshoot, settling time (band default 2% of the step, at least 0.5 deg).

    Parameters
    ----------
    result : SimulationResult
        A run from rest toward a fixed set point.
    band_deg : float, optional
        The settling band around the set point.
    """
    y = result.y1_wfn_deg
    t = result.t_s
    sp = result.setpoint_wfn_deg
    y0 = float(y[0])
    step = sp - y0
    if band_deg is None:
        band_deg = max(0.02 * abs(step), 0.5)
    direction = 1.0 if step >= 0.0 else -1.0
    past = (y - sp) * direction  # > 0: beyond the set point
    overshoot = float(max(past.max(), 0.0))
    # overshoots: the turning points after the first crossing of the set point that lie outside the band
    crossed = np.nonzero(past >= 0.0)[0]
    count = 0
    if crossed.size:
        tail = y[crossed[0]:]
        d = np.diff(tail)
        turning = np.nonzero(d[:-1] * d[1:] < 0.0)[0] + 1
        count = int(np.count_nonzero(np.abs(tail[turning] - sp) > band_deg))
    outside = np.nonzero(~(np.abs(y - sp) <= band_deg))[0]  # a diverged run (nan, inf) never settles
    if outside.size == 0:
        settling = float(t[0])
    elif outside[-1] == y.size - 1:
        settling = math.nan
    else:
        settling = float(t[outside[-1] + 1])
    reached = np.nonzero(direction * (y - y0) >= 0.9 * abs(step))[0]
    rise = float(t[reached[0]]) if reached.size and step != 0.0 else math.nan
    final_error = float(y[-1] - sp)
    return StepMetrics(
        overshoot_deg=overshoot,
        overshoot_count=count,
        settling_time_s=settling,
        rise_time_s=rise,
        settled=bool(abs(final_error) <= band_deg and not math.isnan(settling)),
        band_deg=float(band_deg),
        final_error_deg=final_error,
        max_abs_y1_deg=float(np.abs(y).max()),
    )
