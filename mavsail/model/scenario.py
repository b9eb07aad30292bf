"""Experiments as data: parse scenario TOML text (``sim/*.toml``) into a validated, frozen :class:`Scenario`.

The model parses text it is given; reading the file is the shell's (:mod:`mavsail.shell.scenario_file`).

A scenario is one figure: a boat preset with overrides, an initial heading and a set point, a duration
and step, a seed, and one or more curves (each the base model with its own overrides), or a sweep of one
parameter over many boats. Layout::

    [scenario]
    name = "fig6"                     # output file stem (letters, digits, _ - .); default: the file stem
    title = "Derivative control vs proportional control, G_d = 0.3"
    figure = "6"                      # the paper's figure, if any
    boat = "appendix52"               # a key of mavsail.model.PRESETS
    y1_0_wfn_deg = 0.0                # initial heading HP, degrees west of north
    setpoint_wfn_deg = 180.0          # SP
    t_end_s = 10.0
    dt_s = 0.0005                     # fixed step (divide the latencies for 4th order)
    record_dt_s = 0.01                # CSV/PNG sampling
    seed = 1                          # for the noise of Eq. (17)
    faults = ["command.failed:400"]   # protocol faults for the live boat (mavsail run --scenario)

    [boat]          # Boat field overrides          [env]  # Environment     [controller]  # Controller

    [[curve]]                         # one column of the CSV each (default: one curve "y1")
    label = "PD"                      # the CSV column
    legend = "PD control, G_d = 0.3"  # the plot's legend (default: the label)
    controller = { gd = 0.3 }         # overrides on top of the base, also boat = {...}, env = {...}

    [sweep]                           # instead of curves: one parameter over many boats (vectorised)
    field = "controller.gd"           # section.field of a sweepable parameter
    start = 0.0
    stop = 1.5
    num = 301                         # or: values = [..]

Every error names the file, the field and what is wrong (:class:`ScenarioError`, a ``ValueError``).
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass
from typing import Any

import numpy as np

from mavsail.model.batch import SWEEPABLE_FIELDS
from mavsail.model.params import PRESETS, Boat, Controller, Environment, ParameterError, YawModel

__all__ = [
    "Curve",
    "Scenario",
    "ScenarioError",
    "ScenarioRun",
    "Sweep",
    "SweepRun",
    "parse_scenario",
    "parse_scenario_text",
    "run_scenario",
]

_SCENARIO_KEYS = {
    "name": str, "title": str, "figure": str, "boat": str, "y1_0_wfn_deg": float, "setpoint_wfn_deg": float,
    "t_end_s": float, "dt_s": float, "record_dt_s": float, "seed": int, "claim": str, "faults": list,
}
_TOP_KEYS = {"scenario", "boat", "env", "controller", "curve", "sweep"}
_SECTIONS = {"boat": Boat, "env": Environment, "controller": Controller}
#: Longest scenario accepted, so a typo cannot start a day-long run.
MAX_STEPS = 50_000_000
#: Most boat-steps a sweep may take (steps x boats; about 100 ns each, so a few minutes at most).
MAX_BOAT_STEPS = 2_000_000_000
#: Most recorded values (samples x curves, or samples x boats): bounds the memory and the CSV (~100 MB).
MAX_RECORDED_VALUES = 10_000_000
#: A scenario's ``name`` is the output file stem: no separators, no leading dot, so it stays in ``--out``.
_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]{0,199}")


class ScenarioError(ValueError):
    """A scenario file is unreadable or invalid; the message names the file, the line and the field."""

    def __init__(self, message: str, field: str = "") -> None:
        super().__init__(message)
        #: the dotted field the error is about (``controller.latency_s``, ``curve[1].label``), or ""
        self.field = field


@dataclass(frozen=True)
class Curve:
    """One trajectory of a figure: a label (the CSV column), its model, and the legend text of its plot."""

    label: str
    model: YawModel
    legend: str = ""


@dataclass(frozen=True)
class Sweep:
    """One parameter (``section.field``) over many boats, run as a batch."""

    field: str
    values: tuple[float, ...]

    @property
    def param(self) -> str:
        """The bare field name (``gd`` for ``controller.gd``)."""
        return self.field.split(".", 1)[1]


@dataclass(frozen=True)
class Scenario:
    """A validated experiment; see the module docstring for the file layout."""

    name: str
    title: str
    figure: str
    boat_preset: str
    model: YawModel
    y1_0_wfn_deg: float
    setpoint_wfn_deg: float
    t_end_s: float
    dt_s: float
    record_dt_s: float
    seed: int
    curves: tuple[Curve, ...]
    sweep: Sweep | None = None
    claim: str = ""
    source: str = ""
    #: protocol faults the live boat acts out (``mavsail run --scenario``; names checked there, not here)
    faults: tuple[str, ...] = ()

    @property
    def record_every(self) -> int:
        """Steps between recorded samples."""
        return max(1, round(self.record_dt_s / self.dt_s))


def _err(source: str, field: str, problem: str, error: type[ScenarioError] = ScenarioError) -> ScenarioError:
    """``error`` naming the source and the field (the sailing scenarios raise their own kind)."""
    return error(f"{source}: {field}: {problem}", field)


_HEADER = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.-]+)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_-]+)\s*=")


def _field_line(text: str, field: str) -> int | None:
    """The 1-based line of ``field`` (``section.key``, ``curve[1].controller.gd``) in TOML ``text``.

    Falls back to the line of the field's table when the key itself is not written (a missing field).
    tomllib keeps no positions, so this re-reads the plain ``[table]`` / ``[[array]]`` / ``key =`` lines
    the scenario format uses.
    """
    parts = [p for p in re.split(r"\.|(?=\[)", field) if p]
    want = []
    for part in parts:
        m = re.fullmatch(r"\[(\d+)\]", part)
        if m and want:
            want[-1] = (want[-1][0], int(m.group(1)))
        else:
            want.append((part, None))
    counts: dict[str, int] = {}
    table: list[tuple[str, int | None]] = []
    table_line: dict[tuple, int] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        h = _HEADER.match(line)
        if h:
            names = h.group(2).split(".")
            if h.group(1) == "[[":
                key = h.group(2)
                index = counts.get(key, -1) + 1
                counts[key] = index
                table = [(n, None) for n in names[:-1]] + [(names[-1], index)]
            else:
                table = [(n, None) for n in names]
                # a [curve.controller] sub-table belongs to the latest [[curve]]
                if names[0] in counts:
                    table[0] = (names[0], counts[names[0]])
            table_line.setdefault(tuple(table), number)
            continue
        k = _KEY.match(line)
        if k:
            path = table + [(k.group(1), None)]
            if path == want:
                return number
            if path == want[: len(path)]:  # an inline table: controller = { gd = 0.3 }
                table_line.setdefault(tuple(path), number)
            elif len(path) <= len(want) and path == want[: len(path) - 1] + [(want[len(path) - 1][0], None)]:
                # an inline array of tables: curve = [{ label = "P" }, ...]
                table_line.setdefault(tuple(path), number)
    for cut in range(len(want), 0, -1):
        for prefix in (tuple(want[:cut]), (*want[: cut - 1], (want[cut - 1][0], None))):
            if prefix in table_line:
                return table_line[prefix]
    return None


def _number(source: str, field: str, value: Any, kind: type, error: type[ScenarioError] = ScenarioError
            ) -> float | int:
    """A TOML ``value`` as a ``kind`` (int, or a finite float), or ``error`` naming the field."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _err(source, field, f"must be a number, got {value!r}", error)
    if kind is int:
        if not isinstance(value, int):
            raise _err(source, field, f"must be an integer, got {value!r}", error)
        return value
    try:
        number = float(value)
    except OverflowError:  # TOML integers are unbounded in tomllib: 1e400 written out in digits
        digits = len(str(abs(value)))
        raise _err(source, field, f"must be finite, got an integer of {digits} digits", error) from None
    if not math.isfinite(number):
        raise _err(source, field, f"must be finite, got {value!r}", error)
    return number


