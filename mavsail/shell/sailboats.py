"""Sailing presets and sailing scenarios from files: ``--boat NAME`` and a scenario whose boat sails.

The presets are ``mavsail/boats/NAME.toml`` (the model parses the text, :func:`mavsail.model.boats.
load_boat_text`); a sailing scenario (:mod:`mavsail.model.sail_scenario`) names one in ``scenario.boat``.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from mavsail.model.boats import BoatFileError, BoatPreset, load_boat_text
from mavsail.model.sail_scenario import SailingScenario, SailScenarioError, parse_sailing_scenario

#: the folder of the sailing presets
BOATS_DIR = Path(__file__).resolve().parents[1] / "boats"


class SailboatFileError(ValueError):
    """A preset or sailing scenario cannot be used; the message is one line for the user."""


def preset_names(folder: Path = BOATS_DIR) -> list[str]:
    """The names of the sailing presets (file stems in ``folder``), sorted."""
    return sorted(p.stem for p in folder.glob("*.toml")) if folder.is_dir() else []


def load_preset(name: str, folder: Path = BOATS_DIR) -> BoatPreset:
    """The sailing preset ``name`` (``folder/NAME.toml``); an unknown name lists the presets there."""
    path = folder / f"{name}.toml"
    if not name or "/" in name or "\\" in name or not path.is_file():
        known = ", ".join(preset_names(folder)) or "none"
        raise SailboatFileError(f"--boat {name!r}: no such sailing preset (presets in {folder}: {known})")
    try:
        return load_boat_text(path.read_text(encoding="utf-8"), str(path))
    except (OSError, UnicodeDecodeError, BoatFileError) as exc:
        raise SailboatFileError(f"--boat {name!r}: {exc}") from None


def is_sailing_scenario(path: Path, paper_presets: object) -> bool:
    """True when ``path`` is a TOML scenario whose ``scenario.boat`` is not one of ``paper_presets``."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False  # the paper's loader says what is wrong
    head = data.get("scenario")
    boat = head.get("boat") if isinstance(head, dict) else None
    return isinstance(boat, str) and boat not in paper_presets  # type: ignore[operator]


def load_sailing_scenario(path: Path) -> tuple[SailingScenario, BoatPreset]:
    """The sailing scenario in ``path`` and its preset."""
    try:
        scenario = parse_sailing_scenario(path.read_text(encoding="utf-8"), str(path), path.stem)
    except (OSError, UnicodeDecodeError, SailScenarioError) as exc:
        raise SailboatFileError(f"--scenario: {exc}") from None
    return scenario, load_preset(scenario.boat)
