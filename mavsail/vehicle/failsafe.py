"""The GCS failsafe: act when the ground station's heartbeats stop while armed, clear when they come back.

As ArduPilot Rover: heartbeats of any MAV_TYPE_GCS sender count; the failsafe acts only when armed and after
a GCS was seen (``FS_GCS_ENABLE``, ``FS_GCS_TIMEOUT``), with ``FS_ACTION`` (0 report only, 1 and 3 RTL, 2
and 4 HOLD; ``FS_GCS_ENABLE`` = 2 lets a mission in AUTO go on), and clears when a heartbeat comes back.
``FS_GCS_TIMEOUT`` is seconds of the ground station's clock (:meth:`BoatCore.link_s`): a station sends its
heartbeat once a wall second whatever the speedup, so a healthy one is never taken for a silent one.
"""

from __future__ import annotations

import enum
import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.vehicle.core import BoatCore, Part
from mavsail.vehicle.modes import ROVER_MODE_NUMBERS
from mavsail.vehicle.modeswitch import Modes
from mavsail.vehicle.outbox import Outgoing


class FsAction(enum.IntEnum):
    """FS_ACTION values (ArduPilot Rover's)."""

    NOTHING = 0
    RTL = 1
    HOLD = 2
    SMART_RTL_OR_RTL = 3
    SMART_RTL_OR_HOLD = 4


#: FS_GCS_ENABLE: 2 = on, but a mission in AUTO carries on
FS_GCS_ENABLED_CONTINUE_MISSION = 2


class GcsFailsafe(Part):
    """Watches GCS heartbeats (HEARTBEAT); ``active`` while the failsafe has acted and no GCS came back."""

    MESSAGES = ("HEARTBEAT",)

    def __init__(self, core: BoatCore, modes: Modes) -> None:
        self.core = core
        self.modes = modes
        self._gcs_last_s: float | None = None
        self.active = False
        core.param_listeners.append(self._on_param)

    def _on_param(self, name: str, value: float) -> None:
        if name == "FS_GCS_ENABLE" and value == 0 and self.active:
            self._clear()

    def handle(self, msg: Any, now_s: float, link: int) -> list[Outgoing]:
        if msg.type == mavlink.MAV_TYPE_GCS:
            self._gcs_last_s = now_s
            if self.active:
                self._clear()
        return []

    def next_deadline(self) -> float:
        core = self.core
        if self.active or self._gcs_last_s is None or not core.armed or core.param("FS_GCS_ENABLE") == 0:
            return math.inf
        return self._gcs_last_s + core.link_s(core.param("FS_GCS_TIMEOUT"))

    def poll(self, now_s: float) -> list[Outgoing]:
        """Trigger when due; what it says (and the mode change) goes through the outbox."""
        if self._gcs_last_s is not None and self.next_deadline() <= now_s:  # no GCS seen: never due
            self._trigger(now_s)
        return []

    def _trigger(self, now_s: float) -> None:
        core = self.core
        self.active = True
        action = int(core.param("FS_ACTION"))
        core.outbox.statustext(mavlink.MAV_SEVERITY_CRITICAL, "Failsafe: GCS heartbeat lost")
        if action == FsAction.NOTHING:
            return
        if (
            core.param("FS_GCS_ENABLE") == FS_GCS_ENABLED_CONTINUE_MISSION
            and core.mode.number == ROVER_MODE_NUMBERS["AUTO"]
        ):
            return
        rtl = action in (FsAction.RTL, FsAction.SMART_RTL_OR_RTL)
        target = ROVER_MODE_NUMBERS["RTL"] if rtl else ROVER_MODE_NUMBERS["HOLD"]
        if core.mode.number != target:
            self.modes.change(target, now_s)

    def _clear(self) -> None:
        self.active = False
        self.core.outbox.statustext(mavlink.MAV_SEVERITY_INFO, "Failsafe: GCS heartbeat back")
