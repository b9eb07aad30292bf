"""Convert between the paper's heading convention and the compass convention MAVLink speaks.

This is the one module that does so. The paper integrates the heading ``y1`` in *degrees west of north*
(counter-clockwise seen from above, Figure 2 of the paper); MAVLink headings are *clockwise from north*
(ATTITUDE.yaw in radians, GLOBAL_POSITION_INT.hdg in centidegrees, VFR_HUD.heading in degrees).

Rudder angle: the paper's ``R_a`` is positive when the rudder turns *left* (Eq. (1)), which turns the boat
counter-clockwise (y1 rises). Names carry the convention: ``rudder_left_deg``.
"""

from __future__ import annotations

from math import fmod

# fmod is exact, so only a negative remainder needs the turn added, and only that sum can round up to 360.


def wrap_360(deg: float) -> float:
    """Return ``deg`` wrapped into [0, 360)."""
    if 0.0 <= deg < 360.0:  # fmod gives back an angle already in range (bit for bit, -0.0 too)
        return deg
    out = fmod(deg, 360.0)
    if out < 0.0:
        out += 360.0
        if out >= 360.0:  # fmod(-1e-18, 360) + 360 rounds to 360.0 exactly
            return 0.0
    return out


def wrap_180(deg: float) -> float:
    """Return ``deg`` wrapped into [-180, 180): the signed short way round (``wrap_360(deg + 180) - 180``)."""
    out = fmod(deg + 180.0, 360.0)
    if out < 0.0:
        out += 360.0
        if out >= 360.0:
            return -180.0
    return out - 180.0


def y1_wfn_to_heading_cw_deg(y1_wfn_deg: float) -> float:
    """Compass heading (clockwise from north, [0, 360)) of a paper heading in degrees west of north."""
    out = fmod(-y1_wfn_deg, 360.0)  # wrap_360(-y1), written out as wrap_180 is
    if out < 0.0:
        out += 360.0
        if out >= 360.0:
            return 0.0
    return out


def heading_cw_to_y1_wfn_deg(heading_cw_deg: float) -> float:
    """Paper heading (degrees west of north, [0, 360)) of a compass heading."""
    return wrap_360(-heading_cw_deg)


def rate_wfn_to_cw_deg_s(rate_wfn_deg_s: float) -> float:
    """Yaw rate clockwise (compass sense) from a rate in the paper's west-of-north sense."""
    return -rate_wfn_deg_s


def rate_cw_to_wfn_deg_s(rate_cw_deg_s: float) -> float:
    """Yaw rate in the paper's west-of-north sense from a clockwise (compass) rate."""
    return -rate_cw_deg_s


def nearest_equivalent_deg(target_deg: float, reference_deg: float) -> float:
    """Return the angle equal to ``target_deg`` modulo 360 that lies within 180 degrees of ``reference_deg``.

    Used to unwrap a set point onto a continuously integrated heading so a controller fed the raw
    error turns the short way round.
    """
    return reference_deg + wrap_180(target_deg - reference_deg)
