"""Sailing presets: the hull numbers and the polar of a real boat, parsed from a TOML text.

A preset file (``mavsail/boats/NAME.toml``) holds ``name``, ``description``, a ``[polar]`` table (see
:class:`mavsail.model.polar.Polar`), a ``[hull]`` table whose keys are the fields of :class:`Hull` and an
optional ``[params]`` table: the boat's own defaults for the vehicle's parameters (``SAIL_XTRACK_MAX = 60``),
as ArduPilot's SITL gives each frame a default parameter file. Here they are only read as names and finite
numbers; the vehicle checks them against its parameter table. This module only parses text it is given;
reading the file is the caller's business.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType

from mavsail.model.params import Boat, ParameterError
from mavsail.model.polar import Polar, PolarError

__all__ = ["Hull", "BoatPreset", "YawHull", "load_boat_text", "BoatFileError"]

_DEG = math.pi / 180.0


class BoatFileError(ValueError):
    """A preset text is malformed; the message names the file and the field (and the line for syntax)."""


@dataclass(frozen=True)
class Hull:
    """A sailing hull's numbers (SI units, degrees), each documented with its source in the preset file."""

    mass_kg: float
    surge_added_mass_fraction: float
    length_overall_m: float
    length_waterline_m: float
    wetted_area_m2: float
    resistance_coeff: float
    sail_area_m2: float
    yaw_inertia_kg_m2: float
    rudder_arm_m: float
    rudder_area_m2: float
    rudder_force_k: float
    stern_arm_m: float
    yaw_drag_coeff: float
    rudder_limit_deg: float
    rudder_rate_deg_s: float
    rudder_drag_coeff: float
    metacentric_height_m: float
    heeling_arm_m: float
    heel_max_deg: float
    lateral_area_m2: float
    lateral_lift_slope: float
    lateral_drag_coeff: float
    windage_area_m2: float
    ideal_attack_deg: float
    sail_lift_max: float
    sail_drag_min: float
    sail_drag_max: float
    boom_max_deg: float
    astern_resistance_factor: float = 3.0
    water_density_kg_m3: float = 1025.0
    air_density_kg_m3: float = 1.225

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0.0
            if f.name == "surge_added_mass_fraction":
                ok = ok or v == 0.0
            if not ok:
                raise ParameterError(f"Hull.{f.name} must be a finite number > 0, got {v!r}")
        if not (0.0 < self.rudder_limit_deg <= 60.0 and self.heel_max_deg < 80.0
                and self.ideal_attack_deg < 90.0 and self.boom_max_deg <= 180.0):
            raise ParameterError("Hull angles out of range: rudder_limit_deg <= 60, heel_max_deg < 80, "
                                 "ideal_attack_deg < 90, boom_max_deg <= 180")

    def yaw(self) -> YawHull:
        """The yaw equation's numbers, read in SI (the moment over the inertia is rad/s^2)."""
        return YawHull(self.water_density_kg_m3, self.yaw_inertia_kg_m2, self.rudder_arm_m,
                       self.rudder_force_k, self.rudder_area_m2, self.stern_arm_m, self.yaw_drag_coeff,
                       1.0 / _DEG)

    def nomoto(self, speed_m_s: float) -> tuple[float, float]:
        """Nomoto (K in 1/s per radian of rudder, T in s) of the linearised yaw equation at a speed."""
        y = self.yaw()
        damp = y.damp_coeff * speed_m_s * y.drag_coeff
        return y.accel_coeff * _DEG * speed_m_s * speed_m_s / damp, 1.0 / damp


