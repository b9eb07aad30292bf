"""Parameters of the paper's yaw model: the boat, the environment, the controller, and the presets.

Every quantity is a frozen dataclass validated in ``__post_init__``; ``dataclasses.replace`` builds
variants. The equations these parameters enter are listed, with every disagreement between the printed
equations and the appendix code, in the docstring of :mod:`mavsail.model`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

__all__ = [
    "ParameterError",
    "Boat",
    "Environment",
    "Controller",
    "YawModel",
    "LIMIT_MODES",
    "DELAY_MODES",
    "PRESETS",
    "table1_boat",
    "appendix52_boat",
    "final_model",
    "MAX_LATENCY_S",
]

LIMIT_MODES = ("none", "paper", "rudder")
DELAY_MODES = ("appendix", "sensor")
#: Longest latency accepted; the delay line holds latency / dt samples.
MAX_LATENCY_S = 60.0


class ParameterError(ValueError):
    """A model parameter is out of range; the message names the field."""


def _require(ok: bool, cls: type, name: str, what: str, value: object) -> None:
    if not ok:
        raise ParameterError(f"{cls.__name__}.{name} must be {what}, got {value!r}")


def _finite(value: object) -> bool:
    """A finite int or float, not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _finite_nonneg(obj: object, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(obj, name)
        _require(_finite(value) and value >= 0.0, type(obj), name, "a finite number >= 0", value)


def _finite_pos(obj: object, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(obj, name)
        _require(_finite(value) and value > 0.0, type(obj), name, "a finite number > 0", value)


@dataclass(frozen=True)
class Boat:
    """The hull and rudder of Eq. (10): what stays fixed for one boat.

    Parameters
    ----------
    speed_m_s : float
        Relative water speed V_rel (appendix ``v``), m/s, >= 0.
    rudder_arm_m : float
        Centre of mass to centre of rudder r_cr (appendix ``Lr``), m.
    stern_arm_m : float
        Centre of mass to stern r_cs, where the water drag of Eq. (5) acts (appendix ``Ls``), m.
    inertia_kg_m2 : float
        Yaw moment of inertia I (appendix ``I``), kg m^2, > 0.
    rudder_area_m2 : float
        Rudder area A_r (appendix ``RA``), m^2.
    rudder_force_k : float
        Proportionality constant K of Eq. (2) (appendix ``K``).
    water_drag_coeff : float
        Rotational drag coefficient C_D of Eq. (5) (appendix ``DC``).
    water_density_kg_m3 : float
        rho_w (appendix ``den``); as coded it also multiplies the sail drag of Eq. (16).
    sail_drag_coeff : float
        C_ds of Eq. (14)-(16) (appendix ``DCs``).
    air_density_kg_m3 : float
        rho_a (appendix ``DenA``).
    sail_area_m2 : float
        A_s (appendix ``SA``).
    """

    speed_m_s: float = 3.0
    rudder_arm_m: float = 4.6
    stern_arm_m: float = 4.5
    inertia_kg_m2: float = 100.0
    rudder_area_m2: float = 0.28
    rudder_force_k: float = 50.0
    water_drag_coeff: float = 0.04
    water_density_kg_m3: float = 1000.0
    sail_drag_coeff: float = 0.004
    air_density_kg_m3: float = 1.225
    sail_area_m2: float = 34.6

    def __post_init__(self) -> None:
        _finite_pos(self, ("inertia_kg_m2",))
        _finite_nonneg(self, tuple(f.name for f in fields(self) if f.name != "inertia_kg_m2"))


@dataclass(frozen=True)
class Environment:
    """Wind, and whether the sail drag of Eq. (16) acts.

    Parameters
    ----------
    wind_speed_m_s : float
        V_w of Eq. (14)-(16), m/s, >= 0 (appendix ``Vw`` = 4).
    sail_drag : bool
        Switch the sail drag term of Eq. (16) on (Figure 8, Eq. (19)) or off (the base model).
    """

    wind_speed_m_s: float = 4.0
    sail_drag: bool = False

    def __post_init__(self) -> None:
        _finite_nonneg(self, ("wind_speed_m_s",))
        _require(isinstance(self.sail_drag, bool), type(self), "sail_drag", "a bool", self.sail_drag)


@dataclass(frozen=True)
class Controller:
    """The heading controller: Eq. (1) P law, (12) D term, (13) limit, (17) noise, (18) latency.

    The commanded rudder angle (degrees, positive = left = boat turns counter-clockwise) is, with the
    error ``e = SP - y1_seen - gd * rate_seen + gi * integral`` as appendix 5.2 codes it (G_d *inside*
    the proportional gain):

    - ``limit_mode="none"``:   ``R_a = gp * (e + X)``                          (Eq. (10), (12), (17))
    - ``limit_mode="paper"``:  ``R_a = sign(e) * gp * min(|e + X|, limit_deg)`` (appendix 5.2; Eq. (13))
    - ``limit_mode="rudder"``: ``R_a = clip(gp * (e + X), -limit_deg, limit_deg)`` (a real rudder stop)

    Parameters
    ----------
    gp : float
        Proportional gain G_p (degrees of rudder per degree of error), >= 0.
    gd : float
        Derivative gain G_d, seconds, >= 0 (0 = P control).
    gi : float
        Integral gain, 1/s (the paper's future work, Section 4), >= 0; 0 (off) by default.
    integral_limit_deg_s : float
        Anti-windup: the integral of the error is clamped to +- this value (deg s), > 0.
    limit_mode : str
        One of ``"none"``, ``"paper"``, ``"rudder"`` (see above).
    limit_deg : float
        The limit of Eq. (13)/(19): 35 as coded (Eq. (19) prints 30). Also the rudder stop of ``step_rudder``.
    noise_std_deg : float
        Standard deviation Ac of the controller noise X of Eq. (17), degrees, >= 0.
    noise_hold_s : float
        X is held for this long (appendix ``Var(round(5*t)+1)``: 0.2 s); 0 = a fresh draw every step.
    latency_s : float
        tau of Eq. (18), s, in [0, 60].
    delay_mode : str
        ``"appendix"``: every quantity delayed as appendix 5.2 codes it (dy1/dt = rate(t - tau), drag on the
        lagged rate); ``"sensor"``: only the controller sees the delayed heading and rate, the plant is
        instantaneous.
    """

    gp: float = 0.1
    gd: float = 0.0
    gi: float = 0.0
    integral_limit_deg_s: float = 100.0
    limit_mode: str = "none"
    limit_deg: float = 35.0
    noise_std_deg: float = 0.0
    noise_hold_s: float = 0.2
    latency_s: float = 0.0
    delay_mode: str = "appendix"

    def __post_init__(self) -> None:
        _finite_nonneg(self, ("gp", "gd", "gi", "noise_std_deg", "noise_hold_s", "latency_s"))
        _finite_pos(self, ("integral_limit_deg_s", "limit_deg"))
        _require(self.limit_deg <= 90.0, type(self), "limit_deg", "<= 90", self.limit_deg)
        _require(self.latency_s <= MAX_LATENCY_S, type(self), "latency_s", f"<= {MAX_LATENCY_S}",
                 self.latency_s)
        _require(self.limit_mode in LIMIT_MODES, type(self), "limit_mode", f"one of {LIMIT_MODES}",
                 self.limit_mode)
        _require(self.delay_mode in DELAY_MODES, type(self), "delay_mode", f"one of {DELAY_MODES}",
                 self.delay_mode)


@dataclass(frozen=True)
class YawModel:
    """One yaw model, Eq. (19) with every feature a switch: a boat, its environment and its controller.

    The equation of motion (appendix 5.2, ``y`` = (y1 in degrees west of north, its rate in deg/s))::

        dy1/dt   = rate(t - tau)                                    ("sensor": rate(t))
        drate/dt = rudder_accel_deg_s2 * sind(R_a) - damping_per_s * rate(t - tau)   ("sensor": rate(t))

    with ``R_a`` the controller's rudder angle (see :class:`Controller`). The list of places where the
    printed equations and the appendix code disagree is in the docstring of :mod:`mavsail.model`.
    """

    boat: Boat = field(default_factory=Boat)
    env: Environment = field(default_factory=Environment)
    controller: Controller = field(default_factory=Controller)

    def __post_init__(self) -> None:
        for name, cls in (("boat", Boat), ("env", Environment), ("controller", Controller)):
            _require(isinstance(getattr(self, name), cls), type(self), name, f"a {cls.__name__}",
                     getattr(self, name))

    @property
    def rudder_accel_deg_s2(self) -> float:
        """Yaw acceleration per unit sin(R_a): ``den/I * Lr * K * RA * v^2`` (Eq. (10) as coded), deg/s^2."""
        b = self.boat
        return (b.water_density_kg_m3 / b.inertia_kg_m2 * b.rudder_arm_m * b.rudder_force_k
                * b.rudder_area_m2 * b.speed_m_s ** 2)

    @property
    def water_damping_per_s(self) -> float:
        """Damping of the rotational water drag, Eq. (5) as coded (no A_D): ``den/I * 0.5 * Ls * v * DC``."""
        b = self.boat
        return (b.water_density_kg_m3 / b.inertia_kg_m2 * 0.5 * b.stern_arm_m * b.speed_m_s
                * b.water_drag_coeff)

    @property
    def sail_damping_per_s(self) -> float:
        """Sail drag damping, Eq. (16) as coded: ``den/I * 0.5 * DCs * DenA * (v + Vw) * SA``; 0 if off."""
        if not self.env.sail_drag:
            return 0.0
        b = self.boat
        return (b.water_density_kg_m3 / b.inertia_kg_m2 * 0.5 * b.sail_drag_coeff * b.air_density_kg_m3
                * (b.speed_m_s + self.env.wind_speed_m_s) * b.sail_area_m2)

    @property
    def damping_per_s(self) -> float:
        """Total linear yaw damping (water + sail), 1/s."""
        return self.water_damping_per_s + self.sail_damping_per_s

    def with_controller(self, **changes: object) -> YawModel:
        """Return a copy with the controller's fields replaced (e.g. ``m.with_controller(gd=0.3)``)."""
        return replace(self, controller=replace(self.controller, **changes))

    def with_boat(self, **changes: object) -> YawModel:
        """Return a copy with the boat's fields replaced (e.g. ``m.with_boat(speed_m_s=4.0)``)."""
        return replace(self, boat=replace(self.boat, **changes))

    def with_env(self, **changes: object) -> YawModel:
        """Return a copy with the environment's fields replaced (e.g. ``m.with_env(sail_drag=True)``)."""
        return replace(self, env=replace(self.env, **changes))


def table1_boat() -> Boat:
    """The boat of Table 1 and appendix 5.1: v = 3 m/s, I = 100 kg m^2, sail area 34.6 m^2 (Table 1)."""
    return Boat(speed_m_s=3.0, inertia_kg_m2=100.0, sail_area_m2=34.6)


def appendix52_boat() -> Boat:
    """The boat appendix 5.2 codes (figures 5-11): v = 5 m/s, I = 180 kg m^2, sail area 35 m^2."""
    return Boat(speed_m_s=5.0, inertia_kg_m2=180.0, sail_area_m2=35.0)


#: Named boats with their source in the paper.
PRESETS: dict[str, Boat] = {
    "table1": table1_boat(),
    "appendix52": appendix52_boat(),
}


def final_model(limit_mode: str = "rudder") -> YawModel:
    """Eq. (19) as coded in appendix 5.2: tau 0.05 s, G_p 0.1, G_d 0.3, limit 35, wind 4 m/s, Ac 5.

    Parameters
    ----------
    limit_mode : str
        ``"paper"`` reproduces Figure 11 exactly as coded (error clamped at 35 before the gain, so the
        rudder never exceeds 3.5 degrees); ``"rudder"`` (default) clamps the rudder itself at 35 degrees.
    """
    return YawModel(
        boat=appendix52_boat(),
        env=Environment(wind_speed_m_s=4.0, sail_drag=True),
        controller=Controller(gp=0.1, gd=0.3, limit_mode=limit_mode, limit_deg=35.0, noise_std_deg=5.0,
                              noise_hold_s=0.2, latency_s=0.05, delay_mode="appendix"),
    )
