"""The optional compiled core of the yaw stepper (everything else is in pyproject.toml).

``pip install`` builds ``mavsail.model._stepcore`` from C with the machine's compiler; when that fails (no
compiler, no Python headers) the install still succeeds and mavsail runs its pure-Python stepper, which
gives the same numbers (see docs/development.md). ``tools/build_stepcore.py`` builds the same extension
in place from :data:`STEPCORE`.
"""

import sys

from setuptools import Extension, setup

STEPCORE = Extension(
    "mavsail.model._stepcore",
    sources=["mavsail/model/_stepcore.c"],
    # every double operation must round as Python's float does: no fused multiply-add (see the C file's
    # head); no -ffast-math either, which is never on unless asked for
    extra_compile_args=["-ffp-contract=off"],
    # Windows has no libm: sin() is in the C runtime, and MSVC's linker fails on a missing m.lib
    libraries=[] if sys.platform == "win32" else ["m"],
    optional=True,
)

if __name__ == "__main__":  # also under pip: setuptools' build backend runs this file as __main__
    setup(ext_modules=[STEPCORE])
