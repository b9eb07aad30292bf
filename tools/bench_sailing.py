#!/usr/bin/env python3
"""Benchmark the sailing boat: the polar sailed to steady state, VMGs, manoeuvres, and the step's cost.

``python tools/bench_sailing.py [--boat mavsail/boats/albin-vega.toml]`` prints, from one run:

1. every grid point of the preset's polar (each TWS x TWA) sailed from rest to steady state, sail
   trimmed at the ideal angle of attack and heading held: the ratio of the speed reached to the polar's;
2. per TWS, the best upwind and downwind VMG searched on the smooth polar against the certificate's
   beat/run figures, and the VMG the boat makes when sailed at that angle;
3. the Nomoto K and T at 3 m/s (linear theory and a measured rudder step), the turning circle at full
   rudder and the 10/10 zig-zag's overshoots; per TWS, a tack under a proportional heading law (time
   through the wind, lowest speed, distance lost upwind);
4. the sailing step's cost (``SailingBoatModel.advance`` with gusts, shifts and a current) in
   microseconds beside the paper stepper's (``YawStepper.step``, the live model) in the same run, and
   what 200 Hz physics costs of one core.

``--quick`` shortens the steady-state runs and the timing (a smoke run). ``--json FILE`` also writes
the figures.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

from mavsail.model import YawStepper, final_model
from mavsail.model.boats import BoatPreset, load_boat_text
from mavsail.model.manoeuvres import (
    steady_sailing,
    tack_trial,
    turning_circle,
    yaw_step_response,
    zigzag_overshoots_deg,
)
from mavsail.model.sailing import KN_M_S, SailingBoatModel
from mavsail.model.wind import Current, Wind, WindField
from mavsail.shell.atomicfile import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
DT_S = 0.005  # 200 Hz physics


def bench_polar(preset: BoatPreset, duration_s: float) -> dict[str, object]:
    """Steady-state speed over polar speed at every grid point (rows TWA, columns TWS)."""
    p = preset.polar
    rows = []
    for i, twa in enumerate(p.twa_deg):
        rows.append(
            [
                steady_sailing(preset, twa, tws, duration_s=duration_s).state.speed_through_water_m_s
                / KN_M_S
                / p.grid_speed_kn[i][j]
                for j, tws in enumerate(p.tws_kn)
            ]
        )
    flat = [r for row in rows for r in row]
    return {"ratios": rows, "min": min(flat), "max": max(flat)}


def bench_vmg(preset: BoatPreset, duration_s: float) -> list[dict[str, float]]:
    p = preset.polar
    out = []
    for j, tws in enumerate(p.tws_kn):
        up_a, up_v = p.best_vmg_upwind(tws)
        dn_a, dn_v = p.best_vmg_downwind(tws)
        sailed_up = steady_sailing(preset, up_a, tws, duration_s=duration_s).state
        sailed_dn = steady_sailing(preset, dn_a, tws, duration_s=duration_s).state
        out.append(
            {
                "tws_kn": tws,
                "beat_deg": up_a,
                "beat_vmg_kn": up_v,
                "cert_beat_deg": p.beat_angle_deg[j],
                "cert_beat_vmg_kn": p.beat_vmg_kn[j],
                "sailed_beat_vmg_kn": sailed_up.speed_through_water_m_s
                * math.cos(math.radians(up_a))
                / KN_M_S,
                "run_deg": dn_a,
                "run_vmg_kn": dn_v,
                "cert_run_deg": p.run_angle_deg[j],
                "cert_run_vmg_kn": p.run_vmg_kn[j],
                "sailed_run_vmg_kn": -sailed_dn.speed_through_water_m_s
                * math.cos(math.radians(dn_a))
                / KN_M_S,
            }
        )
    return out


def bench_manoeuvres(preset: BoatPreset, speed_m_s: float) -> dict[str, float]:
    h = preset.hull
    k, t = h.nomoto(speed_m_s)
    km, tm = yaw_step_response(preset, speed_m_s)
    tc = turning_circle(preset, speed_m_s, h.rudder_limit_deg)
    z1, z2 = zigzag_overshoots_deg(preset, speed_m_s)
    return {
        "speed_m_s": speed_m_s,
        "nomoto_k_per_s": k,
        "nomoto_t_s": t,
        "k_prime": k * h.length_waterline_m / speed_m_s,
        "t_prime": t * speed_m_s / h.length_waterline_m,
        "step_k_per_s": km,
        "step_t_s": tm,
        "advance_m": tc.advance_m,
        "tactical_diameter_m": tc.tactical_diameter_m,
        "steady_diameter_m": tc.steady_diameter_m,
        "tactical_over_loa": tc.tactical_diameter_m / h.length_overall_m,
        "zigzag_first_overshoot_deg": z1,
        "zigzag_second_overshoot_deg": z2,
    }


def bench_tacks(preset: BoatPreset) -> list[dict[str, float]]:
    out = []
    for tws in preset.polar.tws_kn:
        t = tack_trial(preset, tws)
        out.append(
            {
                "tws_kn": tws,
                "tack_s": t.tack_s,
                "settle_s": t.settle_s,
                "lowest_over_start": t.lowest_speed_m_s / t.start_speed_m_s,
                "distance_lost_m": t.distance_lost_m,
            }
        )
    return out


def bench_step(preset: BoatPreset, n_steps: int, repeats: int) -> dict[str, float]:
    """Best-of-``repeats`` microseconds per step: the sailing boat beside the paper's live stepper."""
    best_sail = best_paper = math.inf
    for r in range(repeats):
        wind = WindField(
            Wind(direction_from_deg=0.0, speed_m_s=6.0, gust_std_m_s=1.0, shift_std_deg=5.0),
            Current(set_deg=90.0, drift_m_s=0.5),
            rng=np.random.default_rng(r),
        )
        boat = SailingBoatModel(preset, wind, heading_cw_deg=60.0, speed_m_s=2.5)
        advance = boat.advance
        t0 = time.perf_counter()
        for _ in range(n_steps):
            advance(DT_S, 1.0, 30.0)
        best_sail = min(best_sail, time.perf_counter() - t0)
        paper = YawStepper(final_model(), DT_S, rng=np.random.default_rng(r))
        step = paper.step
        t0 = time.perf_counter()
        for _ in range(n_steps):
            step(180.0)
        best_paper = min(best_paper, time.perf_counter() - t0)
    sail_us = best_sail / n_steps * 1e6
    paper_us = best_paper / n_steps * 1e6
    return {
        "sailing_step_us": sail_us,
        "paper_step_us": paper_us,
        "ratio": sail_us / paper_us,
        "sailing_core_percent_at_200hz": sail_us * 200.0 / 1e4,
    }


