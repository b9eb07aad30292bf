#!/usr/bin/env python3
"""Benchmark the yaw model: single-boat step, vectorised batch vs solve_ivp, critical-delay search.

``python tools/bench_model.py`` prints, from one run on this machine:

1. the single-boat step (``YawStepper.step``, and ``run(sp, 4)`` as the vehicle calls it once per guidance
   period), microseconds per step (target <= 5 us), with the stepper core that ran (compiled or pure
   Python; ``MAVSAIL_PURE_PYTHON=1`` picks the latter);
2. a batch of 10,000 boats x 4,000 steps with G_d swept (one latency) and with the latency swept (one
   per boat): million boat-steps per second (target >= 20 M), and the time per scenario against
   ``scipy.integrate.solve_ivp`` on the same scenario (target >= 100x faster);
3. the critical-delay search, analytic and confirmed by simulation (target < 2 s).

``--quick`` shrinks every size (a smoke run, numbers not comparable). ``--json FILE`` also writes them.
"""

from __future__ import annotations

import argparse
import bisect
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from mavsail.cli import OneLineErrorParser
from mavsail.model import (
    BatchYawStepper,
    Controller,
    YawModel,
    YawStepper,
    appendix52_boat,
    critical_delay,
    final_model,
    ode_rhs,
    rudder_left_deg,
    simulated_critical_delay,
)
from mavsail.model.stepper import COMPILED_CORE
from mavsail.shell.atomicfile import atomic_write_text

DT_S = 0.0025  # 400 Hz, the live loop's physics rate


