"""The parameter file behind ``--params FILE``: ArduPilot/MAVProxy ``NAME VALUE`` lines, saved atomically.

The format is the one MAVProxy's ``param save`` writes and ``param load`` reads: one parameter a line,
name and value separated by spaces or a comma, ``#`` starting a comment. Loading is forgiving about
content and strict about access: a line that is not ``NAME VALUE`` with a finite number is reported
(file, line number, why) and skipped, so one typo does not cost a user the rest of the file; a file
that exists but cannot be read as text raises :class:`ParamsFileError`.

Saving writes a temporary file in the same directory, fsyncs it and renames it over the old one
(``os.replace``): a crash leaves either the old file or the new one, never half of one.

The mission store for ``--params`` (issue 4) lives next to it as ``FILE.mission.json``, written the same way.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mavsail.atomicfile import atomic_write_text

MAX_PARAM_NAME_CHARS = 16


class ParamsFileError(ValueError):
    """A parameter or state file that exists but cannot be read or written."""


@dataclass(frozen=True)
class LoadedParams:
    """What :func:`load_params_file` found: the values, and one message per line it skipped."""

    values: dict[str, float] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    existed: bool = True


def _parse_value(text: str) -> float:
    if text.lower().startswith("0x"):
        return float(int(text[2:], 16))
    return float(text)


def load_params_file(path: str | os.PathLike[str]) -> LoadedParams:
    """Read a ``NAME VALUE`` parameter file.

    Returns
    -------
    LoadedParams
        ``existed`` is False (and ``values`` empty) when the file does not exist yet.

    Raises
    ------
    ParamsFileError
        If the path exists but is a directory, unreadable, or not text.
    """
    p = Path(path)
    if not p.exists():
        return LoadedParams(existed=False)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParamsFileError(f"cannot read parameter file {str(p)!r}: {exc}") from None
    values: dict[str, float] = {}
    problems: list[str] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#")[0].replace(",", " ").strip()
        if not line:
            continue
        fields = line.split()
        where = f"{p.name} line {number}"
        if len(fields) != 2:
            problems.append(f"{where}: expected 'NAME VALUE', got {raw.strip()!r}; skipped")
            continue
        name, value_text = fields
        if len(name) > MAX_PARAM_NAME_CHARS:
            problems.append(f"{where}: name {name!r} is longer than {MAX_PARAM_NAME_CHARS} characters;"
                            " skipped")
            continue
        try:
            value = _parse_value(value_text)
        except ValueError:
            problems.append(f"{where}: value {value_text!r} of {name} is not a number; skipped")
            continue
        if not math.isfinite(value):
            problems.append(f"{where}: value of {name} is not finite; skipped")
            continue
        values[name.upper()] = value
    return LoadedParams(values=values, problems=problems)


def format_params(values: Mapping[str, float]) -> str:
    """Return the text of a parameter file: sorted ``NAME VALUE`` lines, integers without a decimal point.

    Values that are exactly single precision (what MAVLink carries) are written in their shortest
    float32 spelling, which reads back to the same float32; others in full double precision.
    """
    lines = []
    for name in sorted(values):
        value = float(values[name])
        if value.is_integer() and abs(value) < 2**53:
            text = str(int(value))
        elif float(np.float32(value)) == value:
            # a single-precision parameter: its shortest float32 spelling ("0.1", not 0.100000001)
            text = repr(float(str(np.float32(value))))
        else:
            text = repr(value)
        lines.append(f"{name:<16} {text}\n")
    return "".join(lines)



def _atomic_write_text(path: Path, text: str) -> None:
    # mavsail.atomicfile: fsync + os.replace, and the file keeps the mode of the one it replaces (a new
    # one gets 0666 minus the umask, as an editor gives it; tempfile.mkstemp alone made it 0600)
    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise ParamsFileError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None


def save_params_file(path: str | os.PathLike[str], values: Mapping[str, float]) -> None:
    """Write ``values`` to ``path`` atomically (temporary file, fsync, ``os.replace``).

    The file keeps the permissions of the one it replaces; a new file gets 0666 minus the umask (0644 with
    the usual umask 022), as an editor would create it.
    """
    _atomic_write_text(Path(path), format_params(values))


def mission_state_path(params_path: str | os.PathLike[str]) -> Path:
    """Where the mission store of a ``--params`` file lives: ``FILE.mission.json``."""
    p = Path(params_path)
    return p.with_name(p.name + ".mission.json")


def load_state_file(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """Read a JSON state file; None if it does not exist. Raises :class:`ParamsFileError` if unreadable."""
    p = Path(path)
    if not p.exists():
        return None
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ParamsFileError(f"cannot read state file {str(p)!r}: {exc}") from None
    if not isinstance(data, dict):
        raise ParamsFileError(f"state file {str(p)!r} does not hold a JSON object")
    return data


def save_state_file(path: str | os.PathLike[str], state: Mapping[str, Any]) -> None:
    """Write a JSON-able ``state`` to ``path`` atomically (permissions as :func:`save_params_file`)."""
    _atomic_write_text(Path(path), json.dumps(state, indent=1, sort_keys=True) + "\n")
