"""The yaw stepper's two cores for the history scheme, pure Python and compiled C, give the same bits.

``mavsail.model.stepper_history`` runs the history scheme (latency >= one step, the live boat's) either in
plain Python or in the C extension ``mavsail.model._stepcore``, which takes every step without a noise
draw and leaves the draws to Python. A C operation that rounds differently from Python's (a fused
multiply-add, a reordered sum, another sine) moves the last bit of a heading: these tests compare the two
cores float.hex for float.hex, on the pinned digests and on random models, inputs and model changes.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mavsail.model import YawStepper, final_model, stepper_history

ROOT = Path(__file__).resolve().parents[2]
BITS_TESTS = ROOT / "tests" / "model" / "test_stepper_bits.py"


def _compiler_missing() -> str | None:
    """Why this machine cannot build the extension, or None if it can."""
    cc = (sysconfig.get_config_var("CC") or "cc").split()
    if not cc or shutil.which(cc[0]) is None:
        return f"no C compiler ({' '.join(cc) or 'CC unset'} not found): the pure-Python core runs"
    include = sysconfig.get_paths()["include"]
    if not (Path(include) / "Python.h").is_file():
        return f"no Python headers ({include}/Python.h): the pure-Python core runs"
    return None


NOT_BUILDABLE = _compiler_missing()
needs_compiled = pytest.mark.skipif(not stepper_history.COMPILED_CORE,
                                    reason="the compiled core is not built or is switched off here")


def test_the_compiled_core_is_built_and_used_where_it_can_be() -> None:
    if NOT_BUILDABLE:
        pytest.skip(NOT_BUILDABLE)
    if os.environ.get("MAVSAIL_PURE_PYTHON", "").strip() not in ("", "0"):
        pytest.skip("MAVSAIL_PURE_PYTHON is set: the pure-Python core runs by request")
    assert stepper_history.COMPILED_CORE, (
        "mavsail.model._stepcore is not built although this machine has a compiler and the headers: "
        "build it with `pip install -e .`, or for a checkout on PYTHONPATH `python tools/build_stepcore.py`")
    assert stepper_history.run_history is stepper_history.run_history_compiled


def test_the_build_tool_builds_the_extension_in_place(tmp_path: Path) -> None:
    """tools/build_stepcore.py, in a copy of the files it needs, leaves an importable module beside the C."""
    if NOT_BUILDABLE:
        pytest.skip(NOT_BUILDABLE)
    for rel in ("setup.py", "tools/build_stepcore.py", "mavsail/model/_stepcore.c"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, tmp_path / rel)
    done = subprocess.run([sys.executable, str(tmp_path / "tools" / "build_stepcore.py")], cwd=tmp_path,
                          capture_output=True, text=True, timeout=200)
    assert done.returncode == 0, done.stdout + done.stderr
    built = list((tmp_path / "mavsail" / "model").glob("_stepcore*"))
    assert [p.suffix for p in built if p.suffix != ".c"] in ([".so"], [".pyd"]), built
    probe = ("import importlib.util as u, sys; spec = u.spec_from_file_location('_stepcore', sys.argv[1]); "
             "m = u.module_from_spec(spec); spec.loader.exec_module(m); print(m.run_history.__name__)")
    so = next(p for p in built if p.suffix != ".c")
    loaded = subprocess.run([sys.executable, "-c", probe, str(so)], capture_output=True, text=True,
                            timeout=60)
    assert loaded.stdout.strip() == "run_history", loaded.stderr


def _run_digest_tests(pure: bool) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env.pop("MAVSAIL_PURE_PYTHON", None)
    if pure:
        env["MAVSAIL_PURE_PYTHON"] = "1"
    code = ("import sys, pytest; from mavsail.model import stepper_history as h; "
            "print('COMPILED_CORE', h.COMPILED_CORE, flush=True); "
            f"sys.exit(pytest.main(['-q', '-p', 'no:cacheprovider', {str(BITS_TESTS)!r}]))")
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=200)


@pytest.mark.parametrize("pure", [True, False], ids=["pure-python", "compiled"])
def test_the_pinned_digests_hold_under_each_core(pure: bool) -> None:
    """test_stepper_bits.py's digests, in a process of their own with the core chosen by the environment."""
    if not pure and not stepper_history.COMPILED_CORE:
        pytest.skip("the compiled core is not built or is switched off here")
    done = _run_digest_tests(pure)
    report = f"{shlex.join(done.args[:2])} ...\n{done.stdout}\n{done.stderr}"
    assert f"COMPILED_CORE {not pure}" in done.stdout, report
    assert done.returncode == 0, report


@contextmanager
def _core(run):  # type: ignore[no-untyped-def]
    """Steppers configured inside (built, or given a model) run the history scheme with ``run``."""
    saved = stepper_history.run_history
    stepper_history.run_history = run
    try:
        yield
    finally:
        stepper_history.run_history = saved


def _state(s: YawStepper) -> tuple:
    """The state, as float.hex (a NaN or a signed zero compares as its bits)."""
    return (s.y1_wfn_deg.hex(), s.rate_wfn_deg_s.hex(), s.rudder_left_deg.hex(), s.integral_deg_s.hex(),
            s.steps)


