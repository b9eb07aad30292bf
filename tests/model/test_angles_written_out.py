"""wrap_180 and y1_wfn_to_heading_cw_deg are written out for speed: the same bits as through wrap_360."""

import math
import struct

from hypothesis import given
from hypothesis import strategies as st

from mavsail import angles

EDGES = [0.0, -0.0, 1e-300, -1e-300, 1e-18, -1e-18, 180.0, -180.0, 359.99999999999994, 360.0, -360.0,
         540.0, -540.0, 1e16, -1e16, math.inf, -math.inf, math.nan]


def _bits(f, x: float) -> object:
    """The result's bits (NaN and -0.0 told apart), or the error it raises (an infinity: a domain error)."""
    try:
        return struct.pack("<d", f(x))
    except ValueError as exc:
        return type(exc)


@given(st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(EDGES))
def test_written_out_forms_are_bit_identical(deg: float) -> None:
    assert _bits(angles.wrap_180, deg) == _bits(lambda d: angles.wrap_360(d + 180.0) - 180.0, deg)
    assert _bits(angles.y1_wfn_to_heading_cw_deg, deg) == _bits(lambda d: angles.wrap_360(-d), deg)