def _overrides(source: str, prefix: str, table: Any, base: YawModel) -> YawModel:
    """Apply ``{boat: {...}, env: {...}, controller: {...}}`` overrides to ``base``, validated per field."""
    if not isinstance(table, dict):
        raise _err(source, prefix.rstrip("."), f"must be a table, got {table!r}")
    model = base
    for section, values in table.items():
        if section not in _SECTIONS:
            raise _err(source, f"{prefix}{section}", f"unknown section; expected one of {sorted(_SECTIONS)}")
        if not isinstance(values, dict):
            raise _err(source, f"{prefix}{section}", f"must be a table, got {values!r}")
        cls = _SECTIONS[section]
        known = {f.name: f for f in dataclasses.fields(cls)}
        current = getattr(model, section)
        changes: dict[str, Any] = {}
        for key, value in values.items():
            field = f"{prefix}{section}.{key}"
            if key not in known:
                raise _err(source, field, f"unknown field; {cls.__name__} has {', '.join(known)}")
            default = getattr(current, key)
            if isinstance(default, bool):
                if not isinstance(value, bool):
                    raise _err(source, field, f"must be true or false, got {value!r}")
            elif isinstance(default, str):
                if not isinstance(value, str):
                    raise _err(source, field, f"must be a string, got {value!r}")
            else:
                value = _number(source, field, value, float)
            changes[key] = value
        try:
            new_section = dataclasses.replace(current, **changes)
        except ParameterError as exc:
            # the message starts "Controller.latency_s must be ...": point at that key
            m = re.match(r"\w+\.(\w+) ", str(exc))
            where = f"{prefix}{section}.{m.group(1)}" if m and m.group(1) in changes else f"{prefix}{section}"
            raise _err(source, where, str(exc)) from None
        model = dataclasses.replace(model, **{section: new_section})
    return model


