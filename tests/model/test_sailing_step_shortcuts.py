"""The sailing step's shortcuts change no result: the chunked advance, the fixed-point step, the memos.

The live loop advances the boat in chunks (``advance_steps``), skips the arithmetic of a step that would
give back the state it starts from, and keeps the last polar and sail answers. Each run here is compared,
bit for bit, with the same run stepped the plain way (one ``advance`` per step, the shortcut's record
cleared before every step so every step is computed in full).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mavsail.model.boats import load_boat_text
from mavsail.model.params import ParameterError
from mavsail.model.sailing import SailingBoatModel
from mavsail.model.wind import Current, Wind, WindField

ROOT = Path(__file__).resolve().parents[2]
PRESET = load_boat_text((ROOT / "mavsail" / "boats" / "albin-vega.toml").read_text(encoding="utf-8"),
                        "albin-vega.toml")
DT_S = 0.005


def bits(boat: SailingBoatModel) -> list[str]:
    return [float(x).hex() for x in boat.state.__getstate__()]


def commands(i: int) -> tuple[float, float]:
    """Rudder and sheet: held long enough for the boat to settle bit for bit (5-8 minutes), then changed."""
    rudder = 5.0 if 120_000 <= i < 120_400 else 0.0
    return rudder, 30.0 if i < 125_000 else 20.0


def events(field: WindField, i: int) -> None:
    if i == 110_000:
        field.set_base(10.0, 6.2)
    if i == 115_000:
        field.set_current(Current(set_deg=90.0, drift_m_s=0.3))


@pytest.mark.parametrize("heading_cw_deg", [0.0, 90.0])  # in irons (drifting astern), on a beam reach
def test_settled_steps_are_bit_for_bit_the_full_steps(heading_cw_deg):
    fast = SailingBoatModel(PRESET, WindField(Wind(0.0, 6.2)), heading_cw_deg=heading_cw_deg)
    full = SailingBoatModel(PRESET, WindField(Wind(0.0, 6.2)), heading_cw_deg=heading_cw_deg)
    settled = 0
    for i in range(130_000):
        events(fast.wind, i)
        events(full.wind, i)
        rudder, sheet = commands(i)
        fast.advance(DT_S, rudder, sheet)
        settled += fast._still is not None
        full._still = None  # computed in full every step
        full.advance(DT_S, rudder, sheet)
        if i % 500 == 0:
            assert bits(fast) == bits(full), i
    assert bits(fast) == bits(full)
    assert settled > 10_000  # the shortcut did act


def test_a_chunk_is_its_steps_one_by_one():
    def field(seed):
        wind = Wind(0.0, 6.2, gust_std_m_s=0.8, gust_tau_s=8.0, shift_std_deg=6.0,
                    schedule=((20.0, 30.0, 7.0),))
        return WindField(wind, Current(90.0, 0.5), rng=np.random.default_rng(seed))

    chunked = SailingBoatModel(PRESET, field(4), heading_cw_deg=50.0, speed_m_s=2.0)
    single = SailingBoatModel(PRESET, field(4), heading_cw_deg=50.0, speed_m_s=2.0)
    for k in range(2_000):
        rudder = 10.0 * ((k // 50) % 3 - 1)
        chunked.advance_steps(4, DT_S, rudder, 25.0)
        for _ in range(4):
            single.advance(DT_S, rudder, 25.0)
    assert bits(chunked) == bits(single)


def test_a_chunk_checks_its_commands_once_and_refuses_bad_ones():
    boat = SailingBoatModel(PRESET, WindField(Wind(0.0, 6.2)), heading_cw_deg=50.0)
    before = bits(boat)
    for bad in ((4, 0.0, 1.0), (4, DT_S, float("nan")), (-1, DT_S, 1.0), (2.5, DT_S, 1.0)):
        with pytest.raises(ParameterError):
            boat.advance_steps(bad[0], bad[1], bad[2], 20.0)
    assert bits(boat) == before


def test_the_polar_answers_the_same_whatever_it_was_asked_before():
    fresh = load_boat_text((ROOT / "mavsail" / "boats" / "albin-vega.toml").read_text(encoding="utf-8"), "x")
    rng = np.random.default_rng(2)
    for twa, tws in zip(rng.uniform(-180, 180, 500), rng.choice([0.0, 3.0, 6.0, 11.9995, 12.0, 25.0], 500),
                        strict=True):
        asked = PRESET.polar.speed_kn(float(twa), float(tws))
        PRESET.polar.speed_kn(float(twa) + 7.0, float(tws) + 1.0)  # another TWS in between
        assert asked == PRESET.polar.speed_kn(float(twa), float(tws))
        text = (ROOT / "mavsail" / "boats" / "albin-vega.toml").read_text(encoding="utf-8")
        new = load_boat_text(text, "y")
        assert asked == new.polar.speed_kn(float(twa), float(tws))
        assert asked == fresh.polar.speed_kn(float(twa), float(tws))
