"""The paper's yaw model (layer 1): parameters, rudder law, the delay-line stepper, offline runs, scenarios.

The model is Eq. (19) of "A Control Method for a Bermuda Rigged Sailing Boat" with every feature a
switch, and its reference is the MATLAB code of appendix 5.2 (it drew the figures)::

    dy1/dt   = rate(t - tau)                                          [appendix: f(1) = ylag(2)]
    drate/dt = den/I * ( Lr*K*RA*v^2 * sind(R_a)
                         - 0.5*Ls*v*DC * rate(t - tau)                [Eq. (5), A_D omitted]
                         - 0.5*DCs*DenA*(v + Vw)*SA * rate(t - tau) ) [Eq. (16), if sail_drag]
    R_a      = sign(e) * Gp * min(|e + X(t)|, 35),   e = SP - y1(t - tau) - Gd * rate(t - tau)

y1 in degrees west of north (counter-clockwise), rate in deg/s, R_a in degrees (positive = left, the
boat turns counter-clockwise), ``sind`` the sine of degrees. History for t <= 0: y1 = HP, rate = 0.

Where the printed equations and the appendix code disagree (the reproduction follows the code)
------------------------------------------------------------------------------------------------
1. **Delay structure, Eq. (18)**: the equation delays only the controller's inputs and the drag; the
   code (``f(1) = ylag(2)``) also makes dy1/dt the *lagged* rate, so the kinematics are delayed too,
   and the water and sail drag act on the lagged rate. ``delay_mode="appendix"`` is the code;
   ``delay_mode="sensor"`` is the physical reading (only the controller sees stale data). The two give
   different critical delays (see :mod:`mavsail.model.critical`).
2. **Rudder limit, Eq. (13)**: the text says the rudder angle is limited to 35 degrees; the equation and
   the code clamp the *error* at 35 before the gain (``sign(e)*Gp*min(|e|, 35)``), so with Gp = 0.1 the
   rudder never exceeds 3.5 degrees. ``limit_mode="paper"`` is the code, ``"rudder"`` clamps the rudder.
3. **Eq. (19) prints 30**, the code uses 35.
4. **Derivative term, Eq. (12)** prints ``sin(Gp (SP - y1) - Gd y1')`` (G_d outside the gain); the code
   has ``Gp * (SP - y1 - Gd * y1')`` (inside), a factor Gp = 0.1 on the effective derivative gain.
   The model follows the code; the eq. (12) reading is the code with ``gd / gp``.
5. **Sail drag, Eq. (16)**: the printed ``-(C_Dr ... - C_Ds ...)`` makes the sail an anti-damping (a
   sign typo); the code subtracts both. The code multiplies the sail term by the *water* density
   ``den`` (it sits inside ``den*(1/I)*(...)``) and omits the stern arm r_cs that Eq. (16) puts in
   front of it. The model follows the code.
6. **Eq. (5) has the drag area A_D**; the code omits it (A_D = 1 m^2).
7. **Noise, Eq. (17)**: X enters only inside ``abs()`` in the clamp, never the sign. The code indexes
   ``Var(round(5*t)+1)``, meaning a value held for 0.2 s (boundaries at t = 0.1, 0.3, ...), but it
   rebuilds ``Var`` from fresh ``randn`` draws at *every call* of ``dde``, so as run it is white noise
   per right-hand-side evaluation, whose effect depends on dde23's step choice. The model implements
   the evident intent: one draw per hold interval (``noise_hold_s = 0.2``; 0 = a draw every step),
   from an injected generator.
8. **Parameter sets**: Table 1 / appendix 5.1 have v = 3 m/s, I = 100 kg m^2 and sail area 34.6 m^2;
   the text of Section 3.3 and appendix 5.2 use 35 m^2, and appendix 5.2 codes v = 5 m/s, I = 180 kg m^2.
   The text of Section 2.6 derives the rudder arm as 9.14/2 = 4.5 m; Table 1 and the code use 4.6 m
   for r_cr and 4.5 m for r_cs. Presets: :func:`table1_boat`, :func:`appendix52_boat`.
9. **Units**: the code integrates y1 in degrees and adds the torque/I (N m / kg m^2, i.e. rad/s^2 in
   SI) directly to a rate in deg/s, so the rudder is ~57x stronger than an SI reading would make it.
   The model follows the code.
10. **History**: Eq. (18) prints "y1(t) = HP and y1(t) = 0 for t <= 0"; the second is the rate (code:
    history ``[0 0]'`` with HP = 0). The dde23 call lists the lag twice (``[0.05 0.05]``) and uses one.
11. **Solver tolerances**: appendix 5.1 uses ode45 and 5.2 dde23 at their defaults (RelTol 1e-3), so
    the printed curves carry errors of that order; the reproduction is converged to ~1e-8.
12. **Figure 10's boat**: ``sim/fig10.toml`` runs the appendix-5.2 boat (``fig10_table1.toml`` the
    Table 1 boat); with the appendix delay structure the appendix-5.2 boat stops settling near
    tau = 0.08 s, while the Table 1 boat does so near 0.14 s with the 360-degree limit cycle the paper
    describes at 0.143 s (see ``tools/reproduce_paper.py``).

Contents
--------
- :mod:`mavsail.model.params`: :class:`Boat`, :class:`Environment`, :class:`Controller`, :class:`YawModel`,
  presets, :func:`final_model`.
- :mod:`mavsail.model.dynamics`: the rudder law and the undelayed right-hand side (reference forms).
- :mod:`mavsail.model.stepper`: :class:`YawStepper`, fixed-step RK4 with the delay line (live and offline);
  :mod:`mavsail.model.stepper_history` runs its history scheme, in Python or in the optional compiled
  core ``mavsail.model._stepcore`` (the same numbers, bit for bit).
- :mod:`mavsail.model.simulate`: :func:`simulate` and :func:`step_metrics` (offline, one boat).
- :mod:`mavsail.model.batch`: :class:`BatchYawStepper` (many boats as arrays; its sine in
  :mod:`mavsail.model.polysin`); :mod:`mavsail.model.batch_run`: :func:`simulate_batch`,
  :func:`batch_step_metrics`.
- :mod:`mavsail.model.critical`: :func:`critical_delay` (linearised, analytic) and
  :func:`simulated_critical_delay` (bisection on simulated runs).
- :mod:`mavsail.model.scenario`: :func:`parse_scenario_text`, :func:`run_scenario` (``sim/*.toml``; the
  shell's :func:`mavsail.shell.scenario_file.load_scenario` reads the file).
"""