def _head_value(source: str, key: str, kind: type, value: Any) -> Any:
    """A ``[scenario]`` field's value checked against its kind (a number, a string, a list of strings)."""
    if kind is str:
        if not isinstance(value, str):
            raise _err(source, f"scenario.{key}", f"must be a string, got {value!r}")
        return value
    if kind is list:
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise _err(source, f"scenario.{key}", f"must be a list of strings, got {value!r}")
        return tuple(value)
    return _number(source, f"scenario.{key}", value, kind)


def parse_scenario(
    data: dict[str, Any], source: str = "<scenario>", default_name: str = "scenario"
) -> Scenario:
    """Validate a parsed TOML document into a :class:`Scenario`; ``source`` names it in errors."""
    values = _scenario_values(source, data)
    dt_s, t_end_s, record_dt_s, seed = _timing(source, values)
    base = YawModel(boat=PRESETS[values["boat"]])
    base = _overrides(source, "", {k: data[k] for k in ("boat", "env", "controller") if k in data}, base)
    curves = _parse_curves(source, data.get("curve", []), base)
    sweep = None
    if "sweep" in data:
        if curves:
            raise _err(source, "sweep", "a scenario has either [[curve]] tables or a [sweep], not both")
        sweep = _parse_sweep(source, data["sweep"], base)
    if not curves:
        curves.append(Curve("y1", base, "y_1 (Angle of boat WFN)"))
    if sweep is not None:
        _check_batchable(source, sweep, base, dt_s)
    _check_size(source, t_end_s, dt_s, record_dt_s, len(sweep.values) if sweep is not None else len(curves),
                sweep is not None)
    return Scenario(
        name=values.get("name", default_name),
        title=values.get("title", values.get("name", default_name)),
        figure=values.get("figure", ""),
        boat_preset=values["boat"],
        model=base,
        y1_0_wfn_deg=values.get("y1_0_wfn_deg", 0.0),
        setpoint_wfn_deg=values["setpoint_wfn_deg"],
        t_end_s=t_end_s,
        dt_s=dt_s,
        record_dt_s=record_dt_s,
        seed=seed,
        curves=tuple(curves),
        sweep=sweep,
        claim=values.get("claim", ""),
        source=source,
        faults=values.get("faults", ()),
    )


