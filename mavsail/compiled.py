"""Whether mavsail may use its compiled cores: ``MAVSAIL_PURE_PYTHON=1`` in the environment says no.

A compiled core (``mavsail.model._stepcore``, built by ``pip install`` when a C compiler is there) gives
the same numbers, bit for bit, as the Python it replaces, only faster; the switch is for comparing the two
and for ruling the extension out when chasing a problem. The model layer reads no environment, so the
flag is read here, once, at import: set it before mavsail is imported.
"""

from __future__ import annotations

import os

__all__ = ["ALLOWED"]

#: False when ``MAVSAIL_PURE_PYTHON`` is set to anything but "" or "0".
ALLOWED: bool = os.environ.get("MAVSAIL_PURE_PYTHON", "").strip() in ("", "0")
