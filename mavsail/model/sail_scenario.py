"""Sailing scenarios: a sailing preset, its wind and current, a route and parameters, parsed from TOML text.

A scenario whose ``scenario.boat`` names a sailing preset (``mavsail/boats/NAME.toml``) rather than one of the
paper's boats is a sailing scenario::

    [scenario]
    name = "upwind"                   # file stem of the outputs
    title = "600 m dead upwind in 12 kn"
    boat = "albin-vega"               # mavsail/boats/albin-vega.toml
    heading_cw_deg = 55               # start heading (the boat starts at rest at home)
    seed = 1
    t_end_s = 900                     # sail until the route is done or this time
    mission = "missions/upwind.waypoints"   # a QGC WPL 110 file, relative to the scenario's folder
    [wind]                            # where it comes from, knots; gusts and shifts (std, correlation time)
    direction_from_deg = 0
    speed_kn = 12
    gust_std_kn = 0.0                 # gust_tau_s = 10
    shift_std_deg = 0.0               # shift_tau_s = 120
    schedule = [[300, 20, 12]]        # [t_s, direction_from_deg, speed_kn] steps
    [current]                         # where it flows to, knots
    set_deg = 90
    drift_kn = 1.0
    [params]                          # vehicle parameters, e.g. SAIL_XTRACK_MAX = 60

This module parses text it is given (the caller reads the files); errors name the source and the field.
"""

from __future__ import annotations

import functools
import re
import tomllib
from dataclasses import dataclass, field
from typing import Any

from mavsail.model import scenario
from mavsail.model.params import ParameterError
from mavsail.model.wind import Current, Wind

__all__ = ["SailingScenario", "SailScenarioError", "parse_sailing_scenario"]

KN_M_S = 1852.0 / 3600.0
_HEAD = {"name": str, "title": str, "boat": str, "heading_cw_deg": float, "seed": int, "t_end_s": float,
         "mission": str, "figure": str}
_WIND = {"direction_from_deg", "speed_kn", "gust_std_kn", "gust_tau_s", "shift_std_deg", "shift_tau_s",
         "schedule"}
_CURRENT = {"set_deg", "drift_kn"}
_TOP = {"scenario", "wind", "current", "params"}
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,199}")


class SailScenarioError(scenario.ScenarioError):
    """A sailing scenario text is malformed; the message (and ``field``) names the source and the field."""


@dataclass(frozen=True)
class SailingScenario:
    """One sailing scenario (SI units inside: m/s, degrees, seconds)."""

    name: str
    title: str
    boat: str
    heading_cw_deg: float = 0.0
    seed: int = 0
    t_end_s: float = 600.0
    mission: str | None = None
    wind: Wind = field(default_factory=Wind)
    current: Current = field(default_factory=Current)
    params: dict[str, float] = field(default_factory=dict)

    def boot_params(self) -> dict[str, float]:
        """The vehicle parameters this scenario boots with: its wind and current, then its ``[params]``."""
        values = {"SIM_WIND_DIR": self.wind.direction_from_deg, "SIM_WIND_SPD": self.wind.speed_m_s,
                  "SIM_WIND_TURB": self.wind.gust_std_m_s, "SIM_WIND_TC": self.wind.gust_tau_s,
                  "SIM_CURRENT_DIR": self.current.set_deg, "SIM_CURRENT_SPD": self.current.drift_m_s}
        return {**values, **self.params}


# the paper's scenarios' checks and messages, raising this module's error
_err = functools.partial(scenario._err, error=SailScenarioError)
_number = functools.partial(scenario._number, kind=float, error=SailScenarioError)


def _table(data: dict[str, Any], source: str, name: str, keys: set[str] | None) -> dict[str, Any]:
    """The table ``name`` of ``data`` ({} when absent); with ``keys``, every key must be one of them."""
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise _err(source, name, "must be a table")
    for key in table if keys is not None else ():
        if key not in keys:
            raise _err(source, f"{name}.{key}", f"unknown field; expected one of {sorted(keys)}")
    return table


def _head(data: dict[str, Any], source: str) -> dict[str, Any]:
    head = _table(data, source, "scenario", set(_HEAD))
    values: dict[str, Any] = {}
    for key, value in head.items():
        kind = _HEAD[key]
        if kind is str:
            if not isinstance(value, str):
                raise _err(source, f"scenario.{key}", f"must be a string, got {value!r}")
            values[key] = value
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise _err(source, f"scenario.{key}", f"must be an integer >= 0, got {value!r}")
            values[key] = value
        else:
            values[key] = _number(source, f"scenario.{key}", value)
    if "boat" not in values:
        raise _err(source, "scenario.boat", "missing (required)")
    if not values.get("t_end_s", 600.0) > 0.0:
        raise _err(source, "scenario.t_end_s", f"must be > 0, got {values['t_end_s']!r}")
    values.pop("figure", None)
    return values


def _wind(data: dict[str, Any], source: str) -> Wind:
    table = _table(data, source, "wind", _WIND)
    kw: dict[str, Any] = {}
    for key, value in table.items():
        if key == "schedule":
            if not isinstance(value, list):
                raise _err(source, "wind.schedule", "must be a list of [t_s, direction_from_deg, speed_kn]")
            steps = []
            for i, step in enumerate(value):
                if not (isinstance(step, list) and len(step) == 3):
                    raise _err(source, f"wind.schedule[{i}]", f"must be [t_s, direction_from_deg, speed_kn], "
                               f"got {step!r}")
                t, d, s = (_number(source, f"wind.schedule[{i}]", x) for x in step)
                steps.append((t, d, s * KN_M_S))
            kw["schedule"] = tuple(steps)
        else:
            number = _number(source, f"wind.{key}", value)
            kw[key.replace("_kn", "_m_s")] = number * KN_M_S if key.endswith("_kn") else number
    try:
        return Wind(**kw)
    except ParameterError as exc:
        raise _err(source, "wind", str(exc)) from None


def _current(data: dict[str, Any], source: str) -> Current:
    table = _table(data, source, "current", _CURRENT)
    kw = {("drift_m_s" if key == "drift_kn" else key): _number(source, f"current.{key}", value)
          * (KN_M_S if key == "drift_kn" else 1.0) for key, value in table.items()}
    try:
        return Current(**kw)
    except ParameterError as exc:
        raise _err(source, "current", str(exc)) from None


def parse_sailing_scenario(text: str, source: str = "<scenario>", default_name: str = "scenario"
                           ) -> SailingScenario:
    """Parse a sailing scenario's TOML ``text`` (``source`` names it in errors)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SailScenarioError(f"{source}: {exc}") from None
    for key in data:
        if key not in _TOP:
            raise _err(source, key, f"unknown table; expected {sorted(_TOP)}")
    head = _head(data, source)
    name = head.pop("name", default_name)
    if not _NAME.fullmatch(name):
        raise _err(source, "scenario.name", f"must be a plain file stem, got {name!r}")
    params_table = _table(data, source, "params", None)  # any name: the vehicle checks it
    params = {key: _number(source, f"params.{key}", value) for key, value in params_table.items()}
    return SailingScenario(name=name, title=head.pop("title", name), wind=_wind(data, source),
                           current=_current(data, source), params=params, **head)
