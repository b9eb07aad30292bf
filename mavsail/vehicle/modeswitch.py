"""The mode registry of one boat and the rule of a mode change (what is refused, what a change resets).

Every mode class is in :data:`mavsail.vehicle.modes.MODE_CLASSES`: MANUAL, HOLD and GUIDED from
:mod:`mavsail.vehicle.modes`, AUTO, RTL and LOITER from :mod:`mavsail.vehicle.navigation`, registered here.
:class:`Modes` builds one object of each for the boat and switches between them; the modes' own timers
(a GUIDED target that lapses) run in its :meth:`Modes.poll`.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.vehicle import modes as modes_mod
from mavsail.vehicle.core import BoatCore, Part
from mavsail.vehicle.modes import ROVER_MODE_NUMBERS
from mavsail.vehicle.navigation import NAVIGATOR_MODES, NavigatorMode
from mavsail.vehicle.outbox import ALL_LINKS, Outgoing

for _cls in NAVIGATOR_MODES:
    modes_mod.register_mode(_cls)

#: modes whose entry puts the speed back to CRUISE_SPEED (Rover: AUTO, GUIDED, RTL, LOITER)
DEFAULT_SPEED_MODES = frozenset(ROVER_MODE_NUMBERS[name] for name in ("AUTO", "GUIDED", "RTL", "LOITER"))


class Modes(Part):
    """One object per registered mode, the current one in ``core.mode``; changes follow Rover's rules."""

    def __init__(self, core: BoatCore) -> None:
        self.core = core
        self.by_number: dict[int, modes_mod.Mode] = {}
        for number, cls in modes_mod.MODE_CLASSES.items():
            if issubclass(cls, (modes_mod.GuidedMode, NavigatorMode)):
                self.by_number[number] = cls(core.state, core.navigator)
            else:
                self.by_number[number] = cls(core.state)
        initial = int(core.param("INITIAL_MODE"))
        core.mode = self.by_number.get(initial, self.by_number[ROVER_MODE_NUMBERS["MANUAL"]])
        core.mode.enter(core.boot_s)
        self._apply_guided_timeout()
        core.param_listeners.append(self._on_param)

    def _on_param(self, name: str, value: float) -> None:
        if name == "GUID_TIMEOUT":
            self._apply_guided_timeout()

    def _apply_guided_timeout(self) -> None:
        guided = self.by_number[ROVER_MODE_NUMBERS["GUIDED"]]
        if isinstance(guided, modes_mod.GuidedMode):
            # the timer watches the script that streams the targets, which streams on the wall clock
            guided.timeout_s = self.core.link_s(self.core.param("GUID_TIMEOUT"))

    def guided(self) -> modes_mod.GuidedMode | None:
        """The current mode when it is GUIDED (set-points and heading commands act only then)."""
        mode = self.core.mode
        return mode if isinstance(mode, modes_mod.GuidedMode) else None

    def change(self, number: int, now_s: float) -> int:
        """Switch to mode ``number``; return the MAV_RESULT (a refusal says why in a STATUSTEXT)."""
        core = self.core
        if number not in ROVER_MODE_NUMBERS.values():
            return mavlink.MAV_RESULT_DENIED
        mode = self.by_number.get(number)
        if mode is None:
            core.outbox.statustext(mavlink.MAV_SEVERITY_WARNING, f"Mode {number} not available")
            return mavlink.MAV_RESULT_FAILED
        if mode is core.mode:
            return mavlink.MAV_RESULT_ACCEPTED
        core.navigator.sync(core.mission)  # AUTO needs the mission as uploaded by now
        try:
            mode.enter(now_s)
        except modes_mod.ModeRefused as exc:
            core.outbox.statustext(mavlink.MAV_SEVERITY_WARNING, f"Mode change to {mode.name} failed: {exc}")
            return mavlink.MAV_RESULT_FAILED
        core.mode = mode
        cruise = core.param("CRUISE_SPEED")
        if (
            number in DEFAULT_SPEED_MODES
            and core.target_speed_m_s != cruise
            and core.speed_divergence(cruise) is None
        ):
            # Rover's set_desired_speed_to_default on entering AUTO, GUIDED, RTL and LOITER: a
            # DO_CHANGE_SPEED lasts until the next such mode change
            core.set_speed(cruise)
        core.navigator.clear_output()  # no stale target in NAV_CONTROLLER_OUTPUT (updated when armed)
        if not isinstance(mode, NavigatorMode):
            core.navigator.stop()  # a mission pauses; GUIDED starts with no target
        # no on_arm here when already armed: enter() starts the mode from where the boat is (a second start
        # of a mission item would repeat its STATUSTEXT)
        core.guide_now()
        core.outbox.statustext(mavlink.MAV_SEVERITY_INFO, f"Mode {mode.name}")
        return mavlink.MAV_RESULT_ACCEPTED

    def poll(self, now_s: float) -> list[Outgoing]:
        texts = self.core.mode.poll(now_s)
        if not texts:
            return []
        builder = self.core.outbox.statustext_builder
        return [(ALL_LINKS, m) for severity, text in texts for m in builder.messages(severity, text)]

    def next_deadline(self) -> float:
        return self.core.mode.next_deadline()
