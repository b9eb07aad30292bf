"""setup.py's extension links the C maths library only where there is one (not on Windows)."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import pytest

SETUP_PY = Path(__file__).resolve().parents[2] / "setup.py"


@pytest.mark.parametrize(("platform", "libraries"), [("win32", []), ("linux", ["m"]), ("darwin", ["m"])])
def test_the_stepcore_links_libm_only_where_it_exists(monkeypatch: pytest.MonkeyPatch, platform: str,
                                                       libraries: list[str]) -> None:
    """MSVC's linker stops at a missing m.lib, and the optional build would then give up on Windows."""
    monkeypatch.setattr(sys, "platform", platform)
    ext = runpy.run_path(str(SETUP_PY), run_name="review_setup")["STEPCORE"]
    assert ext.libraries == libraries
    assert ext.optional
