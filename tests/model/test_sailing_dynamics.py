"""The sailing boat's dynamics: polar steady states, apparent wind, surge, trim, irons, leeway, heel,
current, and the preset's manoeuvring figures against those of a real 27-ft boat."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from mavsail.model.boats import load_boat_text
from mavsail.model.manoeuvres import (
    steady_sailing,
    tack_trial,
    turning_circle,
    yaw_step_response,
    zigzag_overshoots_deg,
)
from mavsail.model.params import ParameterError
from mavsail.model.sailing import KN_M_S, SailingBoatModel, apparent_wind, ideal_sheet_deg
from mavsail.model.wind import Current, Wind, WindField

VEGA_PATH = Path(__file__).resolve().parents[2] / "mavsail" / "boats" / "albin-vega.toml"
VEGA = load_boat_text(VEGA_PATH.read_text(), "albin-vega.toml")
HULL = VEGA.hull


def _ratio(twa: float, tws: float, speed_kn: float, **kw: float) -> float:
    b = steady_sailing(VEGA, twa, tws, **kw)
    return b.state.speed_through_water_m_s / KN_M_S / speed_kn


def test_steady_state_at_every_grid_point_is_within_3_percent_of_the_polar() -> None:
    """From rest, sail trimmed, heading held: every TWS x TWA of the certificate."""
    worst = 0.0
    for i, twa in enumerate(VEGA.polar.twa_deg):
        for j, tws in enumerate(VEGA.polar.tws_kn):
            r = _ratio(twa, tws, VEGA.polar.grid_speed_kn[i][j])
            worst = max(worst, abs(r - 1.0))
            assert abs(r - 1.0) < 0.03, (twa, tws, r)
    assert worst < 0.005


def test_steady_state_on_the_other_tack_and_between_grid_points() -> None:
    assert _ratio(-52.0, 12.0, 5.49) == pytest.approx(1.0, abs=0.01)  # wind over starboard
    assert _ratio(67.0, 11.0, VEGA.polar.speed_kn(67.0, 11.0)) == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize(
    ("tws", "twa", "bs", "aws", "awa"),
    [(12, 42.9, 4.98, 16.01, 30.7), (12, 90, 6.02, 13.43, 63.4), (12, 161, 5.32, 7.18, 147.0)],
)
def test_check3_apparent_wind(tws: float, twa: float, bs: float, aws: float, awa: float) -> None:
    got_aws, got_awa = apparent_wind(tws, twa, bs)
    assert got_aws == pytest.approx(aws, abs=0.01) and got_awa == pytest.approx(awa, abs=0.05)
    assert apparent_wind(tws, -twa, bs)[1] == pytest.approx(-awa, abs=0.05)


def test_the_boat_reports_the_apparent_wind_it_sails_in() -> None:
    b = steady_sailing(VEGA, 90.0, 12.0)  # wind from north, heading east: wind over the port side
    st = b.state
    aws, awa = apparent_wind(12.0 * KN_M_S, -90.0, st.speed_through_water_m_s)
    # leeway drift adds a little to the apparent wind; within 1 degree and 2%
    assert st.aws_m_s == pytest.approx(aws, rel=0.02) and st.awa_deg == pytest.approx(awa, abs=1.0)
    assert st.twa_deg == pytest.approx(-90.0, abs=1e-6) and st.tws_m_s == pytest.approx(12.0 * KN_M_S)


def test_speed_builds_and_dies_with_the_time_constant_of_the_mass() -> None:
    """Quadratic resistance: u(t) = u_p tanh(t / tau), tau = m (1 + a) / (0.5 rho S C_T u_p)."""
    tws, twa = 12.0, 75.0  # the apparent wind stays forward of the beam, so an eased sheet luffs the sail
    up = VEGA.polar.speed_kn(twa, tws) * KN_M_S
    tau = (
        HULL.mass_kg
        * (1 + HULL.surge_added_mass_fraction)
        / (0.5 * HULL.water_density_kg_m3 * HULL.wetted_area_m2 * HULL.resistance_coeff * up)
    )
    assert 10.0 < tau < 40.0  # a 2.7-t boat takes tens of seconds, not the paper's instant speed
    b = steady_sailing(VEGA, twa, tws, duration_s=tau)
    # windage and leeway make it a little different from the pure quadratic law
    assert b.state.speed_through_water_m_s / up == pytest.approx(math.tanh(1.0), abs=0.04)
    # now let the sheet fly: the sail luffs, the drive goes and the boat slows as 1 / (1 + t / tau)
    u0 = b.state.speed_through_water_m_s
    for _ in range(int(round(tau / 0.05))):
        b.advance(0.05, 0.0, 180.0)
    assert b.state.sail_efficiency == 0.0
    assert b.state.speed_through_water_m_s == pytest.approx(u0 / (1.0 + u0 / up), rel=0.1)


def test_trim_sets_the_fraction_of_the_polar() -> None:
    full = _ratio(60.0, 12.0, 5.73)
    over = _ratio(60.0, 12.0, 5.73, attack_deg=40.0)  # sheeted in too hard: stalled
    eased = _ratio(60.0, 12.0, 5.73, attack_deg=10.0)  # eased too far: luffing
    assert full == pytest.approx(1.0, abs=0.005)
    assert 0.5 < over < 0.97 and 0.5 < eased < 0.97
    assert _ratio(60.0, 12.0, 5.73, attack_deg=-5.0) < 0.05  # sheet out past the wind: no drive


def test_in_irons_the_boat_loses_way() -> None:
    wind = WindField(Wind(direction_from_deg=0.0, speed_m_s=12.0 * KN_M_S))
    b = SailingBoatModel(VEGA, wind, heading_cw_deg=5.0, speed_m_s=2.5)
    speeds = []
    for _ in range(int(120.0 / 0.05)):
        b.advance(0.05, 0.0, 0.0)
        speeds.append(b.state.speed_through_water_m_s)
    assert VEGA.polar.speed_kn(5.0, 12.0) == 0.0
    # a 2.7-t boat shoots head to wind for some boat lengths, loses its way within a minute or so and
    # then makes sternway under the windage of hull and rig
    assert speeds[int(10 / 0.05)] < 2.0 and speeds[int(30 / 0.05)] < 1.0 and speeds[int(70 / 0.05)] < 0.0
    assert all(b <= a + 1e-12 for a, b in zip(speeds, speeds[1:], strict=False))
    assert speeds[-1] > -0.6  # drifting astern at most about a knot
    assert abs(b.state.heading_cw_deg - 5.0) < 1.0  # and it does not sail off by itself


def test_leeway_and_heel_close_hauled_and_none_running() -> None:
    beat = steady_sailing(VEGA, 45.0, 12.0).state  # wind over the port side
    run = steady_sailing(VEGA, 170.0, 12.0).state
    reach = steady_sailing(VEGA, 90.0, 12.0).state
    assert 1.0 < beat.leeway_deg < 5.0  # pushed to starboard (leeward): COG right of the heading
    assert beat.cog_cw_deg - beat.heading_cw_deg == pytest.approx(beat.leeway_deg, abs=1e-6)
    assert abs(run.leeway_deg) < 0.1 and abs(run.cog_cw_deg - run.heading_cw_deg) < 0.1
    assert beat.heel_deg > reach.heel_deg > run.heel_deg >= 0.0
    assert 8.0 < beat.heel_deg < HULL.heel_max_deg
    assert beat.roll_deg == pytest.approx(beat.heel_deg)  # wind from port: heeled to starboard, roll > 0
    stbd = steady_sailing(VEGA, -45.0, 12.0).state
    assert stbd.roll_deg == pytest.approx(-beat.roll_deg, rel=1e-6) and stbd.leeway_deg < -1.0
    gale = steady_sailing(VEGA, 45.0, 30.0).state
    assert gale.heel_deg < HULL.heel_max_deg  # the crew depowers: heel never passes the limit


def test_current_adds_to_the_ground_track() -> None:
    drift = 1.0 * KN_M_S
    wind = WindField(Wind(direction_from_deg=0.0, speed_m_s=0.0), Current(set_deg=90.0, drift_m_s=drift))
    b = SailingBoatModel(VEGA, wind, heading_cw_deg=0.0, fixed_speed_m_s=2.5)
    for _ in range(200):
        st = b.step(0.05, 0.0)
    assert st.north_m == pytest.approx(2.5 * 10.0, rel=1e-9) and st.east_m == pytest.approx(
        drift * 10.0, rel=1e-9
    )
    assert st.cog_cw_deg == pytest.approx(math.degrees(math.atan2(drift, 2.5)))
    assert st.sog_m_s == pytest.approx(math.hypot(2.5, drift)) and st.heading_cw_deg == 0.0


def test_current_changes_the_wind_the_boat_sails_in() -> None:
    """A current running into a northerly wind makes the wind over the water stronger."""
    current = Current(set_deg=0.0, drift_m_s=1.0)
    b = steady_sailing(VEGA, 90.0, 10.0).state
    wind = WindField(Wind(direction_from_deg=0.0, speed_m_s=10.0 * KN_M_S), current)
    c = SailingBoatModel(VEGA, wind, heading_cw_deg=90.0, speed_m_s=b.speed_through_water_m_s)
    for _ in range(4000):
        c.advance(0.05, 0.0, ideal_sheet_deg(c.state.awa_deg, HULL.ideal_attack_deg))
    assert c.state.polar_speed_m_s == pytest.approx(
        VEGA.polar.speed_kn(90.0, (10.0 * KN_M_S + 1.0) / KN_M_S) * KN_M_S
    )
    assert c.state.speed_through_water_m_s > b.speed_through_water_m_s


def test_rudder_moves_at_its_rate_limit_and_stops_at_its_limit() -> None:
    b = SailingBoatModel(VEGA, heading_cw_deg=0.0, fixed_speed_m_s=3.0)
    st = b.step(0.1, 90.0)
    assert st.rudder_left_deg == pytest.approx(HULL.rudder_rate_deg_s * 0.1)
    for _ in range(50):
        st = b.step(0.1, 90.0)
    assert st.rudder_left_deg == HULL.rudder_limit_deg
    st = b.step(0.1, -90.0)
    assert st.rudder_left_deg == pytest.approx(HULL.rudder_limit_deg - HULL.rudder_rate_deg_s * 0.1)


def test_nomoto_k_and_t_scale_with_speed_as_nomoto_says() -> None:
    k1, t1 = HULL.nomoto(1.5)
    k2, t2 = HULL.nomoto(3.0)
    assert k2 == pytest.approx(2.0 * k1) and t2 == pytest.approx(0.5 * t1)
    k, t = yaw_step_response(VEGA, 3.0)
    assert k == pytest.approx(k2, rel=0.01)
    rudder_travel_s = 5.0 / HULL.rudder_rate_deg_s
    assert t == pytest.approx(t2 + 0.5 * rudder_travel_s, abs=0.05)
    # non-dimensional: K' = K L / U and T' = T U / L of a quick-steering small keelboat
    lwl = HULL.length_waterline_m
    assert 1.0 < k2 * lwl / 3.0 < 3.0 and 0.3 < t2 * 3.0 / lwl < 2.0
    assert 0.8 < t2 < 3.0  # slower than the paper's 0.37 s, as a 2.7-t boat is


def test_turning_circle_is_a_27ft_boats() -> None:
    """IMO MSC.137(76): advance <= 4.5 L, tactical diameter <= 5 L (ships); a fin-keel yacht: 1-3 L."""
    loa = HULL.length_overall_m
    tc = turning_circle(VEGA, 3.0, HULL.rudder_limit_deg)
    assert 1.0 * loa < tc.tactical_diameter_m < 3.0 * loa
    assert tc.advance_m < 4.5 * loa
    assert 1.0 * loa < tc.steady_diameter_m < 3.0 * loa
    k, _ = HULL.nomoto(3.0)  # the linear theory's steady circle, 2 V / (K sin(delta))
    assert tc.steady_diameter_m == pytest.approx(
        2 * 3.0 / (k * math.sin(math.radians(HULL.rudder_limit_deg))), rel=0.01
    )
    assert tc.transfer_m > 0.0  # it turned to starboard, as asked


def test_zigzag_10_10_is_within_the_imo_criteria() -> None:
    """IMO MSC.137(76) 5.3.3: for L/V < 10 s, first overshoot <= 10 deg and second <= 25 deg."""
    assert HULL.length_waterline_m / 3.0 < 10.0
    first, second = zigzag_overshoots_deg(VEGA, 3.0)
    assert 1.0 < first < 10.0 and 1.0 < second < 25.0
    slow_first, _ = zigzag_overshoots_deg(VEGA, 1.5)
    assert slow_first < first  # slower, the boat answers less and overshoots less


def test_bad_commands_are_refused_and_change_nothing() -> None:
    b = SailingBoatModel(VEGA, heading_cw_deg=10.0, fixed_speed_m_s=3.0)
    before = b.state
    for args in ((0.0, 0.0, 0.0), (0.01, math.nan, 0.0), (0.01, 0.0, math.inf), (-0.01, 0.0, 0.0)):
        with pytest.raises(ParameterError):
            b.step(*args)
    assert b.state == before
    with pytest.raises(ParameterError):
        SailingBoatModel(VEGA, heading_cw_deg=math.nan)
    with pytest.raises(ParameterError):
        SailingBoatModel(None)
    with pytest.raises(ParameterError, match="WindField"):
        SailingBoatModel(VEGA, Wind(speed_m_s=3.0))  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="rudder_limit_deg"):
        SailingBoatModel(VEGA, rudder_limit_deg=math.nan)


def test_a_tack_under_a_simple_heading_law_comes_through_the_wind() -> None:
    """Close-hauled on port at 12 kn, steer for the same angle on starboard: the boat tacks and sails on."""
    trial = tack_trial(VEGA, 12.0)
    assert 3.0 < trial.tack_s < 12.0  # a 27-footer comes through the wind in several seconds
    assert 0.3 * trial.start_speed_m_s < trial.lowest_speed_m_s < 0.8 * trial.start_speed_m_s
    assert trial.tack_s < trial.settle_s < 45.0  # and builds its speed again on the new tack
    assert 5.0 < trial.distance_lost_m < 60.0  # about one to a few boat lengths, as racing sailors count


def test_out_of_irons_by_backing_the_rudder() -> None:
    """Stopped head to wind, the rudder held over: sternway turns the bow off, then the sail draws."""
    wind = WindField(Wind(direction_from_deg=0.0, speed_m_s=12.0 * KN_M_S))
    b = SailingBoatModel(VEGA, wind, heading_cw_deg=2.0, speed_m_s=0.0)
    st = b.state
    went_astern = False
    for _ in range(int(90.0 / 0.05)):
        st = b.step(0.05, 30.0, ideal_sheet_deg(st.awa_deg, HULL.ideal_attack_deg))
        went_astern = went_astern or st.speed_through_water_m_s < -0.1
    assert went_astern and st.speed_through_water_m_s > 0.5


def test_a_heading_a_hair_west_of_north_reads_0_not_360() -> None:
    b = SailingBoatModel(VEGA, heading_cw_deg=-1e-18)  # -1e-18 % 360 rounds to 360.0 exactly
    assert 0.0 <= b.state.heading_cw_deg < 360.0
