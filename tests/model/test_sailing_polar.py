"""The Albin Vega's polar: its file, the smooth interpolation, beat and run angles and the best VMGs."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from mavsail.model.boats import BoatFileError, load_boat_text
from mavsail.model.polar import IRONS_SPAN_DEG, Polar, PolarError

VEGA_TEXT = (Path(__file__).resolve().parents[2] / "mavsail" / "boats" / "albin-vega.toml").read_text()
VEGA = load_boat_text(VEGA_TEXT, "albin-vega.toml")
POLAR = VEGA.polar


def test_file_names_its_source_and_the_certificate() -> None:
    assert "jieter/orc-data" in VEGA.polar_source and "NOR16170" in VEGA.polar_source
    assert POLAR.twa_deg == (52, 60, 75, 90, 110, 120, 135, 150)
    assert POLAR.tws_kn == (6, 8, 10, 12, 14, 16, 20)
    assert VEGA.hull.mass_kg == 2700.0 and VEGA.hull.sail_area_m2 == pytest.approx(15.79 + 19.39)


@pytest.mark.parametrize(
    ("twa", "tws", "speed"), [(52, 12, 5.49), (90, 12, 6.02), (135, 12, 6.10), (60, 8, 4.89)]
)
def test_check1_grid_speeds(twa: float, tws: float, speed: float) -> None:
    assert POLAR.speed_kn(twa, tws) == pytest.approx(speed, abs=1e-9)


def test_every_grid_point_is_reproduced() -> None:
    for i, twa in enumerate(POLAR.twa_deg):
        for j, tws in enumerate(POLAR.tws_kn):
            assert POLAR.speed_kn(twa, tws) == pytest.approx(POLAR.grid_speed_kn[i][j], abs=1e-9)


def test_beat_and_run_points_are_on_the_curve() -> None:
    for j, tws in enumerate(POLAR.tws_kn):
        b = POLAR.beat_angle_deg[j]
        assert POLAR.speed_kn(b, tws) * math.cos(math.radians(b)) == pytest.approx(
            POLAR.beat_vmg_kn[j], abs=1e-9
        )
        r = POLAR.run_angle_deg[j]
        assert -POLAR.speed_kn(r, tws) * math.cos(math.radians(r)) == pytest.approx(
            POLAR.run_vmg_kn[j], abs=1e-9
        )


def _slope(tws: float, twa: float, h: float) -> tuple[float, float]:
    left = (POLAR.speed_kn(twa, tws) - POLAR.speed_kn(twa - h, tws)) / h
    right = (POLAR.speed_kn(twa + h, tws) - POLAR.speed_kn(twa, tws)) / h
    return left, right


def test_smooth_in_angle_at_every_knot() -> None:
    """C1 across every knot (a piecewise-linear polar would jump in slope there)."""
    h = 1e-4
    for j, tws in enumerate(POLAR.tws_kn):
        knots = set(POLAR.twa_deg) | {POLAR.beat_angle_deg[j]} | {POLAR.run_angle_deg[j]}
        for twa in sorted(knots):
            if twa >= 180.0 - h:
                continue
            left, right = _slope(tws, twa, h)
            assert left == pytest.approx(right, abs=2e-3), (tws, twa, left, right)
    left, right = _slope(12.0, 60.0, h)
    assert abs(left) > 0.01  # the check would pass trivially on a flat curve


def test_between_knots_not_linear_and_no_overshoot() -> None:
    mid = POLAR.speed_kn(67.5, 12)
    lin = 0.5 * (POLAR.speed_kn(60, 12) + POLAR.speed_kn(75, 12))
    assert mid != pytest.approx(lin, abs=1e-3)
    for twa10 in range(520, 1500):
        v = POLAR.speed_kn(twa10 / 10.0, 12)
        assert 5.0 < v < 6.4  # within the 12-kn column's range: no spline wiggle


def test_in_irons_and_symmetry() -> None:
    for j, tws in enumerate(POLAR.tws_kn):
        beat = POLAR.beat_angle_deg[j]
        assert POLAR.speed_kn(beat - IRONS_SPAN_DEG, tws) == 0.0
        assert POLAR.speed_kn(10.0, tws) == 0.0
        assert 0.0 < POLAR.speed_kn(beat - 5.0, tws) < POLAR.speed_kn(beat, tws)
        # the drive falls away monotonically towards the wind
        vs = [POLAR.speed_kn(beat - IRONS_SPAN_DEG + k, tws) for k in range(int(IRONS_SPAN_DEG) + 1)]
        assert all(b > a for a, b in zip(vs, vs[1:], strict=False))
    assert POLAR.speed_kn(-75.0, 12) == POLAR.speed_kn(75.0, 12) == POLAR.speed_kn(285.0, 12)


def test_past_150_to_the_run_is_sensible() -> None:
    for j, tws in enumerate(POLAR.tws_kn):
        v150 = POLAR.speed_kn(150, tws)
        v180 = POLAR.speed_kn(180, tws)
        run_vmg = POLAR.run_vmg_kn[j]
        assert 0.8 * run_vmg - 1e-9 <= v180 <= run_vmg + 1e-9  # dead downwind never beats the best run VMG
        assert v180 <= v150 + 0.02
        for twa in range(150, 181):
            assert 0.5 * v150 < POLAR.speed_kn(twa, tws) < 1.1 * v150


def test_speed_between_wind_speeds_and_outside_the_table() -> None:
    assert POLAR.speed_kn(90, 11) == pytest.approx(0.5 * (5.75 + 6.02))
    assert POLAR.speed_kn(90, 3) == pytest.approx(4.27 / 2)
    assert POLAR.speed_kn(90, 0) == 0.0
    assert POLAR.speed_kn(90, 30) == POLAR.speed_kn(90, 20)


@pytest.mark.parametrize(("tws", "angle", "vmg"), [(8, 43.6, 3.06), (12, 42.9, 3.65)])
def test_check2_best_upwind_vmg(tws: float, angle: float, vmg: float) -> None:
    a, v = POLAR.best_vmg_upwind(tws)
    assert a == pytest.approx(angle, abs=1.0)
    assert v == pytest.approx(vmg, rel=0.01)
    assert v > 3.38 if tws == 12 else True  # a grid-only search finds 52 deg / 3.38 kn


def test_check2_best_downwind_vmg() -> None:
    a, v = POLAR.best_vmg_downwind(12)
    assert a == pytest.approx(161.0, abs=2.0)
    assert v == pytest.approx(5.03, rel=0.01)


def test_best_vmg_follows_the_published_angles_at_every_wind_speed() -> None:
    for j, tws in enumerate(POLAR.tws_kn):
        a, v = POLAR.best_vmg_upwind(tws)
        assert a == pytest.approx(POLAR.beat_angle_deg[j], abs=1.0) and v == pytest.approx(
            POLAR.beat_vmg_kn[j], rel=0.01
        )
        a, v = POLAR.best_vmg_downwind(tws)
        # the 6-kn run angle (148.4) lies 1.6 deg from the 150 grid point, whose rounded VMG is 0.005 higher
        assert a == pytest.approx(POLAR.run_angle_deg[j], abs=2.5) and v == pytest.approx(
            POLAR.run_vmg_kn[j], rel=0.01
        )


def test_bad_polar_data_names_the_field() -> None:
    good = {
        "twa_deg": [52, 90],
        "tws_kn": [6, 12],
        "speed_kn": [[4, 5], [4.5, 6]],
        "beat_angle_deg": [45, 43],
        "beat_vmg_kn": [2.5, 3.6],
        "run_angle_deg": [150, 160],
        "run_vmg_kn": [2.9, 5.0],
    }
    Polar(good)
    for field, bad, word in (
        ("twa_deg", [90, 52], "ascending"),
        ("speed_kn", [[4, 5]], "rows"),
        ("beat_vmg_kn", [2.5], "one per TWS"),
        ("run_vmg_kn", [2.9, float("nan")], "finite"),
        ("beat_angle_deg", [55, 43], "beat"),
    ):
        with pytest.raises(PolarError, match=word) as err:
            Polar({**good, field: bad})
        assert field.split("_")[0] in str(err.value)


def test_bad_boat_file_names_the_field_or_line() -> None:
    with pytest.raises(BoatFileError, match=r"vega\.toml.*line 3"):
        load_boat_text('name = "x"\n[hull]\nmass_kg = = 3\n', "vega.toml")
    with pytest.raises(BoatFileError, match="mass_kg"):
        load_boat_text(VEGA_TEXT.replace("mass_kg = 2700.0", "mass_kg = -2700.0"), "vega.toml")
    with pytest.raises(BoatFileError, match="unknown.*mass_lb"):
        load_boat_text(VEGA_TEXT.replace("mass_kg = 2700.0", "mass_kg = 2700.0\nmass_lb = 1"), "vega.toml")
    with pytest.raises(BoatFileError, match="source"):
        load_boat_text(VEGA_TEXT.replace('source = "jieter', 'origin = "jieter'), "vega.toml")
    with pytest.raises(BoatFileError, match=r"\[polar\].*tws_kn"):
        load_boat_text(VEGA_TEXT.replace("tws_kn = [6, 8,", "tws_kn = [6, 6,"), "vega.toml")


def test_every_hull_number_in_the_file_has_its_source_beside_it() -> None:
    lines = VEGA_TEXT.splitlines()
    start = lines.index("[hull]")
    keys = 0
    for i in range(start + 1, len(lines)):
        line = lines[i].strip()
        if line.startswith("["):
            break
        if line and not line.startswith("#"):
            keys += 1
            assert lines[i - 1].lstrip().startswith("#") or "#" in line, f"line {i + 1} has no source: {line}"
    assert keys >= 28  # every field of Hull that the file sets
