"""A boat's speed polar: smooth in true wind angle, linear in true wind speed, with beat and run angles.

The grid (a VPP's speeds at TWS x TWA) is extended per wind speed with two more knots from the same
source: the beat point ``(beat_angle, beat_vmg / cos(beat_angle))`` and the run point
``(run_angle, run_vmg / -cos(run_angle))``. Along TWA each column is a cubic Hermite spline:

- at the beat and run knots the slope is the one that makes the VMG stationary there,
  ``dv/dTWA = v * tan(TWA)`` (per radian), since those are the VPP's optimum angles;
- at grid knots the slope is Fritsch-Carlson's monotone one (no overshoot between knots);
- at 180 degrees the slope is 0 (the polar is symmetric) and the speed continues the VMG parabola
  whose vertex is the run point, through the nearest knot at least 10 degrees closer to the wind than
  the run angle, but not below 80% of the run VMG;
- closer than the beat angle the drive falls away on a cubic from the beat point (value and slope
  matched) to zero at ``beat_angle - IRONS_SPAN_DEG`` and stays zero closer to the wind (in irons).

Between TWS columns the speed is linear; below the lowest TWS it scales with TWS down to 0; above the
highest it is held. Evaluation is plain-float (``speed_kn``), cheap enough for every physics step.
"""

from __future__ import annotations

import bisect
import math
from bisect import bisect_right
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

__all__ = ["Polar", "PolarError", "IRONS_SPAN_DEG"]

_DEG = math.pi / 180.0
#: Below the beat angle the drive falls to zero over this many degrees.
IRONS_SPAN_DEG = 20.0
_RUN_FLOOR = 0.8  # the dead-run VMG is never put below this fraction of the best run VMG


class PolarError(ValueError):
    """A polar's data is malformed; the message names the field."""


@dataclass(frozen=True)
class _Column:
    """One TWS column: Hermite knots (TWA deg, speed kn, slope kn/deg) from the irons angle to 180."""

    twa_deg: tuple[float, ...]
    speed_kn: tuple[float, ...]
    slope_kn_deg: tuple[float, ...]
    irons_deg: float

    def speed(self, twa_deg: float) -> float:
        a = self.twa_deg
        if twa_deg <= self.irons_deg:
            return 0.0
        if twa_deg < a[0]:
            # in-irons cubic: 0 (slope 0) at irons_deg rising to the beat point with its slope
            h = a[0] - self.irons_deg
            u = (twa_deg - self.irons_deg) / h
            u2 = u * u
            return self.speed_kn[0] * (3.0 * u2 - 2.0 * u2 * u) + self.slope_kn_deg[0] * h * (u2 * u - u2)
        i = bisect_right(a, twa_deg)
        if i >= len(a):
            return self.speed_kn[-1]
        a_lo = a[i - 1]
        h = a[i] - a_lo
        u = (twa_deg - a_lo) / h
        u2 = u * u
        u3 = u2 * u
        v, m = self.speed_kn, self.slope_kn_deg
        return ((2.0 * u3 - 3.0 * u2 + 1.0) * v[i - 1] + (u3 - 2.0 * u2 + u) * h * m[i - 1]
                + (3.0 * u2 - 2.0 * u3) * v[i] + (u3 - u2) * h * m[i])


def _monotone_slopes(x: Sequence[float], y: Sequence[float]) -> list[float]:
    """Fritsch-Carlson slopes at interior knots (harmonic mean of the secants, 0 at a local extremum)."""
    d = [(y[i + 1] - y[i]) / (x[i + 1] - x[i]) for i in range(len(x) - 1)]
    m = [0.0] * len(x)
    for i in range(1, len(x) - 1):
        if d[i - 1] * d[i] > 0.0:
            w1 = 2.0 * (x[i + 1] - x[i]) + (x[i] - x[i - 1])
            w2 = (x[i + 1] - x[i]) + 2.0 * (x[i] - x[i - 1])
            m[i] = (w1 + w2) / (w1 / d[i - 1] + w2 / d[i])
    return m


def _stationary_vmg_slope(twa_deg: float, speed_kn: float) -> float:
    """dv/dTWA (kn/deg) that makes v cos(TWA) stationary at this point."""
    return speed_kn * math.tan(twa_deg * _DEG) * _DEG