@dataclass(frozen=True)
class YawHull:
    """The coefficients of the paper's yaw equation (Eq. (2), (5), (10)) for one hull.

    ``drate/dt (deg/s^2) = accel_coeff * V|V| * sin(rudder) - damp_coeff * |V| * drag_coeff * rate``
    with ``accel_coeff = rho/I * r_cr * K * A_r * accel_scale`` and ``damp_coeff = rho/I * 0.5 * r_cs``.
    ``accel_scale`` is 1 for the paper's boat, whose code takes the moment over the inertia as deg/s^2,
    and 180/pi for a sailing hull, whose moment over inertia is rad/s^2.
    """

    water_density_kg_m3: float
    inertia_kg_m2: float
    rudder_arm_m: float
    rudder_force_k: float
    rudder_area_m2: float
    stern_arm_m: float
    drag_coeff: float
    accel_scale: float

    @classmethod
    def from_paper(cls, boat: Boat) -> YawHull:
        """The paper's boat as its appendix codes it (see ``YawModel.rudder_accel_deg_s2``)."""
        if not isinstance(boat, Boat):
            raise ParameterError(f"boat must be a Boat, got {type(boat).__name__}")
        return cls(boat.water_density_kg_m3, boat.inertia_kg_m2, boat.rudder_arm_m, boat.rudder_force_k,
                   boat.rudder_area_m2, boat.stern_arm_m, boat.water_drag_coeff, 1.0)

    @property
    def accel_coeff(self) -> float:
        # the same order of operations as YawModel.rudder_accel_deg_s2, so the paper's boat is bit-identical
        return (self.water_density_kg_m3 / self.inertia_kg_m2 * self.rudder_arm_m * self.rudder_force_k
                * self.rudder_area_m2 * self.accel_scale)

    @property
    def damp_coeff(self) -> float:
        return self.water_density_kg_m3 / self.inertia_kg_m2 * 0.5 * self.stern_arm_m


@dataclass(frozen=True)
class BoatPreset:
    """A named sailing boat: its hull, its polar and its own parameter defaults (name -> value)."""

    name: str
    description: str
    hull: Hull
    polar: Polar
    polar_source: str
    params: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))


def _param_defaults(data: object, where: str) -> Mapping[str, float]:
    """The ``[params]`` table: parameter names (1-16 characters, as MAVLink carries them) to numbers."""
    if data is None:
        return MappingProxyType({})
    if not isinstance(data, dict):
        raise BoatFileError(f"{where}: field 'params' must be a table of parameter = number")
    out = {}
    for name, value in data.items():
        if not (0 < len(name) <= 16 and name.isascii()):
            raise BoatFileError(f"{where}: [params] {name!r} is not a parameter name (1-16 ASCII characters)")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise BoatFileError(f"{where}: [params] {name} must be a finite number, got {value!r}")
        out[name] = float(value)
    return MappingProxyType(out)


def load_boat_text(text: str, where: str = "<boat>") -> BoatPreset:
    """Parse a preset's TOML text; ``where`` (e.g. the file name) prefixes every error message."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:  # its message carries the line and column
        raise BoatFileError(f"{where}: {exc}") from None
    for key, kind in (("name", str), ("polar", dict), ("hull", dict)):
        if not isinstance(data.get(key), kind):
            raise BoatFileError(f"{where}: field {key!r} is missing or not a {kind.__name__}")
    hull_data = data["hull"]
    names = {f.name for f in fields(Hull)}
    unknown = sorted(set(hull_data) - names)
    if unknown:
        raise BoatFileError(f"{where}: [hull] has unknown field(s) {unknown}")
    try:
        hull = Hull(**hull_data)
    except TypeError as exc:
        raise BoatFileError(f"{where}: [hull] {exc}") from None
    except ParameterError as exc:
        raise BoatFileError(f"{where}: [hull] {exc}") from None
    try:
        polar = Polar(data["polar"])
    except PolarError as exc:
        raise BoatFileError(f"{where}: [polar] {exc}") from None
    source = data["polar"].get("source")
    if not isinstance(source, str) or not source:
        raise BoatFileError(f"{where}: [polar] field 'source' (where the figures come from) is missing")
    params = _param_defaults(data.get("params"), where)
    return BoatPreset(data["name"], str(data.get("description", "")), hull, polar, source, params)