def bench_single(n_steps: int, repeats: int) -> dict[str, float]:
    """Best-of-``repeats`` microseconds per ``YawStepper.step`` for the live models."""
    cases = {
        "final_model_rudder_noise_tau0.05": final_model("rudder"),
        "final_model_paper_noise_tau0.05": final_model("paper"),
        "P_tau0.05": YawModel(boat=appendix52_boat(), controller=Controller(latency_s=0.05)),
        "P_tau0": YawModel(boat=appendix52_boat()),
    }
    out = {}
    for name, model in cases.items():
        best = math.inf
        for r in range(repeats):
            stepper = YawStepper(model, DT_S, rng=np.random.default_rng(r))
            step = stepper.step
            t0 = time.perf_counter()
            for _ in range(n_steps):
                step(180.0)
            best = min(best, time.perf_counter() - t0)
        out[name] = best / n_steps * 1e6
    # the live boat's use: run(sp, n) once per guidance period (4 steps of 5 ms at 50 Hz)
    best = math.inf
    for r in range(repeats):
        stepper = YawStepper(final_model("rudder"), 0.005, rng=np.random.default_rng(r))
        run = stepper.run
        t0 = time.perf_counter()
        for _ in range(n_steps // 4):
            run(180.0, 4)
        best = min(best, time.perf_counter() - t0)
    out["final_model_rudder_noise_tau0.05_dt5ms_run4"] = best / (n_steps // 4 * 4) * 1e6
    return out


def _batch_rate(model: YawModel, n_boats: int, n_steps: int, overrides: dict, repeats: int) -> float:
    best = math.inf
    for r in range(repeats):
        batch = BatchYawStepper(model, DT_S, n_boats, overrides=overrides, rng=np.random.default_rng(r))
        t0 = time.perf_counter()
        batch.run(180.0, n_steps)
        best = min(best, time.perf_counter() - t0)
    return best


def _solve_ivp_ode_s(model: YawModel, t_end_s: float, rtol: float, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        sol = solve_ivp(ode_rhs(model, 180.0), (0.0, t_end_s), [0.0, 0.0], rtol=rtol, atol=rtol)
        assert sol.success
    return (time.perf_counter() - t0) / n


def _solve_ivp_dde_s(model: YawModel, t_end_s: float, rtol: float) -> float:
    """Method of steps with solve_ivp (segments of one delay, dense output as history), appendix delays."""
    c = model.controller
    tau = c.latency_s
    accel, damp = model.rudder_accel_deg_s2, model.damping_per_s
    starts: list[float] = []
    sols: list = []

    def lagged(t: float) -> tuple[float, float]:
        if t <= 0.0:
            return 0.0, 0.0
        y = sols[bisect.bisect_right(starts, t) - 1].sol(t)
        return y[0], y[1]

    def fun(t: float, y: np.ndarray) -> list[float]:
        yl, rl = lagged(t - tau)
        ra = rudder_left_deg(c, 180.0 - yl - c.gd * rl)
        return [rl, accel * math.sin(math.radians(ra)) - damp * rl]

    t0 = time.perf_counter()
    t_a, y_a = 0.0, np.array([0.0, 0.0])
    while t_a < t_end_s - 1e-12:
        t_b = min(t_a + tau, t_end_s)
        sol = solve_ivp(fun, (t_a, t_b), y_a, rtol=rtol, atol=rtol, dense_output=True)
        starts.append(t_a)
        sols.append(sol)
        t_a, y_a = t_b, sol.y[:, -1]
    return time.perf_counter() - t0


def bench_batch(n_boats: int, n_steps: int, repeats: int, n_ivp: int) -> dict[str, float]:
    t_end_s = n_steps * DT_S
    base = YawModel(boat=appendix52_boat())
    gd = np.linspace(0.0, 1.0, n_boats)
    out: dict[str, float] = {"boats": n_boats, "steps": n_steps, "t_end_s": t_end_s}
    # gains swept, one latency (Figures 5/6 over many G_d, with the latency of Eq. (19))
    delayed = base.with_controller(latency_s=0.05)
    el = _batch_rate(delayed, n_boats, n_steps, {"gd": gd}, repeats)
    out["gd_sweep_tau0.05_Mboat_steps_s"] = n_boats * n_steps / el / 1e6
    out["gd_sweep_tau0.05_per_scenario_s"] = el / n_boats
    # the final model (paper clamp, sail drag, noise) with G_d swept
    el_final = _batch_rate(final_model("paper"), n_boats, n_steps, {"gd": gd}, repeats)
    out["final_model_gd_sweep_Mboat_steps_s"] = n_boats * n_steps / el_final / 1e6
    # no delay: the same sweep that solve_ivp can do directly
    el0 = _batch_rate(base, n_boats, n_steps, {"gd": gd}, repeats)
    out["gd_sweep_tau0_Mboat_steps_s"] = n_boats * n_steps / el0 / 1e6
    out["gd_sweep_tau0_per_scenario_s"] = el0 / n_boats
    # latency swept: one delay per boat
    lat = np.linspace(DT_S, 0.2, n_boats)
    el_lat = _batch_rate(delayed, n_boats, n_steps, {"latency_s": lat}, repeats)
    out["latency_sweep_Mboat_steps_s"] = n_boats * n_steps / el_lat / 1e6
    out["latency_sweep_per_scenario_s"] = el_lat / n_boats
    # solve_ivp, per scenario, same run
    pd = base.with_controller(gd=0.3)
    out["solve_ivp_ode_rtol1e-3_s"] = _solve_ivp_ode_s(pd, t_end_s, 1e-3, n_ivp)
    out["solve_ivp_ode_rtol1e-10_s"] = _solve_ivp_ode_s(pd, t_end_s, 1e-10, n_ivp)
    out["solve_ivp_dde_rtol1e-6_s"] = _solve_ivp_dde_s(delayed.with_controller(gd=0.3), t_end_s, 1e-6)
    # accuracy of each at t_end against DOP853 at rtol 1e-13, so the ratios compare like with like
    ref = solve_ivp(ode_rhs(pd, 180.0), (0.0, t_end_s), [0.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-13)
    stepper = YawStepper(pd, DT_S)
    stepper.run(180.0, n_steps)
    out["rk4_dt2.5ms_error_deg"] = abs(stepper.y1_wfn_deg - ref.y[0, -1])
    for rtol in (1e-3, 1e-10):
        sol = solve_ivp(ode_rhs(pd, 180.0), (0.0, t_end_s), [0.0, 0.0], rtol=rtol, atol=rtol)
        out[f"solve_ivp_rtol{rtol:.0e}_error_deg"] = abs(sol.y[0, -1] - ref.y[0, -1])
    per0, per_delay = out["gd_sweep_tau0_per_scenario_s"], out["gd_sweep_tau0.05_per_scenario_s"]
    out["speedup_vs_ivp_ode_rtol1e-3"] = out["solve_ivp_ode_rtol1e-3_s"] / per0
    out["speedup_vs_ivp_ode_rtol1e-10"] = out["solve_ivp_ode_rtol1e-10_s"] / per0
    out["speedup_vs_ivp_dde_rtol1e-6"] = out["solve_ivp_dde_rtol1e-6_s"] / per_delay
    return out


def bench_critical() -> dict[str, float]:
    model = YawModel(boat=appendix52_boat(), controller=Controller(gp=0.1))
    t0 = time.perf_counter()
    c = critical_delay(model)
    t1 = time.perf_counter()
    sim, runs = simulated_critical_delay(model, tol_s=1e-4)
    t2 = time.perf_counter()
    return {"analytic_s": c.latency_s, "simulated_s": sim, "simulated_runs": runs,
            "analytic_time_s": t1 - t0, "simulated_time_s": t2 - t1, "total_time_s": t2 - t0}


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def main(argv: list[str] | None = None) -> int:
    parser = OneLineErrorParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes: a smoke run")
    parser.add_argument("--boats", type=_positive_int, default=10_000)
    parser.add_argument("--steps", type=_positive_int, default=4_000)
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    if args.quick:
        n_single, n_boats, n_steps, repeats, n_ivp = 20_000, 500, 400, 1, 1
    else:
        n_single, n_boats, n_steps, repeats, n_ivp = 200_000, args.boats, args.steps, 3, 10
    print(f"mavsail model benchmark: Python {platform.python_version()}, numpy {np.__version__}, "
          f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}{' (quick)' if args.quick else ''}")
    single = bench_single(n_single, repeats)
    core = "compiled (mavsail.model._stepcore)" if COMPILED_CORE else "pure Python"
    print(f"\n1. single-boat step (YawStepper.step, dt 2.5 ms; run4: run(sp, 4) at dt 5 ms; best of runs; "
          f"core {core})   target <= 5 us")
    for name, us in single.items():
        print(f"   {name:36s} {us:6.2f} us/step   {5.0 / us:5.2f}x within target")
    batch = bench_batch(n_boats, n_steps, repeats, n_ivp)
    print(f"\n2. batch: {n_boats} boats x {n_steps} steps ({batch['t_end_s']:g} s simulated)   "
          f"target >= 20 M boat-steps/s, >= 100x solve_ivp per scenario")
    for key, label in (("gd_sweep_tau0.05_Mboat_steps_s", "G_d swept, tau 0.05 s (one latency)"),
                       ("final_model_gd_sweep_Mboat_steps_s", "G_d swept, final model (clamp, wind, noise)"),
                       ("gd_sweep_tau0_Mboat_steps_s", "G_d swept, no delay"),
                       ("latency_sweep_Mboat_steps_s", "latency swept (a latency per boat)")):
        print(f"   {label:44s} {batch[key]:6.1f} M boat-steps/s  {batch[key] / 20.0:5.2f}x target")
    print(f"   per scenario: batch {batch['gd_sweep_tau0_per_scenario_s'] * 1e6:.1f} us (no delay), "
          f"{batch['gd_sweep_tau0.05_per_scenario_s'] * 1e6:.1f} us (tau 0.05)")
    print(f"   accuracy at t_end (vs DOP853 rtol 1e-13): batch RK4 {batch['rk4_dt2.5ms_error_deg']:.1e} deg, "
          f"solve_ivp rtol 1e-3 {batch['solve_ivp_rtol1e-03_error_deg']:.1e} deg, "
          f"rtol 1e-10 {batch['solve_ivp_rtol1e-10_error_deg']:.1e} deg")
    rk4_err = max(batch["rk4_dt2.5ms_error_deg"], 1e-300)
    print(f"   solve_ivp RK45 rtol 1e-3  (ODE):  {batch['solve_ivp_ode_rtol1e-3_s'] * 1e3:8.2f} ms  "
          f"-> batch {batch['speedup_vs_ivp_ode_rtol1e-3']:8.0f}x faster, and solve_ivp "
          f"{batch['solve_ivp_rtol1e-03_error_deg'] / rk4_err:.0e}x less accurate")
    print(f"   solve_ivp RK45 rtol 1e-10 (ODE):  {batch['solve_ivp_ode_rtol1e-10_s'] * 1e3:8.2f} ms  "
          f"-> batch {batch['speedup_vs_ivp_ode_rtol1e-10']:8.0f}x faster, error ratio "
          f"{batch['solve_ivp_rtol1e-10_error_deg'] / rk4_err:.1f}")
    print(f"   solve_ivp method of steps (DDE):  {batch['solve_ivp_dde_rtol1e-6_s'] * 1e3:8.2f} ms  "
          f"-> batch {batch['speedup_vs_ivp_dde_rtol1e-6']:8.0f}x faster")
    crit = bench_critical()
    print("\n3. critical-delay search (appendix-5.2 boat, P control)   target < 2 s")
    print(f"   analytic (brentq on the characteristic equation): {crit['analytic_s']:.5f} s in "
          f"{crit['analytic_time_s'] * 1e3:.1f} ms")
    print(f"   simulated (bisection, {crit['simulated_runs']} runs, tol 1e-4 s):     "
          f"{crit['simulated_s']:.5f} s in {crit['simulated_time_s']:.2f} s")
    print(f"   total {crit['total_time_s']:.2f} s   {2.0 / crit['total_time_s']:.2f}x within target")
    if args.json:
        path = Path(args.json)
        report = {"stepper_core": core, "single_us_per_step": single, "batch": batch, "critical_delay": crit}
        atomic_write_text(path, json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
