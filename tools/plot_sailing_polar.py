#!/usr/bin/env python3
"""Plot a sailing preset's polar: the smooth curves, the certificate's points, and the speeds sailed.

``python tools/plot_sailing_polar.py [--boat mavsail/boats/albin-vega.toml] [-o docs/sailing_polar.png]``

On matplotlib polar axes (TWA clockwise from the top, boat speed in knots as the radius): for each
TWS the interpolated polar from 0 to 180 degrees, the certificate's grid points, its beat and run
points (squares), the best VMG angles found on the smooth polar (triangles), and, with ``--sailed``,
the steady speed the model reaches at every grid point (crosses; slower: 56 runs of 200 s simulated).
"""

from __future__ import annotations

import argparse
import io
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mavsail.model.boats import BoatPreset, load_boat_text  # noqa: E402
from mavsail.model.manoeuvres import steady_sailing  # noqa: E402
from mavsail.model.sailing import KN_M_S  # noqa: E402
from mavsail.shell.atomicfile import atomic_write_bytes  # noqa: E402
from mavsail.shell.sailsim import draw_polar  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def plot(preset: BoatPreset, sailed: bool) -> bytes:
    p = preset.polar
    fig = plt.figure(figsize=(7.5, 8.0))
    ax = fig.add_subplot(projection="polar")
    draw_polar(ax, preset)  # the smooth curves and the certificate's grid, as `mavsail sim` draws them
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(p.tws_kn)))
    for j, (tws, colour) in enumerate(zip(p.tws_kn, colours, strict=True)):
        for a in (p.beat_angle_deg[j], p.run_angle_deg[j]):
            ax.plot(math.radians(a), p.speed_kn(a, tws), "s", color=colour, ms=4.5, mfc="none")
        for a, _ in (p.best_vmg_upwind(tws), p.best_vmg_downwind(tws)):
            ax.plot(math.radians(a), p.speed_kn(a, tws), "^", color=colour, ms=5.0)
        if sailed:
            reached = [steady_sailing(preset, twa, tws).state.speed_through_water_m_s / KN_M_S
                       for twa in p.twa_deg]
            ax.plot(np.radians(p.twa_deg), reached, "x", color="k", ms=5.0)
    ax.set_xlabel("boat speed, kn (radius); true wind angle, deg")
    ax.set_title(f"{preset.description}\no certificate grid, \u25a1 beat/run, \u25b3 best VMG on the smooth"
                 f" polar{', x sailed to steady state' if sailed else ''}", fontsize=9)
    ax.legend(title="TWS", loc="lower left", bbox_to_anchor=(-0.12, -0.02), fontsize=8)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--boat", default=str(ROOT / "mavsail" / "boats" / "albin-vega.toml"),
                        help="preset file")
    parser.add_argument("-o", "--output", default="sailing_polar.png", help="PNG to write")
    parser.add_argument("--sailed", action="store_true", help="also sail every grid point, plot the speeds")
    args = parser.parse_args(argv)
    path = Path(args.boat)
    preset = load_boat_text(path.read_text(encoding="utf-8"), path.name)
    atomic_write_bytes(Path(args.output), plot(preset, args.sailed))
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