import importlib
from typing import Any

from mavsail.model.batch import SWEEPABLE_FIELDS, BatchYawStepper
from mavsail.model.batch_run import BatchMetrics, BatchResult, batch_step_metrics, simulate_batch
from mavsail.model.dynamics import linear_coefficients, ode_rhs, rudder_left_deg
from mavsail.model.params import (
    DELAY_MODES,
    LIMIT_MODES,
    MAX_LATENCY_S,
    PRESETS,
    Boat,
    Controller,
    Environment,
    ParameterError,
    YawModel,
    appendix52_boat,
    final_model,
    table1_boat,
)
from mavsail.model.scenario import (
    Curve,
    Scenario,
    ScenarioError,
    ScenarioRun,
    Sweep,
    SweepRun,
    parse_scenario,
    parse_scenario_text,
    run_scenario,
)
from mavsail.model.simulate import SimulationResult, StepMetrics, simulate, step_metrics
from mavsail.model.stepper import YawStepper

# mavsail.model.critical's scan needs scipy.optimize (~0.5 s to import, inside critical_delay): the module
# is loaded on first use of one of its names, and its closed form (critical_latency_s) needs no scipy
_LAZY = {
    name: "mavsail.model.critical"
    for name in ("CriticalDelay", "characteristic", "critical_delay", "critical_latency_s",
                 "growth_rate_per_s", "rightmost_root", "simulated_critical_delay")
}


def __getattr__(name: str) -> Any:
    module_name = _LAZY.get(name)
    if module_name is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module_name), name)
    globals()[name] = value  # later look-ups skip this hook
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = [
    "DELAY_MODES",
    "LIMIT_MODES",
    "MAX_LATENCY_S",
    "PRESETS",
    "SWEEPABLE_FIELDS",
    "BatchMetrics",
    "BatchResult",
    "BatchYawStepper",
    "Boat",
    "Controller",
    "CriticalDelay",
    "Curve",
    "Environment",
    "ParameterError",
    "Scenario",
    "ScenarioError",
    "ScenarioRun",
    "SimulationResult",
    "StepMetrics",
    "Sweep",
    "SweepRun",
    "YawModel",
    "YawStepper",
    "appendix52_boat",
    "batch_step_metrics",
    "characteristic",
    "critical_delay",
    "critical_latency_s",
    "final_model",
    "growth_rate_per_s",
    "linear_coefficients",
    "ode_rhs",
    "parse_scenario",
    "parse_scenario_text",
    "rightmost_root",
    "rudder_left_deg",
    "run_scenario",
    "simulate",
    "simulate_batch",
    "simulated_critical_delay",
    "step_metrics",
    "table1_boat",
]