def _dead_run_speed(knots: list[tuple[float, float]], run_deg: float, run_vmg_kn: float) -> float:
    """Speed at 180 deg: the VMG parabola with its vertex at the run point, floored (see module doc)."""
    if run_deg >= 180.0 - 1e-9:
        return run_vmg_kn
    ref = [(a, v) for a, v in knots if a <= run_deg - 10.0]
    vmg180 = _RUN_FLOOR * run_vmg_kn
    if ref:
        a, v = ref[-1]
        vmg_ref = -v * math.cos(a * _DEG)
        if vmg_ref < run_vmg_kn:
            k = (run_vmg_kn - vmg_ref) / (run_deg - a) ** 2
            vmg180 = max(vmg180, run_vmg_kn - k * (180.0 - run_deg) ** 2)
    return vmg180


def _build_column(twa: Sequence[float], speeds: Sequence[float], beat: tuple[float, float],
                  run: tuple[float, float]) -> _Column:
    beat_deg, beat_vmg = beat
    run_deg, run_vmg = run
    v_beat = beat_vmg / math.cos(beat_deg * _DEG)
    v_run = run_vmg / -math.cos(run_deg * _DEG)
    grid = [(a, v) for a, v in zip(twa, speeds, strict=True) if beat_deg < a and abs(a - run_deg) > 0.5]
    knots = sorted(grid + [(beat_deg, v_beat), (run_deg, v_run)])
    if run_deg < 180.0 - 0.5:
        knots.append((180.0, _dead_run_speed(knots, run_deg, run_vmg)))
    xs = [a for a, _ in knots]
    ys = [v for _, v in knots]
    slopes = _monotone_slopes(xs, ys)
    slopes[0] = _stationary_vmg_slope(beat_deg, v_beat)
    slopes[-1] = 0.0  # at 180 (or at a run knot within half a degree of it, its own stationary slope)
    if xs[-1] != run_deg:
        slopes[xs.index(run_deg)] = _stationary_vmg_slope(run_deg, v_run)
    return _Column(tuple(xs), tuple(ys), tuple(slopes), beat_deg - IRONS_SPAN_DEG)


def _floats(data: Mapping[str, object], name: str, n: int | None = None) -> list[float]:
    value = data.get(name)
    if not isinstance(value, (list, tuple)) or not value:
        raise PolarError(f"polar field {name!r} must be a non-empty list of numbers, got {value!r}")
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0.0:
            raise PolarError(f"polar field {name!r}[{i}] must be a finite number >= 0, got {v!r}")
        out.append(float(v))
    if n is not None and len(out) != n:
        raise PolarError(f"polar field {name!r} must have {n} entries (one per TWS), got {len(out)}")
    return out