def _snapshot(s: YawStepper) -> tuple:
    """The state and the whole delay line, as float.hex."""
    rings = tuple(tuple(x.hex() for x in ring) for ring in (s._ry, s._rr, s._fyl, s._frl, s._fyr, s._frr))
    return (*_state(s), rings)


models = st.fixed_dictionaries({
    "limit_mode": st.sampled_from(["none", "paper", "rudder"]),
    "gp": st.floats(0.05, 3.0),
    "gd": st.floats(0.0, 3.0),
    "gi": st.sampled_from([0.0, 0.0, 0.3]),
    "limit_deg": st.floats(5.0, 40.0),
    # mostly the history scheme; now and then no delay or one shorter than a step, so that a model change
    # moves a stepper between schemes mid-run
    "latency_s": st.one_of(st.floats(0.005, 0.4), st.sampled_from([0.0, 0.002, 0.05, 0.0537, 1.3])),
    "noise_std_deg": st.sampled_from([0.0, 5.0]),
    "noise_hold_s": st.sampled_from([0.0, 0.2, 0.07]),
    "delay_mode": st.sampled_from(["appendix", "sensor"]),
})
# one chunk of a run: a law-driven run toward a set point, a held rudder, or a model change
chunks = st.one_of(
    st.tuples(st.just("run"), st.floats(-400.0, 400.0), st.integers(0, 12)),
    st.tuples(st.just("rudder"), st.floats(-60.0, 60.0), st.integers(0, 12)),
    st.tuples(st.just("step"), st.floats(-400.0, 400.0), st.just(1)),
    st.tuples(st.just("step_rudder"), st.floats(-60.0, 60.0), st.just(1)),
    st.tuples(st.just("model"), models, st.just(0)),
)


def _trace(run, dt_s: float, first: dict, plan: list, seed: int,  # type: ignore[no-untyped-def]
           rings_at_end: bool = False) -> list:
    """Every chunk's resulting snapshot, with the history scheme run by ``run`` (the delay line after every
    chunk, or with ``rings_at_end`` only after the last)."""
    base = final_model()
    with _core(run):
        s = YawStepper(base.with_controller(**first), dt_s, y1_wfn_deg=3.0, rate_wfn_deg_s=-1.5,
                       rng=np.random.default_rng(seed))
        out = []
        for kind, value, n in plan:
            if kind == "model":
                s.set_model(base.with_controller(**value))
            elif kind == "rudder":
                s.run_rudder(value, n)
            elif kind == "step":
                s.step(value)
            elif kind == "step_rudder":
                s.step_rudder(value)
            else:
                s.run(value, n)
            out.append(_state(s) if rings_at_end else _snapshot(s))
    return [*out, _snapshot(s)] if rings_at_end else out


@needs_compiled
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(dt_s=st.sampled_from([0.005, 0.0025, 0.01, 0.003]), first=models,
       plan=st.lists(chunks, min_size=1, max_size=40), seed=st.integers(0, 2**32 - 1))
def test_both_cores_take_the_same_steps_bit_for_bit(dt_s: float, first: dict, plan: list, seed: int) -> None:
    pure = _trace(stepper_history.run_history_py, dt_s, first, plan, seed)
    compiled = _trace(stepper_history.run_history_compiled, dt_s, first, plan, seed)
    for i, (a, b) in enumerate(zip(pure, compiled, strict=True)):
        assert a == b, f"after chunk {i}: {plan[i]}"


@needs_compiled
def test_a_long_live_run_is_the_same_under_both_cores() -> None:
    """The default boat's live use: an hour's worth of guidance periods (4 steps) in minutes of steps,
    the noise held 0.2 s, so the compiled core hands a draw back to Python every 40 steps."""
    model = final_model()
    draw = np.random.default_rng(3)
    plan = [("rudder" if i % 97 < 5 else "run", float(draw.uniform(-180.0, 180.0)), 4) for i in range(6000)]
    pure = _trace(stepper_history.run_history_py, 0.005, {}, plan, 5, rings_at_end=True)
    compiled = _trace(stepper_history.run_history_compiled, 0.005, {}, plan, 5, rings_at_end=True)
    assert model.controller.noise_std_deg > 0.0 and model.controller.latency_s >= 0.005
    assert pure[-1][4] == 24000
    assert pure == compiled


@needs_compiled
def test_the_compiled_core_stops_before_a_draw_and_leaves_it_to_python() -> None:
    """A run of the C core alone ends at the first step that draws noise and changes nothing for it."""
    s = YawStepper(final_model(), 0.005, rng=np.random.default_rng(1))
    s.run(10.0, 1)  # the first step draws (no noise yet): Python's
    core = stepper_history._core
    done = core.run_history(s, 10.0, None, 1000)
    # the noise is held 0.2 s from round(5 t): the next draw is due in the step that reaches t = 0.1 s
    assert 1 <= done < 1000
    before = _snapshot(s)
    assert core.run_history(s, 10.0, None, 5) == 0
    assert _snapshot(s) == before
    # a held rudder draws nothing: the core takes every step
    assert core.run_history(s, 0.0, 5.0, 50) == 50


@needs_compiled
def test_the_compiled_core_refuses_a_stepper_it_cannot_read() -> None:
    core = stepper_history._core
    with pytest.raises(TypeError):
        core.run_history(object(), 0.0, None)  # type: ignore[call-arg]
    with pytest.raises(AttributeError):
        core.run_history(object(), 0.0, None, 3)