def _scenario_values(source: str, data: dict[str, Any]) -> dict[str, Any]:
    """The ``[scenario]`` table's fields, each of its type; the tables and fields all known ones."""
    for key in data:
        if key not in _TOP_KEYS:
            raise _err(source, key, f"unknown table; expected {sorted(_TOP_KEYS)}")
    head = data.get("scenario")
    if not isinstance(head, dict):
        raise _err(source, "scenario", "missing [scenario] table")
    for key in head:
        if key not in _SCENARIO_KEYS:
            raise _err(source, f"scenario.{key}", f"unknown field; expected one of {sorted(_SCENARIO_KEYS)}")
    values: dict[str, Any] = {}
    for key, kind in _SCENARIO_KEYS.items():
        if key not in head:
            continue
        values[key] = _head_value(source, key, kind, head[key])
    for required in ("boat", "setpoint_wfn_deg", "t_end_s"):
        if required not in values:
            raise _err(source, f"scenario.{required}", "missing (required)")
    preset = values["boat"]
    if preset not in PRESETS:
        raise _err(source, "scenario.boat", f"unknown preset {preset!r}; expected one of {sorted(PRESETS)}")
    if "name" in values and not _NAME.fullmatch(values["name"]):
        raise _err(source, "scenario.name", "must be a plain file stem (letters, digits, '_', '-', '.'; not "
                   f"starting with '.'; at most 200 characters), got {values['name']!r}")
    return values


def _timing(source: str, values: dict[str, Any]) -> tuple[float, float, float, int]:
    """``(dt_s, t_end_s, record_dt_s, seed)``, the defaults filled in and each within its bounds."""
    dt_s = values.get("dt_s", 0.001)
    t_end_s = values["t_end_s"]
    if not dt_s > 0.0:
        raise _err(source, "scenario.dt_s", f"must be > 0, got {dt_s!r}")
    if not t_end_s > 0.0:
        raise _err(source, "scenario.t_end_s", f"must be > 0, got {t_end_s!r}")
    # the run takes round(t_end_s / dt_s) fixed steps: at dt_s >= t_end_s that is one step or none
    if not dt_s < t_end_s:
        raise _err(source, "scenario.dt_s", f"must be < t_end_s = {t_end_s:g}, got {dt_s!r}")
    if t_end_s / dt_s > MAX_STEPS:
        raise _err(source, "scenario.t_end_s", f"t_end_s / dt_s exceeds {MAX_STEPS} steps")
    record_dt_s = values.get("record_dt_s", min(max(dt_s, 0.01), t_end_s))
    if not record_dt_s >= dt_s:
        raise _err(source, "scenario.record_dt_s", f"must be >= dt_s = {dt_s}, got {record_dt_s!r}")
    if not record_dt_s <= t_end_s:  # else the CSV holds the start alone
        raise _err(source, "scenario.record_dt_s", f"must be <= t_end_s = {t_end_s:g}, got {record_dt_s!r}")
    seed = values.get("seed", 0)
    if seed < 0:
        raise _err(source, "scenario.seed", f"must be >= 0, got {seed!r}")
    return dt_s, t_end_s, record_dt_s, seed


def _parse_curves(source: str, raw_curves: Any, base: YawModel) -> list[Curve]:
    if not isinstance(raw_curves, list):
        raise _err(source, "curve", "must be an array of tables ([[curve]])")
    curves: list[Curve] = []
    labels: set[str] = set()
    for i, raw in enumerate(raw_curves):
        where = f"curve[{i}]"
        if not isinstance(raw, dict):
            raise _err(source, where, "must be a table")
        label = raw.get("label")
        # the label is a CSV column name, written as is: no comma, quote or line break may split it
        if not (isinstance(label, str) and label and label.isprintable() and not set(label) & {",", '"'}):
            raise _err(source, f"{where}.label", "must be a non-empty string without commas, quotes or "
                       f"control characters, got {label!r}")
        if label in labels or label == "t":
            raise _err(source, f"{where}.label", f"duplicate or reserved label {label!r}")
        labels.add(label)
        legend = raw.get("legend", label)
        if not isinstance(legend, str):
            raise _err(source, f"{where}.legend", f"must be a string, got {legend!r}")
        extra = {k: v for k, v in raw.items() if k not in ("label", "legend")}
        curves.append(Curve(label, _overrides(source, f"{where}.", extra, base), legend))
    return curves