class Polar:
    """A smooth speed polar built from a VPP grid; see the module docstring for the construction.

    Parameters
    ----------
    data : mapping
        ``twa_deg`` (ascending), ``tws_kn`` (ascending), ``speed_kn`` (one row per TWA, one column per
        TWS), ``beat_angle_deg``, ``beat_vmg_kn``, ``run_angle_deg``, ``run_vmg_kn`` (one per TWS).
    """

    def __init__(self, data: Mapping[str, object]) -> None:
        twa = _floats(data, "twa_deg")
        tws = _floats(data, "tws_kn")
        for name, seq in (("twa_deg", twa), ("tws_kn", tws)):
            if any(b <= a for a, b in zip(seq, seq[1:], strict=False)):
                raise PolarError(f"polar field {name!r} must be strictly ascending, got {seq}")
        if twa[-1] > 180.0 or tws[0] <= 0.0:
            raise PolarError("polar twa_deg must lie in (0, 180] and tws_kn must be > 0")
        rows = data.get("speed_kn")
        if not isinstance(rows, (list, tuple)) or len(rows) != len(twa):
            raise PolarError(f"polar field 'speed_kn' must have {len(twa)} rows (one per TWA)")
        grid = [_floats({"speed_kn": r}, "speed_kn", len(tws)) for r in rows]
        beat_a = _floats(data, "beat_angle_deg", len(tws))
        beat_v = _floats(data, "beat_vmg_kn", len(tws))
        run_a = _floats(data, "run_angle_deg", len(tws))
        run_v = _floats(data, "run_vmg_kn", len(tws))
        for j in range(len(tws)):
            if not (IRONS_SPAN_DEG < beat_a[j] < twa[0] and twa[0] < run_a[j] <= 180.0 and run_a[j] > 90.0):
                raise PolarError(f"polar beat/run angles for TWS {tws[j]} must satisfy "
                                 f"{IRONS_SPAN_DEG} < beat < {twa[0]} and 90 < run <= 180")
        self.twa_deg = tuple(twa)
        self.tws_kn = tuple(tws)
        self.grid_speed_kn = tuple(tuple(r) for r in grid)
        self.beat_angle_deg = tuple(beat_a)
        self.beat_vmg_kn = tuple(beat_v)
        self.run_angle_deg = tuple(run_a)
        self.run_vmg_kn = tuple(run_v)
        self._tws_cached = math.nan  # never equal: the first call computes the blend
        self._tws_blend: tuple = ()
        self._cols = [_build_column(twa, [grid[i][j] for i in range(len(twa))], (beat_a[j], beat_v[j]),
                                    (run_a[j], run_v[j])) for j in range(len(tws))]

    def speed_kn(self, twa_deg: float, tws_kn: float) -> float:
        """Boat speed (kn) at a true wind angle (deg, either side, folded into [0, 180]) and speed (kn)."""
        a = abs(twa_deg)
        if not a < 360.0:  # a wind angle off a heading is already in [0, 180]: no remainder to take
            a %= 360.0
        if a > 180.0:
            a = 360.0 - a
        if tws_kn != self._tws_cached:
            self._tws_cached = tws_kn
            self._tws_blend = self._blend(tws_kn)
        lo, hi, f_lo, f_hi = self._tws_blend
        if hi is None:
            return lo(a) if f_lo is None else lo(a) * f_lo
        return lo(a) * f_lo + hi(a) * f_hi

    def _blend(self, tws_kn: float) -> tuple:
        """How the columns blend at ``tws_kn``: (column's speed, None, scale or None, None) or (column's
        speed, column's speed, 1 - f, f). A steady wind asks for the same TWS step after step, so the last
        one is kept (with the columns' bound methods, looked up once)."""
        ws = self.tws_kn
        cols = self._cols
        if tws_kn <= ws[0]:
            return cols[0].speed, None, (tws_kn / ws[0] if tws_kn > 0.0 else 0.0), None
        if tws_kn >= ws[-1]:
            return cols[-1].speed, None, None, None
        j = bisect.bisect_right(ws, tws_kn) - 1
        f = (tws_kn - ws[j]) / (ws[j + 1] - ws[j])
        return cols[j].speed, cols[j + 1].speed, 1.0 - f, f

    def beat_angle_at(self, tws_kn: float) -> float:
        """The beat angle (deg) interpolated linearly in TWS (held outside the table)."""
        return _interp(self.tws_kn, self.beat_angle_deg, tws_kn)

    def _search(self, tws_kn: float, lo_deg: float, hi_deg: float, sign: float) -> tuple[float, float]:
        best_a, best_v = lo_deg, -math.inf
        n = int(round((hi_deg - lo_deg) / 0.5))
        for k in range(n + 1):
            a = lo_deg + k * 0.5
            v = sign * self.speed_kn(a, tws_kn) * math.cos(a * _DEG)
            if v > best_v:
                best_a, best_v = a, v
        lo, hi = max(lo_deg, best_a - 0.5), min(hi_deg, best_a + 0.5)
        g = (math.sqrt(5.0) - 1.0) / 2.0
        for _ in range(40):  # golden-section refinement of the bracketed maximum
            c, d = hi - g * (hi - lo), lo + g * (hi - lo)
            fc = sign * self.speed_kn(c, tws_kn) * math.cos(c * _DEG)
            fd = sign * self.speed_kn(d, tws_kn) * math.cos(d * _DEG)
            if fc >= fd:
                hi = d
            else:
                lo = c
        a = 0.5 * (lo + hi)
        return a, sign * self.speed_kn(a, tws_kn) * math.cos(a * _DEG)

    def best_vmg_upwind(self, tws_kn: float) -> tuple[float, float]:
        """(TWA deg, VMG kn) of the best upwind VMG, searched on the smooth polar."""
        return self._search(tws_kn, 1.0, 90.0, 1.0)

    def best_vmg_downwind(self, tws_kn: float) -> tuple[float, float]:
        """(TWA deg, VMG kn, positive) of the best downwind VMG, searched on the smooth polar."""
        return self._search(tws_kn, 90.0, 180.0, -1.0)


def _interp(xs: Sequence[float], ys: Sequence[float], x: float) -> float:
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    j = bisect.bisect_right(xs, x) - 1
    f = (x - xs[j]) / (xs[j + 1] - xs[j])
    return ys[j] * (1.0 - f) + ys[j + 1] * f
