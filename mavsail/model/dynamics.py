"""The rudder law and the undelayed right-hand side of the yaw model, written plainly.

These are the reference forms of Eq. (10)-(17) (as appendix 5.2 codes them) that the fast stepper
inlines; they serve checks against ``scipy.integrate.solve_ivp`` and the linearisation.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from mavsail.model.params import Controller, YawModel

__all__ = ["rudder_left_deg", "ode_rhs", "linear_coefficients"]

_DEG = math.pi / 180.0


def rudder_left_deg(controller: Controller, error_deg: float, noise_deg: float = 0.0) -> float:
    """Rudder angle (degrees, positive = left) the controller commands for an error, Eq. (13)/(17)/(19).

    Parameters
    ----------
    controller : Controller
        Supplies ``gp``, ``limit_mode`` and ``limit_deg``.
    error_deg : float
        ``SP - y1_seen - gd * rate_seen (+ gi * integral)``: the error of appendix 5.2 with the
        derivative term inside the gain.
    noise_deg : float
        The controller noise X of Eq. (17); as coded it enters only inside ``abs()`` in paper mode.

    Returns
    -------
    float
        ``R_a`` in degrees.
    """
    gp = controller.gp
    mode = controller.limit_mode
    if mode == "none":
        return gp * (error_deg + noise_deg)
    if mode == "paper":
        mag = min(abs(error_deg + noise_deg), controller.limit_deg)
        sign = 1.0 if error_deg > 0.0 else (-1.0 if error_deg < 0.0 else 0.0)
        return sign * gp * mag
    lim = controller.limit_deg
    return min(max(gp * (error_deg + noise_deg), -lim), lim)


def ode_rhs(model: YawModel, setpoint_wfn_deg: float) -> Callable[[float, np.ndarray], np.ndarray]:
    """Right-hand side ``fun(t, y)`` of the undelayed, noise-free model for ``solve_ivp``, Eq. (10)-(16).

    ``y = [y1_wfn_deg, rate_wfn_deg_s]``. Only valid for ``latency_s == 0`` and ``gi == 0`` (the
    integral state is not part of ``y``); noise is ignored.
    """
    c = model.controller
    accel = model.rudder_accel_deg_s2
    damping = model.damping_per_s
    gd = c.gd

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        error = setpoint_wfn_deg - y[0] - gd * y[1]
        ra = rudder_left_deg(c, error)
        return np.array([y[1], accel * math.sin(ra * _DEG) - damping * y[1]])

    return fun


def linear_coefficients(model: YawModel) -> tuple[float, float, float]:
    """Coefficients of the loop linearised about the set point (unlimited law, no noise).

    With ``x = y1 - SP`` and ``sind(R_a) ~ R_a * pi/180``::

        drate/dt = -stiffness * x_seen - (stiffness * gd) * rate_seen - damping * rate_plant

    Returns
    -------
    (stiffness_per_s2, derivative_per_s, damping_per_s)
        ``stiffness = rudder_accel * gp * pi/180``, ``derivative = stiffness * gd``, ``damping`` of
        Eq. (5) (+ Eq. (16) if on).
    """
    stiffness = model.rudder_accel_deg_s2 * model.controller.gp * _DEG
    return stiffness, stiffness * model.controller.gd, model.damping_per_s