def _print(polar: dict, vmg: list, man: dict, tacks: list, step: dict, preset: BoatPreset) -> None:
    p = preset.polar
    print("steady speed / polar speed (rows TWA deg, columns TWS kn)")
    print("  TWA " + "".join(f"{tws:>7.0f}" for tws in p.tws_kn))
    for twa, row in zip(p.twa_deg, polar["ratios"], strict=True):
        print(f"  {twa:>3.0f} " + "".join(f"{r:>7.4f}" for r in row))
    print(f"  min {polar['min']:.4f}  max {polar['max']:.4f}")
    print("best VMG on the smooth polar (certificate) and sailed at that angle")
    for v in vmg:
        print(
            f"  TWS {v['tws_kn']:>4.0f} kn: up {v['beat_deg']:5.1f} deg {v['beat_vmg_kn']:.2f} kn "
            f"({v['cert_beat_deg']:.1f} / {v['cert_beat_vmg_kn']:.2f}) "
            f"sailed {v['sailed_beat_vmg_kn']:.2f};  "
            f"down {v['run_deg']:5.1f} deg {v['run_vmg_kn']:.2f} kn ({v['cert_run_deg']:.1f} / "
            f"{v['cert_run_vmg_kn']:.2f}) sailed {v['sailed_run_vmg_kn']:.2f}"
        )
    print(
        f"manoeuvres at {man['speed_m_s']} m/s: Nomoto K {man['nomoto_k_per_s']:.3f} /s "
        f"(step {man['step_k_per_s']:.3f}),"
        f" T {man['nomoto_t_s']:.2f} s (step, with the rudder's travel, {man['step_t_s']:.2f}), "
        f"K' {man['k_prime']:.2f}, T' {man['t_prime']:.2f}"
    )
    print(
        f"  turning circle at full rudder: advance {man['advance_m']:.1f} m, tactical diameter "
        f"{man['tactical_diameter_m']:.1f} m ({man['tactical_over_loa']:.2f} LOA), "
        f"steady {man['steady_diameter_m']:.1f} m"
    )
    print(
        f"  10/10 zig-zag overshoots: {man['zigzag_first_overshoot_deg']:.1f} deg, "
        f"{man['zigzag_second_overshoot_deg']:.1f} deg"
    )
    print("tacks (rudder = 2 x heading error), from the best upwind angle on port to starboard")
    for t in tacks:
        print(
            f"  TWS {t['tws_kn']:>4.0f} kn: through to within 10 deg in {t['tack_s']:.1f} s, lowest speed "
            f"{t['lowest_over_start']:.0%} of the start, 95% again after {t['settle_s']:.1f} s, "
            f"{t['distance_lost_m']:.1f} m lost upwind"
        )
    print(
        f"step cost: sailing {step['sailing_step_us']:.2f} us, paper (YawStepper.step) "
        f"{step['paper_step_us']:.2f} us (x{step['ratio']:.1f}); 200 Hz sailing physics = "
        f"{step['sailing_core_percent_at_200hz']:.2f}% of a core"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--boat", default=str(ROOT / "mavsail" / "boats" / "albin-vega.toml"),
                        help="preset file")
    parser.add_argument("--quick", action="store_true", help="short runs (a smoke test)")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    path = Path(args.boat)
    preset = load_boat_text(path.read_text(encoding="utf-8"), path.name)
    duration = 60.0 if args.quick else 200.0
    print(
        f"mavsail sailing benchmark: {preset.name}, Python {platform.python_version()}, "
        f"numpy {np.__version__}"
    )
    polar = bench_polar(preset, duration)
    vmg = bench_vmg(preset, duration)
    man = bench_manoeuvres(preset, 3.0)
    tacks = bench_tacks(preset)
    step = bench_step(preset, 2000 if args.quick else 20000, 2 if args.quick else 5)
    _print(polar, vmg, man, tacks, step, preset)
    if args.json:
        atomic_write_text(
            Path(args.json),
            json.dumps(
                {"polar": polar, "vmg": vmg, "manoeuvres": man, "tacks": tacks, "step": step}, indent=2
            )
            + "\n",
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
