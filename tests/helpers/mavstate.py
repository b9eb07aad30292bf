"""A pymavlink message (or codec) reduced to what must match another's, attribute by attribute."""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as M


def same(value: Any) -> Any:
    """A value reduced to what must match: its type and its bits (repr keeps -0.0 and nan apart)."""
    if isinstance(value, M.MAVLink_header):
        return ("header", [(k, same(v)) for k, v in vars(value).items()])
    if isinstance(value, list):
        return ("list", [same(v) for v in value])
    return (type(value).__name__, repr(value))


def attributes(obj: Any) -> list[tuple[str, Any]]:
    """Every attribute of ``obj`` in the order it was set, each reduced by :func:`same`."""
    return [(name, same(value)) for name, value in vars(obj).items()]
