"""The MAVLink parameter protocol over the table of :mod:`mavsail.vehicle.params`.

PARAM_REQUEST_LIST streams every PARAM_VALUE to the link that asked, paced (:data:`PARAM_BURST` per
:data:`PARAM_BURST_PERIOD_S`, as ArduPilot paces its list); a repeat while the list streams restarts it at
the same pace, so a flood of requests cannot multiply the output. The pace is in seconds of the ground
station's clock (:meth:`BoatCore.link_s`): it spares the station's receive buffer, which a station empties
on the wall clock whatever the speedup. PARAM_REQUEST_READ answers by index or name. PARAM_SET rounds as
ArduPilot does for the type, then: accepted, the new value is echoed to every link; refused, the old value
goes back to the sender with a STATUSTEXT saying why.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.vehicle import params as params_mod
from mavsail.vehicle.core import BoatCore, Part
from mavsail.vehicle.outbox import ALL_LINKS, Outgoing

#: PARAM_REQUEST_LIST sends this many PARAM_VALUEs per PARAM_BURST_PERIOD_S
PARAM_BURST = 10
PARAM_BURST_PERIOD_S = 0.005
#: PARAM_VALUE.param_index of an answer to PARAM_SET (MAVLink's "not an index")
_NO_INDEX = 65535


def param_name(raw: Any) -> str:
    """A param_id field as text: up to its first NUL."""
    if isinstance(raw, bytes):
        raw = raw.split(b"\x00", 1)[0].decode("ascii", errors="replace")
    return str(raw).split("\x00", 1)[0]


def set_value(value: float, param_type: int) -> float:
    """What ArduPilot stores for a PARAM_SET of ``value`` into a parameter of ``param_type``.

    REAL32 is tidied to the float32 it travels as; an integer type adds 0.01 away from zero and truncates,
    as AP_Param::set_float (3.9999 -> 4, 1.5 -> 1, -0.0 -> 0).
    """
    if param_type == params_mod.REAL32:
        return params_mod.tidy_real32(value)
    if math.isfinite(value):
        return float(math.trunc(value + math.copysign(0.01, value)))
    return value


class ParamProtocol(Part):
    """PARAM_REQUEST_LIST, PARAM_REQUEST_READ and PARAM_SET; the paced list is its timer."""

    MESSAGES = ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET")

    def __init__(self, core: BoatCore) -> None:
        self.core = core
        self._queues: dict[int, tuple[int, float]] = {}  # link -> (next index, next send time)
        self._handlers: dict[str, Callable[[Any, float, int], list[Outgoing]]] = {
            "PARAM_REQUEST_LIST": self._request_list,
            "PARAM_REQUEST_READ": self._request_read,
            "PARAM_SET": self._set,
        }
        faults = core.faults
        self._list_unanswered = faults.first("param.list_unanswered")
        self._missing = faults.first("param.missing")
        #: one index in this many is left out of the list (the ``param.missing`` fault); 0: none is
        self._missing_every = 0 if self._missing is None else int(self._missing["every"])
        self._echo_wrong = faults.first("param.set_echo_wrong")

    def handle(self, msg: Any, now_s: float, link: int) -> list[Outgoing]:
        return self._handlers[msg.get_type()](msg, now_s, link)

    def value_message(
        self, index: int, param_index: int | None = None
    ) -> mavlink.MAVLink_param_value_message:
        """PARAM_VALUE of parameter number ``index`` (``param_index`` overrides the index it reports)."""
        spec = self.core.params_table.specs[index]
        return mavlink.MAVLink_param_value_message(
            spec.name.encode("ascii"),
            self.core.param_list[index],
            spec.param_type,
            len(self.core.params_table),
            index if param_index is None else param_index,
        )

    def announce(self, name: str) -> None:
        """Tell every ground station the value of ``name`` changed (as a PARAM_SET echo would)."""
        self.core.outbox.send(self.value_message(self.core.params_table.index[name]))

    def _left_out(self, index: int) -> bool:
        """True for an index the ``param.missing`` fault leaves out (counted as one of its hits)."""
        every = self._missing_every
        if index % every != every - 1:
            return False
        assert self._missing is not None
        self.core.faults.hit(self._missing)
        return True

    def _request_list(self, msg: Any, now_s: float, link: int) -> list[Outgoing]:
        if self._list_unanswered is not None and self.core.faults.take(self._list_unanswered):
            return []
        queued = self._queues.get(link)
        if queued is not None:
            self._queues[link] = (0, queued[1])  # restart at the same pace
            return []
        self._queues[link] = (0, now_s)
        return self.poll(now_s)

    def poll(self, now_s: float) -> list[Outgoing]:
        if not self._queues:  # the vehicle polls this at every deadline; a list is sent seldom
            return []
        out: list[Outgoing] = []
        count = len(self.core.params_table)
        for link, (index, due_s) in list(self._queues.items()):
            if due_s > now_s:
                continue
            stop = min(count, index + PARAM_BURST)
            if self._missing_every:
                out.extend((link, self.value_message(i)) for i in range(index, stop) if not self._left_out(i))
            else:
                out.extend((link, self.value_message(i)) for i in range(index, stop))
            if stop >= count:
                del self._queues[link]
            else:
                self._queues[link] = (stop, now_s + self.core.link_s(PARAM_BURST_PERIOD_S))
        return out

    def next_deadline(self) -> float:
        if not self._queues:
            return math.inf
        return min(t for _, t in self._queues.values())

    def _request_read(self, msg: Any, now_s: float, link: int) -> list[Outgoing]:
        index = int(msg.param_index)
        if index < 0:
            index = self.core.params_table.index.get(param_name(msg.param_id), -1)
        elif index >= len(self.core.params_table):
            index = -1
        if index >= 0 and self._missing_every and not self._missing["read"] and self._left_out(index):
            return []
        return [] if index < 0 else [(link, self.value_message(index))]

    def _set(self, msg: Any, now_s: float, link: int) -> list[Outgoing]:
        name = param_name(msg.param_id)
        statustext = self.core.outbox.statustext_builder.messages
        if name not in self.core.params_table.index:
            return [(link, m) for m in statustext(mavlink.MAV_SEVERITY_WARNING, f"Unknown parameter {name}")]
        spec = self.core.params_table.by_name[name]
        reason = self.core.set_param(name, set_value(msg.param_value, spec.param_type))
        echo = self.value_message(self.core.params_table.index[name], _NO_INDEX)
        if reason is None:
            wrong = self._echo_wrong
            if wrong is not None and wrong["name"] in ("", name) and self.core.faults.take(wrong):
                echo.param_value = float(echo.param_value) + float(wrong["delta"])
            return [(ALL_LINKS, echo)]
        texts = statustext(mavlink.MAV_SEVERITY_WARNING, f"{name} refused: {reason}")
        return [(link, echo)] + [(ALL_LINKS, m) for m in texts]
