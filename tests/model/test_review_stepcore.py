"""The compiled stepper core on rings that are not what the stepper leaves in them: an error, never a crash.

The C loop indexes the stepper's six ring lists through borrowed pointers with no bounds checks, so any
Python code it lets run mid-loop (a ``__float__``, a ``__del__``) or a list resized between runs could make
it read freed memory. Each case runs in a child interpreter, so a crash is a failed test, not a dead run.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from mavsail.model import YawStepper, final_model, stepper_history

ROOT = Path(__file__).resolve().parents[2]
needs_compiled = pytest.mark.skipif(not stepper_history.COMPILED_CORE,
                                    reason="the compiled core is not built or is switched off here")

_SETUP = """
from mavsail.model import YawStepper, final_model
m = final_model().with_controller(noise_std_deg=0.0, latency_s=0.5)
d = YawStepper(m, 0.01, 5.0)
rings = (d._ry, d._rr, d._fyl, d._frl, d._fyr, d._frr)
def clear():
    for ring in rings:
        ring.clear()
"""


def _child(body: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    code = textwrap.dedent(_SETUP) + textwrap.dedent(body)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)


def _assert_type_error(done: subprocess.CompletedProcess[str], what: str) -> None:
    assert done.returncode == 1, f"returncode {done.returncode} (a negative one is a crash): {done.stderr}"
    assert what in done.stderr, done.stderr


@needs_compiled
def test_a_float_method_that_empties_the_rings_is_refused_not_run() -> None:
    done = _child("""
        class F:
            def __float__(self):
                clear()
                return 1.0
        d._ry[d._plans[1][0] % d._size] = F()  # the first lagged value the first step reads
        d.run(1.0, 100)
    """)
    _assert_type_error(done, "TypeError: _stepcore: a ring holds a F, not a float")


@needs_compiled
def test_a_replaced_item_whose_finaliser_empties_the_rings_dies_after_the_run() -> None:
    done = _child("""
        class G(float):
            def __del__(self):
                clear()
        d._fyr[0] = G(0.0)  # overwritten by the first step, before the loop reads the rings again
        d.run(1.0, 100)
        print("steps", d._k, "rings", len(d._ry))
    """)
    assert done.returncode == 0, f"returncode {done.returncode}: {done.stderr}"
    assert done.stdout.split() == ["steps", "100", "rings", "0"], done.stdout


@needs_compiled
def test_a_ring_shortened_between_runs_is_an_error() -> None:
    done = _child("""
        d.run(1.0, 10)
        d._ry.pop()
        d.run(1.0, 10)
    """)
    _assert_type_error(done, "ValueError: _stepcore: a ring is not a list of the ring's size")


@needs_compiled
def test_a_model_of_numpy_scalars_gives_the_same_bits_in_both_cores() -> None:
    """The Python core stores numpy float64 items in the rings then; the C core takes them and frees them."""
    m = final_model().with_controller(noise_std_deg=0.0, latency_s=0.5, gp=np.float64(0.2))
    m = m.with_boat(**{f: np.float64(v) for f, v in vars(m.boat).items() if isinstance(v, float)})
    pure, comp = YawStepper(m, 0.01, 5.0), YawStepper(m, 0.01, 5.0)
    pure._run = stepper_history.run_history_py
    for st in (pure, comp):
        st.run(30.0, 150)
        st.run_rudder(7.0, 20)
        st.run(-10.0, 150)
    assert [float(x).hex() for x in pure._ry] == [float(x).hex() for x in comp._ry]
    assert (float(pure._y).hex(), float(pure._r).hex()) == (comp._y.hex(), comp._r.hex())


@needs_compiled
def test_a_run_that_fails_part_way_keeps_the_steps_it_took() -> None:
    """The rings already hold the steps before the bad item: the step count and state must match them, so
    the stepper, its ring mended, goes on exactly as one that never failed."""
    m = final_model().with_controller(noise_std_deg=0.0, latency_s=0.5)
    clean, torn = YawStepper(m, 0.01, 5.0), YawStepper(m, 0.01, 5.0)
    plan_b = torn._plans[1][1]  # the second lag point of the half-step stage
    bad_step = 4
    slot = (bad_step + plan_b) % torn._size  # read first by step 4, written by none before it
    kept = torn._ry[slot]
    torn._ry[slot] = "not a float"
    with pytest.raises(TypeError, match="a ring holds a str"):
        torn.run(30.0, 100)
    assert torn.steps == bad_step
    torn._ry[slot] = kept
    torn.run(30.0, 100 - bad_step)
    clean.run(30.0, 100)
    assert torn.steps == clean.steps
    assert (torn.y1_wfn_deg.hex(), torn.rate_wfn_deg_s.hex()) == (clean.y1_wfn_deg.hex(),
                                                                  clean.rate_wfn_deg_s.hex())
    assert [x.hex() for x in torn._ry] == [x.hex() for x in clean._ry]
