#!/usr/bin/env python3
"""Build the yaw stepper's compiled core in place, beside its source (``mavsail/model/_stepcore*.so``).

For a checkout used through ``PYTHONPATH`` instead of an install, with whatever setuptools the Python has
(``python setup.py build_ext --inplace`` needs setuptools >= 77 to read pyproject.toml; ``pip install -e .``
builds it too). The extension and its flags are setup.py's :data:`STEPCORE`; unlike ``pip install``, a
failed compile is an error here (exit 1)::

    python tools/build_stepcore.py
"""

from __future__ import annotations

import os
import runpy
import sys
from pathlib import Path

from setuptools import Distribution
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ext = runpy.run_path(str(ROOT / "setup.py"), run_name="build_stepcore")["STEPCORE"]
    ext.optional = False
    os.chdir(ROOT)  # the sources, and the in-place target, are paths relative to the checkout
    command = build_ext(Distribution({"name": "mavsail", "ext_modules": [ext]}))
    command.inplace = True
    command.force = True  # asked to build: build, even over an up-to-date object
    command.ensure_finalized()
    try:
        command.run()
    except Exception as exc:  # a compiler error, or no compiler: setuptools' own exception types vary
        print(f"build_stepcore: {exc}", file=sys.stderr)
        return 1
    print(f"build_stepcore: built {command.get_ext_fullpath(ext.name)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
