"""The sailing step's shortcuts give the bits of the long way: wrap_360 on an angle already in range, the
polar's fold of a wind angle under 360, the model's ground velocity worked out in one method."""

import math
import struct
from math import fmod
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from mavsail import angles
from mavsail.model.boats import load_boat_text
from mavsail.model.sailing import SailingBoatModel
from mavsail.model.wind import Current, Wind, WindField

ROOT = Path(__file__).resolve().parents[2]
PRESET = load_boat_text((ROOT / "mavsail" / "boats" / "albin-vega.toml").read_text(encoding="utf-8"))
EDGES = [0.0, -0.0, 1e-300, -1e-300, 1e-18, -1e-18, 180.0, -180.0, 359.99999999999994, 360.0, -360.0,
         540.0, -540.0, 1e16, -1e16, math.inf, -math.inf, math.nan]
ANGLES = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(EDGES)


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def _answer(f, x: float) -> object:
    """The result's bits (NaN and -0.0 told apart), or the error it raises (an infinity: a domain error)."""
    try:
        return _bits(f(x))
    except ValueError as exc:
        return type(exc)


def _wrap_360_by_fmod(deg: float) -> float:
    out = fmod(deg, 360.0)
    if out < 0.0:
        out += 360.0
        if out >= 360.0:
            return 0.0
    return out


@given(ANGLES)
def test_wrap_360_in_range_is_the_fmod_answer(deg: float) -> None:
    assert _answer(angles.wrap_360, deg) == _answer(_wrap_360_by_fmod, deg)


@given(ANGLES.filter(lambda a: not math.isinf(a)), st.sampled_from([0.0, 3.0, 7.5, 12.0, 40.0]))
def test_polar_folds_an_angle_as_its_remainder_does(twa_deg: float, tws_kn: float) -> None:
    a = abs(twa_deg) % 360.0
    folded = 360.0 - a if a > 180.0 else a
    polar = PRESET.polar
    assert _bits(polar.speed_kn(twa_deg, tws_kn)) == _bits(polar.speed_kn(folded, tws_kn))


def _assert_speed_along_course(boat: SailingBoatModel) -> None:
    h = math.radians(boat.cog_cw_deg)
    sog = boat.sog_m_s
    expected = (sog * math.cos(h), sog * math.sin(h))
    assert [_bits(v) for v in boat.ground_velocity_ne_m_s()] == [_bits(v) for v in expected]


def test_ground_velocity_is_the_speed_along_the_course() -> None:
    wind = WindField(Wind(direction_from_deg=30.0, speed_m_s=6.0), Current(set_deg=100.0, drift_m_s=0.4))
    boat = SailingBoatModel(PRESET, wind, heading_cw_deg=80.0)
    for k in range(3000):
        boat.advance(0.02, 10.0 if (k // 500) % 2 else -10.0, 25.0)
        if k % 97 == 0:
            _assert_speed_along_course(boat)


def test_ground_velocity_at_rest_is_along_the_heading() -> None:
    # no velocity: the course is the heading, and the zeros keep the signs its sine and cosine give them
    _assert_speed_along_course(SailingBoatModel(PRESET, None, heading_cw_deg=200.0))
