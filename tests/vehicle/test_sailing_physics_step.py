"""The sailing boat steps its physics at 20 ms (``SailConfig.physics_dt_s``), the paper's boat at 5 ms.

A 27-ft hull's yaw time constant is over a second under way, so the coarser step is accurate; the checks:
the step is the one configured (the physics' clock lands on its grid), a bad step is refused, and a heading
change sailed in GUIDED at 20 ms follows the same track as at 5 ms.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from mavsail.angles import wrap_180
from mavsail.model.boats import load_boat_text
from mavsail.model.sailing import KN_M_S
from mavsail.vehicle import Vehicle, VehicleConfig
from mavsail.vehicle.config import SAILING_PHYSICS_DT_S, SailConfig
from mavsail.vehicle.harness import lockstep

ROOT = Path(__file__).resolve().parents[2]
PRESET = load_boat_text((ROOT / "mavsail" / "boats" / "albin-vega.toml").read_text(encoding="utf-8"),
                        "albin-vega.toml")
GUIDED = 15


def _sailing(dt_s: float = SAILING_PHYSICS_DT_S) -> VehicleConfig:
    sail = SailConfig(PRESET, boot_params={"SIM_WIND_SPD": 12.0 * KN_M_S}, physics_dt_s=dt_s)
    return VehicleConfig(seed=3, sail=sail, home_heading_cw_deg=60.0)


def test_the_sailing_boat_steps_at_20_ms_and_the_papers_at_5_ms():
    assert SAILING_PHYSICS_DT_S == 0.02
    sailing, paper = Vehicle(_sailing(), 0.0), Vehicle(VehicleConfig(seed=3), 0.0)
    for vehicle, dt_s in ((sailing, 0.02), (paper, 0.005)):
        vehicle.poll(0.013)
        assert vehicle.time_s == pytest.approx(0.013 // dt_s * dt_s, abs=1e-12)


@pytest.mark.parametrize("dt_s", [0.0, -0.02, 0.06, math.nan, math.inf])
def test_a_bad_sailing_step_is_refused(dt_s):
    with pytest.raises(ValueError, match="physics_dt_s"):
        SailConfig(PRESET, physics_dt_s=dt_s)


def _guided_turn(dt_s: float) -> list[tuple[float, float, float]]:
    """Heading, north and east every second: 60 s on a close reach in MANUAL, then GUIDED to 100 degrees."""
    vehicle, gcs = lockstep(_sailing(dt_s))
    gcs.run_for(60.0)
    gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, GUIDED)
    gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    gcs.command_long(M.MAV_CMD_CONDITION_YAW, 100.0, 0, 0, 0)
    out = []
    for _ in range(60):
        gcs.run_for(1.0)
        n, e = vehicle.position_ne_m
        out.append((vehicle.heading_cw_deg, n, e))
    return out


def test_a_guided_turn_at_20_ms_follows_the_5_ms_track():
    coarse, fine = _guided_turn(0.02), _guided_turn(0.005)
    assert abs(wrap_180(fine[-1][0] - 100.0)) < 2.0  # the turn was made and held
    for (h20, n20, e20), (h5, n5, e5) in zip(coarse, fine, strict=True):
        assert abs(wrap_180(h20 - h5)) < 0.5  # measured: 0.1 degrees at most
        assert math.hypot(n20 - n5, e20 - e5) < 0.25  # measured: 2 cm