def _check_batchable(source: str, sweep: Sweep, base: YawModel, dt_s: float) -> None:
    """The batch needs every latency to be 0 (all of them) or at least one step, and no integral term."""
    swept = sweep.field == "controller.latency_s"
    latencies = list(sweep.values) if swept else [base.controller.latency_s]
    field = "sweep.values" if swept else "controller.latency_s"
    if any(0.0 < tau < dt_s for tau in latencies):
        raise _err(source, field, f"a batch needs latencies of 0 or >= dt_s = {dt_s}")
    if swept and 0.0 in latencies and any(tau > 0.0 for tau in latencies):
        raise _err(source, field, "a batch cannot mix latency 0 with nonzero latencies")
    if base.controller.gi != 0.0 or sweep.field == "controller.gi":
        field = "sweep.field" if sweep.field == "controller.gi" else "controller.gi"
        raise _err(source, field, "the integral term runs one boat at a time: a sweep needs gi = 0 "
                   "(compare gi values as [[curve]] tables instead)")


def _check_size(
    source: str, t_end_s: float, dt_s: float, record_dt_s: float, n_columns: int, is_sweep: bool
) -> None:
    """Refuse a run too long to step or too large to record (``n_columns`` curves, or boats of a sweep)."""
    n_steps = round(t_end_s / dt_s)
    n_samples = n_steps // max(1, round(record_dt_s / dt_s)) + 1
    if is_sweep and n_steps * n_columns > MAX_BOAT_STEPS:
        raise _err(source, "sweep", f"{n_columns} boats x {n_steps} steps exceeds {MAX_BOAT_STEPS:,} "
                   "boat-steps; sweep fewer values, or shorten t_end_s or lengthen dt_s")
    if n_samples * n_columns > MAX_RECORDED_VALUES:
        raise _err(source, "scenario.record_dt_s",
                   f"{n_samples} samples x {n_columns} {'boats' if is_sweep else 'curves'} exceeds "
                   f"{MAX_RECORDED_VALUES:,} recorded values; raise record_dt_s")


def _parse_sweep(source: str, raw: Any, base: YawModel) -> Sweep:
    if not isinstance(raw, dict):
        raise _err(source, "sweep", "must be a table")
    for key in raw:
        if key not in ("field", "values", "start", "stop", "num"):
            raise _err(source, f"sweep.{key}", "unknown field; expected field, values or start/stop/num")
    field = raw.get("field")
    if not isinstance(field, str) or "." not in field:
        raise _err(source, "sweep.field", f"must be 'section.field', got {field!r}")
    section, name = field.split(".", 1)
    if section not in _SECTIONS or name not in SWEEPABLE_FIELDS or name not in {
            f.name for f in dataclasses.fields(_SECTIONS[section])}:
        sweepable = ", ".join(SWEEPABLE_FIELDS)
        raise _err(source, "sweep.field", f"{field!r} cannot be swept; sweepable: {sweepable}")
    if "values" in raw:
        if any(k in raw for k in ("start", "stop", "num")):
            raise _err(source, "sweep", "give either values or start/stop/num")
        vals = raw["values"]
        if not isinstance(vals, list) or not vals:
            raise _err(source, "sweep.values", "must be a non-empty array of numbers")
        values = tuple(_number(source, f"sweep.values[{i}]", v, float) for i, v in enumerate(vals))
    else:
        for key in ("start", "stop", "num"):
            if key not in raw:
                raise _err(source, f"sweep.{key}", "missing (give values or start/stop/num)")
        start = _number(source, "sweep.start", raw["start"], float)
        stop = _number(source, "sweep.stop", raw["stop"], float)
        num = _number(source, "sweep.num", raw["num"], int)
        if not 1 <= num <= 1_000_000:
            raise _err(source, "sweep.num", f"must be within [1, 1000000], got {num}")
        with np.errstate(over="ignore", invalid="ignore"):
            values = tuple(float(v) for v in np.linspace(start, stop, num))
        if not all(math.isfinite(v) for v in values):
            raise _err(source, "sweep.stop", f"stop - start overflows: start = {start!r}, stop = {stop!r}")
    cls_section = getattr(base, section)
    for i, value in enumerate(values):
        try:
            dataclasses.replace(cls_section, **{name: value})
        except ParameterError as exc:
            raise _err(source, f"sweep.values[{i}]", str(exc)) from None
    return Sweep(field, values)


