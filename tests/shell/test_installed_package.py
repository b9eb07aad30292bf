"""What a non-editable ``pip install`` of the checkout carries: every data file the package reads at run time.

A preset the package loads from a folder outside ``mavsail/`` works in a checkout and is missing after
``pip install .``; ``mavsail run --boat albin-vega`` then said "no such sailing preset".
"""

from __future__ import annotations

import fnmatch
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _tracked(under: str) -> list[str]:
    if not (REPO / ".git").exists():
        pytest.skip("not a git checkout: the tracked files are unknown")
    out = subprocess.run(["git", "ls-files", under], cwd=REPO, capture_output=True, text=True, check=True)
    return out.stdout.split()


def test_every_data_file_in_the_package_is_declared_package_data():
    setuptools = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    globs = setuptools["package-data"]["mavsail"]
    tracked = _tracked("mavsail")
    # a C source is compiled by setup.py into an extension module, not read at run time: it must be one of
    # setup.py's sources instead
    setup_py = (REPO / "setup.py").read_text()
    for path in (p for p in tracked if p.endswith(".c")):
        assert f'"{path}"' in setup_py, f"{path} is neither package data nor a source setup.py compiles"
    data = [path for path in tracked if not path.endswith((".py", ".c"))]
    assert data, "the package has data files (the sailing presets)"
    for path in data:
        inside = path.removeprefix("mavsail/")
        assert any(fnmatch.fnmatch(inside, pattern) for pattern in globs), f"{path} is not installed"


def test_a_plain_pip_install_sails_the_preset(tmp_path: Path):
    source = tmp_path / "src"
    for path in _tracked("."):
        if path.startswith(("mavsail/", "pyproject.toml", "README.md", "setup.py")):
            (source / path).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / path, source / path)
    target = tmp_path / "site"
    installed = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                                str(target), str(source)], capture_output=True, text=True, timeout=300)
    assert installed.returncode == 0, installed.stdout + installed.stderr
    probe = ("import mavsail, sys; from mavsail.shell import sailboats; "
             "assert mavsail.__file__.startswith(sys.argv[1]), mavsail.__file__; "
             "print(sailboats.preset_names()); print(sailboats.load_preset('albin-vega').description)")
    ran = subprocess.run([sys.executable, "-c", probe, str(target)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=60, env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"})
    assert ran.returncode == 0, ran.stderr
    names, description = ran.stdout.splitlines()
    assert "albin-vega" in names
    assert "Albin Vega" in description
