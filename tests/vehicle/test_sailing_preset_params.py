"""A sailing preset's [params] at boot: over the table's defaults, under a scenario's, a saved file's and
PARAM_SET; a value the table refuses is an error naming the preset; the paper's boat has none of it."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import MappingProxyType

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from mavsail.model.boats import load_boat_text
from mavsail.vehicle import VehicleConfig
from mavsail.vehicle.config import SailConfig
from mavsail.vehicle.harness import lockstep

ROOT = Path(__file__).resolve().parents[2]
PRESET = load_boat_text((ROOT / "mavsail" / "boats" / "albin-vega.toml").read_text(encoding="utf-8"),
                        "albin-vega.toml")


def xtrack(config: VehicleConfig) -> float:
    vehicle, _ = lockstep(config)
    return vehicle.param_values()["SAIL_XTRACK_MAX"]


def test_the_preset_default_applies_and_each_later_source_wins():
    assert xtrack(VehicleConfig(seed=1, sail=SailConfig(PRESET))) == 60.0
    scenario = SailConfig(PRESET, boot_params={"SAIL_XTRACK_MAX": 30.0})
    assert xtrack(VehicleConfig(seed=1, sail=scenario)) == 30.0
    saved = VehicleConfig(seed=1, sail=scenario, initial_params={"SAIL_XTRACK_MAX": 20.0})
    assert xtrack(saved) == 20.0
    vehicle, gcs = lockstep(VehicleConfig(seed=1, sail=SailConfig(PRESET)))
    out = gcs.send(M.MAVLink_param_set_message(1, 1, b"SAIL_XTRACK_MAX", 10.0, M.MAV_PARAM_TYPE_REAL32))
    assert [m.param_value for m in out if m.get_type() == "PARAM_VALUE"] == [10.0]
    assert vehicle.sailor.helm.params.xtrack_max_m == 10.0


@pytest.mark.parametrize("params, match", [
    ({"SAIL_XTRACK_MAX": 500.0}, r"preset 'albin-vega' \[params\] SAIL_XTRACK_MAX = 500.0"),
    ({"NO_SUCH_PARAM": 1.0}, r"preset 'albin-vega' \[params\] NO_SUCH_PARAM = 1.0: unknown parameter"),
])
def test_a_preset_value_the_table_refuses_is_an_error(params, match):
    bad = dataclasses.replace(PRESET, params=MappingProxyType(params))
    with pytest.raises(ValueError, match=match):
        SailConfig(bad)


def test_the_paper_boat_has_no_sailing_parameters():
    vehicle, _ = lockstep(VehicleConfig(seed=1))
    assert "SAIL_XTRACK_MAX" not in vehicle.param_values()