def parse_scenario_text(text: str, source: str = "<scenario>", default_name: str = "scenario") -> Scenario:
    """Parse and validate a scenario's TOML ``text``; ``source`` names it in errors, with the line.

    The shell reads the file (:func:`mavsail.shell.scenario_file.load_scenario`); the model only parses.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    try:
        return parse_scenario(data, source=source, default_name=default_name)
    except ScenarioError as exc:
        line = _field_line(text, exc.field) if exc.field else None
        if line is None:
            raise
        message = str(exc).replace(f"{source}: ", f"{source}:{line}: ", 1)
        raise ScenarioError(message, exc.field) from None


@dataclass(frozen=True)
class ScenarioRun:
    """The outcome of a curves scenario: the sample times and one heading array per curve label."""

    scenario: Scenario
    t_s: np.ndarray
    curves: dict[str, np.ndarray]


@dataclass(frozen=True)
class SweepRun:
    """The outcome of a sweep: the swept values, the per-boat measures, and the recorded headings."""

    scenario: Scenario
    values: np.ndarray
    metrics: Any  # mavsail.model.batch_run.BatchMetrics
    t_s: np.ndarray
    y1_wfn_deg: np.ndarray  # (n_samples, n_boats)


def run_scenario(scenario: Scenario, progress: Any = None) -> ScenarioRun | SweepRun:
    """Run a scenario offline: each curve with ``simulate`` (its own generator seeded with ``seed``), or
    the sweep as one vectorised batch. ``progress(done, total)`` is called now and then if given."""
    from mavsail.model.batch_run import batch_step_metrics, simulate_batch
    from mavsail.model.simulate import simulate

    if scenario.sweep is not None:
        values = np.asarray(scenario.sweep.values)
        result = simulate_batch(
            scenario.model, scenario.setpoint_wfn_deg, scenario.t_end_s, values.size,
            y1_0_wfn_deg=scenario.y1_0_wfn_deg, dt_s=scenario.dt_s, overrides={scenario.sweep.param: values},
            rng=np.random.default_rng(scenario.seed), record_every=scenario.record_every, progress=progress,
        )
        metrics = batch_step_metrics(result, scenario.setpoint_wfn_deg, scenario.y1_0_wfn_deg)
        return SweepRun(scenario, values, metrics, result.t_s, result.y1_wfn_deg)
    curves: dict[str, np.ndarray] = {}
    t_s = np.empty(0)
    n_curves = len(scenario.curves)
    for i, curve in enumerate(scenario.curves):
        within = None
        if progress is not None:  # the bar moves within each curve too: one long curve is a long run

            def within(done: int, total: int, i: int = i) -> None:
                progress(i * total + done, n_curves * total)

        res = simulate(
            curve.model, scenario.setpoint_wfn_deg, scenario.t_end_s, y1_0_wfn_deg=scenario.y1_0_wfn_deg,
            dt_s=scenario.dt_s, rng=np.random.default_rng(scenario.seed), record_every=scenario.record_every,
            progress=within,
        )
        t_s = res.t_s
        curves[curve.label] = res.y1_wfn_deg
        if progress is not None:
            progress(i + 1, n_curves)
    return ScenarioRun(scenario, t_s, curves)
