"""A sailing preset's own parameter defaults: the ``[params]`` table of its file, parsed and checked."""

from __future__ import annotations

from pathlib import Path

import pytest

from mavsail.model.boats import BoatFileError, load_boat_text

ROOT = Path(__file__).resolve().parents[2]
TEXT = (ROOT / "mavsail" / "boats" / "albin-vega.toml").read_text(encoding="utf-8")


def with_params(lines: str) -> str:
    """The Albin Vega's text with its [params] table replaced by ``lines``."""
    head, rest = TEXT.split("[params]\n", 1)
    return head + "[params]\n" + lines + "\n" + rest[rest.index("[polar]"):]


def test_the_albin_vega_carries_its_lane():
    assert dict(load_boat_text(TEXT, "albin-vega.toml").params) == {"SAIL_XTRACK_MAX": 60.0}


def test_a_preset_without_params_has_none():
    head, rest = TEXT.split("[params]\n", 1)
    preset = load_boat_text(head + rest[rest.index("[polar]"):], "bare.toml")
    assert dict(preset.params) == {}


@pytest.mark.parametrize("lines, match", [
    ("SAIL_XTRACK_MAX = 'wide'", r"vega\.toml: \[params\] SAIL_XTRACK_MAX must be a finite number"),
    ("SAIL_XTRACK_MAX = nan", r"SAIL_XTRACK_MAX must be a finite number"),
    ("SAIL_XTRACK_MAX = true", r"SAIL_XTRACK_MAX must be a finite number"),
    ("A_NAME_FAR_TOO_LONG_FOR_MAVLINK = 1", r"not a parameter name"),
])
def test_a_bad_entry_names_the_file_and_the_field(lines, match):
    with pytest.raises(BoatFileError, match=match):
        load_boat_text(with_params(lines), "vega.toml")


def test_params_must_be_a_table():
    text = TEXT.replace("[params]\n", "[hull_notes]\n").replace('name = "albin-vega"',
                                                               'name = "albin-vega"\nparams = 3')
    with pytest.raises(BoatFileError, match=r"vega\.toml: field 'params' must be a table"):
        load_boat_text(text, "vega.toml")
