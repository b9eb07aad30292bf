"""Execute missions and go to places: the current item, the heading and speed to steer, what was reached.

:class:`Navigator` is pure logic (no messages, no clock): the vehicle feeds it the time and the boat's pose
on the local tangent plane, and gets back a :class:`NavOutput` with the compass heading to steer (the set
point of the paper's PD law, Eq. (12)/(19)), a desired speed, the NAV_CONTROLLER_OUTPUT values and the
events to report (MISSION_ITEM_REACHED, MISSION_CURRENT, STATUSTEXT, a mode change).

Activities (what the vehicle's modes map to):

- AUTO: :meth:`Navigator.start_mission`, resumes at the current item (restarts if the mission was complete);
- RTL: :meth:`Navigator.start_rtl`, sail to the nearest of home and the rally points, then circle it
  ("Reached destination" when the boat reaches the circle);
- LOITER: :meth:`Navigator.start_loiter`, circle a point (by default one radius to starboard, so the boat
  enters the circle without a turn);
- GUIDED to a place (DO_REPOSITION, position targets): :meth:`Navigator.start_guided`, sail there until
  within ``wp_radius_m``, then circle it;
- anything else: :meth:`Navigator.stop` (HOLD, MANUAL, GUIDED heading); :meth:`Navigator.update` still
  checks the fence.

The tasks each mission item starts are in :mod:`.tasks`.

Wiring into a vehicle: build one ``Navigator(plane, params)``, add the modes of :data:`NAVIGATOR_MODES` as
``cls(state, navigator)``, set the mission manager's ``on_set_current`` hook, and once per guidance tick
(armed) call ``navigator.sync(manager)`` then ``navigator.update(now_s, pose)`` *before* asking the mode for
its set point; send the events (``MissionManager.event_messages`` builds them), apply ``speed_m_s`` and
``mode_request``; call :meth:`Navigator.stop` when a mode outside :data:`NAVIGATOR_MODES` is entered.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.geo import LocalTangentPlane, bearing_cw_deg
from mavsail.vehicle.mission import (
    CONDITION_COMMANDS,
    MISSION_TYPE_FENCE,
    MISSION_TYPE_MISSION,
    MISSION_TYPE_RALLY,
    MissionItem,
    MissionManager,
)
from mavsail.vehicle.navigation import do_items, tasks
from mavsail.vehicle.navigation.common import (
    MISSION_STATE_ACTIVE,
    MISSION_STATE_COMPLETE,
    MISSION_STATE_NO_MISSION,
    MISSION_STATE_NOT_STARTED,
    SEVERITY_INFO,
    SEVERITY_WARNING,
    Activity,
    NavigatorError,
    NavOutput,
    NavParams,
    Pose,
    check_loiter_radius,
    check_pose,
)
from mavsail.vehicle.navigation.do_items import DO_COMMANDS, Deferred
from mavsail.vehicle.navigation.fence import Fence
from mavsail.vehicle.navigation.tasks import Step, Task, TaskKind

_MAX_ITEMS_PER_ADVANCE = 2000
"""Guard against DO_JUMP loops that never reach a navigation item."""

_IDLE_OUTPUT = NavOutput(None, None, 0.0, 0.0, 0.0, 0.0)


@dataclass
class _Events:
    reached: list[int] = field(default_factory=list)
    current_seq: int | None = None
    texts: list[tuple[int, str]] = field(default_factory=list)
    mode_request: str | None = None
    servos: list[tuple[int, int]] = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(
            self.reached or self.texts or self.servos or self.current_seq is not None
            or self.mode_request is not None
        )


class Navigator:
    """Mission execution and place-keeping for one boat (see the module docstring for the activities).

    Parameters
    ----------
    plane
        The tangent plane the poses are on (origin = home, usually).
    params
        Navigation parameters; replace them live with :meth:`set_params`.
    """

    def __init__(self, plane: LocalTangentPlane, params: NavParams | None = None) -> None:
        self.plane = plane
        self.params = params if params is not None else NavParams()
        self._items: tuple[MissionItem, ...] = ()
        self._item_ne: list[tuple[float, float] | None] = []
        self._home_ne = (0.0, 0.0)
        self._rally_ne: list[tuple[float, float]] = []
        self._fence = Fence()
        self.activity = Activity.IDLE
        self._task: Task | None = None
        self.current_seq = 0
        self._mission_state = MISSION_STATE_NO_MISSION
        self._jumps: dict[int, int] = {}
        #: DO_ items held back by a condition; a new navigation item drops them, as AP_Mission does
        self._deferred: Deferred | None = None
        #: the navigation item those DO_ items belong to (started again, it gets them back, timer restarted)
        self._deferred_seq: int | None = None
        self._last_dest: tuple[float, float] | None = None
        self._speed_m_s: float | None = None
        self._restart_here = False
        self._events = _Events()
        self._synced_versions: dict[int, int | None] = dict.fromkeys(
            (MISSION_TYPE_MISSION, MISSION_TYPE_FENCE, MISSION_TYPE_RALLY)
        )
        self._synced_home: tuple[float, float] | None = None
        self._synced_serial: int | None = None
        self.last_output = _IDLE_OUTPUT

    # ------------------------------------------------------------------ inputs
    def sync(self, manager: MissionManager) -> bool:
        """Take what changed in a :class:`MissionManager`: mission, fence, rally lists and home.

        Cheap when nothing changed (one integer compare): call it before every :meth:`update`. It also
        writes the navigator's current item back to ``manager.current_seq``, so the manager's
        MISSION_CURRENT and download ``current`` flag agree with what is being sailed. Returns True if a
        list or home was reloaded.
        """
        manager.current_seq = self.current_seq
        if manager.serial == self._synced_serial:
            return False
        self._synced_serial = manager.serial
        changed = False
        loaders = {
            MISSION_TYPE_MISSION: self.set_mission,
            MISSION_TYPE_FENCE: self.set_fence,
            MISSION_TYPE_RALLY: self.set_rally,
        }
        for mission_type, load in loaders.items():
            version = manager.version(mission_type)
            if self._synced_versions[mission_type] != version:
                self._synced_versions[mission_type] = version
                load(manager.items(mission_type))
                changed = True
        home = manager.home
        if home is not None and home[:2] != self._synced_home:
            self._synced_home = home[:2]
            self.set_home(home[0], home[1])
            changed = True
        return changed

    def set_params(self, params: NavParams) -> None:
        """Use new parameters from the next update on (acceptance radius, loiter radius, lookahead ...)."""
        if not isinstance(params, NavParams):
            raise NavigatorError("params must be a NavParams")
        self.params = params

    def set_home(self, lat_deg: float, lon_deg: float) -> None:
        """Home for RTL (the plane's origin until this is called)."""
        self._home_ne = self.plane.to_ne(lat_deg, lon_deg)

    @property
    def home_ne(self) -> tuple[float, float]:
        """Home, north/east metres on the plane."""
        return self._home_ne

    def set_mission(self, items: Sequence[MissionItem]) -> None:
        """Load the mission list (seq 0 = home): ``manager.items(0)`` whenever ``manager.version(0)`` changes.

        While AUTO is running, execution continues at the same seq if it still exists (else at item 1),
        sailing from where the boat is; otherwise the next AUTO starts at item 1.
        """
        items = tuple(items)
        self._items = items
        self._item_ne = [
            self.plane.to_ne(it.lat_deg, it.lon_deg) if it.has_position and (it.x, it.y) != (0, 0) else None
            for it in items
        ]
        self._jumps = {}
        self._deferred, self._deferred_seq = None, None  # held DO_ items of the old list go with it
        if len(items) <= 1:
            self._mission_state = MISSION_STATE_NO_MISSION
            self.current_seq = 0
            if self.activity == Activity.MISSION:
                self._events.texts.append((SEVERITY_WARNING, "Mission cleared"))
                self._finish_mission()
            return
        if self.activity == Activity.MISSION:
            if self.current_seq >= len(items):
                self.current_seq = 1
            self._restart_here = True
        else:
            # a new mission starts from its first item when AUTO is next entered
            self.current_seq = 0
            self._mission_state = MISSION_STATE_NOT_STARTED

    def set_fence(self, items: Sequence[MissionItem]) -> None:
        """Load the fence list (mission_type 1): inclusion/exclusion polygons and circles."""
        self._fence.load(self.plane, items)

    def set_rally(self, items: Sequence[MissionItem]) -> None:
        """Load the rally points (mission_type 2); RTL goes to the nearest of them and home."""
        self._rally_ne = [self.plane.to_ne(it.lat_deg, it.lon_deg) for it in items]

    # ------------------------------------------------------------------ state
    @property
    def has_fence(self) -> bool:
        """True when a fence with at least one zone is loaded."""
        return self._fence.loaded

    def fence_breached(self, north_m: float, east_m: float) -> bool:
        """True if the point is outside an inclusion zone or inside an exclusion zone (ArduPilot's rule)."""
        return self._fence.breached_at(north_m, east_m)

    @property
    def fence_breach_active(self) -> bool:
        """True while the boat is outside the fence (as of the last update)."""
        return self._fence.breached

    @property
    def mission_state(self) -> int:
        """MISSION_CURRENT.mission_state as ArduPilot reports it: NO_MISSION, NOT_STARTED, ACTIVE or COMPLETE.

        A mission paused by a mode change is NOT_STARTED, not PAUSED: ArduPilot's mission_state() maps its
        MISSION_STOPPED there and never reports PAUSED.
        """
        if self._mission_state == MISSION_STATE_ACTIVE and self.activity != Activity.MISSION:
            return MISSION_STATE_NOT_STARTED
        return self._mission_state

    @property
    def mission_count(self) -> int:
        """Items in the loaded mission, home included (MISSION_CURRENT.total is this minus one)."""
        return len(self._items)

    @property
    def target_ne(self) -> tuple[float, float] | None:
        """The point being sailed to or circled, or None (holding a heading, idle)."""
        task = self._task
        if task is None or task.kind == TaskKind.HEADING:
            return None
        return task.target_n, task.target_e

    @property
    def leg_bearing_cw_deg(self) -> float | None:
        """Bearing of the leg being sailed (its start to its end), or None when not sailing a leg."""
        task = self._task
        if task is None or task.kind != TaskKind.LEG or self.activity == Activity.IDLE:
            return None
        return bearing_cw_deg(task.target_n - task.start_n, task.target_e - task.start_e)

    def clear_output(self) -> None:
        """Forget the last update's steering (a mode change): NAV_CONTROLLER_OUTPUT reads zeros until the
        next :meth:`update`, instead of the previous mode's target."""
        self.last_output = _IDLE_OUTPUT

    @property
    def has_work(self) -> bool:
        """False when an :meth:`update` has nothing to steer, check or report: idle, no fence loaded and
        no events waiting (HOLD, MANUAL, GUIDED by heading), so the guidance tick may skip it."""
        if self.activity is not Activity.IDLE or self._fence.loaded:
            return True
        ev = self._events  # _Events.__bool__, written out: asked on every guidance tick
        return bool(ev.reached or ev.texts or ev.servos) or ev.current_seq is not None or (
            ev.mode_request is not None
        )

    # ------------------------------------------------------------------ activities
    def start_mission(self, now_s: float, pose: Pose) -> bool:
        """Enter AUTO: run the mission from the current item (from item 1 if it had finished).

        Returns False (and changes nothing) when there is no mission to run; the vehicle should then refuse
        the mode change, as ArduPilot does.
        """
        check_pose(now_s, pose)
        if len(self._items) <= 1:
            return False
        if self._mission_state == MISSION_STATE_COMPLETE or not 1 <= self.current_seq < len(self._items):
            self.current_seq = 1
            self._jumps = {}
        self.activity = Activity.MISSION
        self._mission_state = MISSION_STATE_ACTIVE
        self._speed_m_s = None
        self._last_dest = None
        self._restart_here = False
        self._begin_at(self.current_seq, now_s, pose)
        return True

    def set_current(self, seq: int, now_s: float | None = None, pose: Pose | None = None) -> bool:
        """Make mission item ``seq`` current (MISSION_SET_CURRENT); in AUTO it is sailed to from here.

        Returns False for a seq outside 1 .. count-1 (0 means 1, as ArduPilot). Without ``now_s``/``pose``
        while AUTO runs, the jump happens at the next :meth:`update`.
        """
        if isinstance(seq, bool) or not isinstance(seq, int):
            return False
        if seq == 0 and len(self._items) > 1:
            seq = 1
        if not 1 <= seq < len(self._items):
            return False
        if seq != self.current_seq:
            self._deferred, self._deferred_seq = None, None  # a jump drops held DO_ items (set_current_cmd)
        self.current_seq = seq
        if self._mission_state == MISSION_STATE_COMPLETE:
            self._mission_state = MISSION_STATE_NOT_STARTED
        if self.activity != Activity.MISSION:
            self._events.current_seq = seq
        elif now_s is not None and pose is not None:
            self._last_dest = None
            self._begin_at(seq, now_s, pose)
        else:
            self._restart_here = True
        return True

    def start_rtl(self, now_s: float, pose: Pose) -> None:
        """Enter RTL: sail to the nearest of home and the rally points, then circle it."""
        check_pose(now_s, pose)
        self.activity = Activity.RTL
        here = (pose.north_m, pose.east_m)
        task = tasks.leg_task(
            None, here, self._rtl_point(pose), tasks.circle_accept_m(self.params), True, now_s, self.params
        )
        task.forever = True
        task.on_arrival_text = "Reached destination"
        self._task = task
        self._speed_m_s = None

    def start_loiter(
        self,
        now_s: float,
        pose: Pose,
        centre_ne: tuple[float, float] | None = None,
        radius_m: float | None = None,
        clockwise: bool = True,
    ) -> None:
        """Enter LOITER: circle ``centre_ne`` (default: one radius to the side the boat turns to).

        Raises
        ------
        NavigatorError
            For a non-finite centre or a radius outside LOIT_RADIUS's range; nothing changes then.
        """
        check_pose(now_s, pose)
        r = self.params.loiter_radius_m if radius_m is None else radius_m
        check_loiter_radius(r)
        if centre_ne is None:
            b = math.radians(pose.heading_cw_deg + (90.0 if clockwise else -90.0))
            centre_ne = (pose.north_m + r * math.cos(b), pose.east_m + r * math.sin(b))
        if not (math.isfinite(centre_ne[0]) and math.isfinite(centre_ne[1])):
            raise NavigatorError(f"loiter centre must be finite, got {centre_ne!r}")
        self.activity = Activity.LOITER
        self._task = tasks.circle_task(None, centre_ne, r, clockwise, now_s)
        self._task.forever = True
        self._speed_m_s = None

    def start_guided(self, now_s: float, pose: Pose, target_lat_deg: float, target_lon_deg: float) -> None:
        """Enter GUIDED-to-a-place (DO_REPOSITION, SET_POSITION_TARGET_*): sail there, then circle it.

        Raises
        ------
        NavigatorError
            For coordinates that are not finite, out of range or 0,0; nothing changes then.
        """
        if not (-90.0 <= target_lat_deg <= 90.0 and -180.0 <= target_lon_deg <= 180.0):
            raise NavigatorError(f"bad target {target_lat_deg!r}, {target_lon_deg!r}")
        if target_lat_deg == 0.0 and target_lon_deg == 0.0:
            raise NavigatorError("target 0,0 is not a place")
        tn, te = self.plane.to_ne(target_lat_deg, target_lon_deg)
        self.start_guided_ne(now_s, pose, tn, te)

    def start_guided_ne(self, now_s: float, pose: Pose, target_n: float, target_e: float) -> None:
        """As :meth:`start_guided`, with the target in north/east metres (SET_POSITION_TARGET_LOCAL_NED)."""
        check_pose(now_s, pose)
        if not (math.isfinite(target_n) and math.isfinite(target_e)):
            raise NavigatorError(f"target must be finite, got {target_n!r}, {target_e!r}")
        self.activity = Activity.GUIDED
        here = (pose.north_m, pose.east_m)
        # the place itself is the goal, as Rover's guided go-to: reached within WP_RADIUS (reported as
        # MISSION_ITEM_REACHED 0), then the boat, which cannot stop there, circles it
        self._task = tasks.leg_task(
            None, here, (target_n, target_e), self.params.wp_radius_m, True, now_s, self.params
        )
        self._task.forever = True
        self._task.arrival_seq = 0
        self._speed_m_s = None

    def stop(self) -> None:
        """Stop steering (HOLD, MANUAL, GUIDED by heading); a running mission pauses at its current item."""
        self.activity = Activity.IDLE
        self._task = None

    # ------------------------------------------------------------------ the step
    def update(self, now_s: float, pose: Pose) -> NavOutput:
        """Advance to ``now_s`` with the boat at ``pose``; return the heading to steer and the events.

        Call it at the control rate (every physics step or, cheaper, 10-50 Hz) in every mode: outside the
        navigator's activities it only checks the fence.

        Raises
        ------
        NavigatorError
            For a non-finite time or pose; nothing changes then.
        """
        check_pose(now_s, pose)
        if self.activity == Activity.MISSION:
            if self._restart_here:
                self._restart_here = False
                self._last_dest = None
                seq = self.current_seq if 1 <= self.current_seq < len(self._items) else 1
                self._begin_at(seq, now_s, pose)
            if self._deferred is not None:
                self._release_deferred(now_s, pose)
        heading = None
        nav_bearing = target_bearing = wp_dist = xtrack = 0.0
        if self.activity != Activity.IDLE and self._task is not None:
            heading, target_bearing, wp_dist, xtrack = self._steer(self._task, now_s, pose)
            if heading is not None:
                nav_bearing = heading
        texts, mode_request = self._fence.check(
            pose.north_m, pose.east_m, self.params, self.activity == Activity.RTL
        )
        ev = self._events
        ev.texts.extend(texts)
        if mode_request is not None:
            ev.mode_request = mode_request
        out = NavOutput(heading, self._speed_m_s, nav_bearing, target_bearing, wp_dist, xtrack)
        if ev:
            self._events = _Events()
            out = out._replace(
                reached=tuple(ev.reached),
                current_seq=ev.current_seq,
                statustexts=tuple(ev.texts),
                mode_request=ev.mode_request,
                servos=tuple(ev.servos),
            )
        self.last_output = out
        return out

    # ------------------------------------------------------------------ internals
    def _steer(self, task: Task, now_s: float, pose: Pose) -> tuple[float | None, float, float, float]:
        # a task may complete and hand over to the next within one update; bounded by _begin_at's guard
        for _ in range(8):
            result = tasks.steer(task, now_s, pose, self.params)
            if result is Step.ARRIVED:
                self._arrive(task, now_s, pose)
            elif result is Step.DONE:
                self._complete(task, now_s, pose)
            else:
                return result
            if self._task is None or self.activity == Activity.IDLE:
                break
            task = self._task
        return None, 0.0, 0.0, 0.0

    def _arrive(self, task: Task, now_s: float, pose: Pose) -> None:
        """The boat reached the end of a leg: circle there, or the task is done."""
        if task.on_arrival_text:
            self._events.texts.append((SEVERITY_INFO, task.on_arrival_text))
        self._last_dest = (task.target_n, task.target_e)
        if not task.circle_after:
            self._complete(task, now_s, pose)
            return
        if task.seq is not None and task.forever:
            # an item that never ends (LOITER_UNLIM, RTL) is "reached" when the boat gets there
            self._events.reached.append(task.seq)
        elif task.arrival_seq is not None:
            self._events.reached.append(task.arrival_seq)
        tasks.enter_circle(task, now_s)
        if task.hold_s is not None and task.seq is not None and self.activity == Activity.MISSION:
            # as Rover's verify_nav_wp says it when a hold time starts
            self._events.texts.append(
                (SEVERITY_INFO, f"Reached waypoint #{task.seq}. Loiter for {task.hold_s:.0f} seconds")
            )

    def _complete(self, task: Task, now_s: float, pose: Pose) -> None:
        """A task finished: report it and go on with the mission (or stay idle)."""
        if task.seq is None or self.activity != Activity.MISSION:
            self._task = None
            return
        self._events.reached.append(task.seq)
        command = self._items[task.seq].command
        if command == mavlink.MAV_CMD_NAV_WAYPOINT:
            # as ArduPilot Rover says it
            dist_m = math.hypot(task.target_n - pose.north_m, task.target_e - pose.east_m)
            self._events.texts.append((SEVERITY_INFO, f"Reached waypoint #{task.seq} dist {dist_m:.0f}m"))
        elif command in (mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_LOITER_TURNS):
            # as Rover's verify_loiter_time says it
            self._events.texts.append((SEVERITY_WARNING, "Finished active loiter"))
        self._begin_at(task.seq + 1, now_s, pose)

    def _begin_at(self, seq: int, now_s: float, pose: Pose) -> None:
        """Start mission item ``seq``, running DO_ items and jumps until a navigation item begins."""
        items = self._items
        # DO_ items still held back by a condition end with their navigation item, but survive that item
        # being started again (AUTO resumed, the boat armed again): AP_Mission's resume restarts its do
        # command, so the condition's time starts again
        restarted = self._deferred if self._deferred_seq == seq else None
        self._deferred, self._deferred_seq = None, None
        held: list[MissionItem] | None = None  # after a condition: the DO_ items it holds back
        for _ in range(_MAX_ITEMS_PER_ADVANCE):
            if seq >= len(items):
                self._mission_complete()
                return
            item = items[seq]
            cmd = item.command
            if cmd in DO_COMMANDS:
                held = self._do_or_hold(item, now_s, held)
                seq += 1
            elif cmd == mavlink.MAV_CMD_DO_JUMP:
                seq = do_items.jump(seq, item, self._jumps, len(items))
            elif self._start_nav_item(seq, item, now_s, pose):
                if held is not None:
                    self._deferred_seq = seq
                elif restarted is not None:
                    self._deferred = Deferred(restarted.condition, now_s, restarted.held)
                    self._deferred_seq = seq
                return
            else:  # an item the navigator cannot use: skip it, as ArduPilot skips bad commands
                self._events.texts.append((SEVERITY_WARNING, f"Skipping mission item {seq}"))
                seq += 1
        self._events.texts.append((SEVERITY_WARNING, "Mission stopped: DO_JUMP loop with no waypoint"))
        self._mission_complete()

    def _do_or_hold(
        self, item: MissionItem, now_s: float, held: list[MissionItem] | None
    ) -> list[MissionItem] | None:
        """Run a DO_ item now, or hold it back behind a condition; returns the held list (None: none)."""
        if held is not None:
            held.append(item)
        elif item.command in CONDITION_COMMANDS:
            self._deferred = Deferred(item, now_s, [])
            held = self._deferred.held
        else:
            self._run_do(item)
        return held

    def _start_nav_item(self, seq: int, item: MissionItem, now_s: float, pose: Pose) -> bool:
        """Start navigation item ``seq``; False when the navigator cannot use it."""
        start_ne = self._last_dest if self._last_dest is not None else (pose.north_m, pose.east_m)
        ctx = tasks.ItemContext(now_s, pose, self.params, start_ne, self._item_ne[seq], self._rtl_point(pose))
        started = tasks.start_item(seq, item, ctx)
        if started is None:
            return False
        if started.text is not None:
            self._events.texts.append(started.text)
        if started.speed_m_s is not None:
            self._speed_m_s = started.speed_m_s
        if started.arrived:
            self._arrive(started.task, now_s, pose)
        self._task = started.task
        self._events.current_seq = seq
        self.current_seq = seq
        return True

    def _run_do(self, item: MissionItem) -> None:
        speed_m_s, servo = do_items.do_effect(item)
        if speed_m_s is not None:
            self._speed_m_s = speed_m_s
        if servo is not None:
            self._events.servos.append(servo)

    def _release_deferred(self, now_s: float, pose: Pose) -> None:
        """Run the DO_ items a condition held back once it is met; a later condition holds the rest again."""
        while self._deferred is not None and self._deferred.met(now_s, self._task, pose):
            held = self._deferred.held
            self._deferred = None
            for i, item in enumerate(held):
                if item.command in CONDITION_COMMANDS:
                    self._deferred = Deferred(item, now_s, held[i + 1 :])
                    break
                self._run_do(item)

    def _rtl_point(self, pose: Pose) -> tuple[float, float]:
        """The nearest of home and the rally points."""
        return min(
            [self._home_ne, *self._rally_ne],
            key=lambda ne: math.hypot(ne[0] - pose.north_m, ne[1] - pose.east_m),
        )

    def _mission_complete(self) -> None:
        self._mission_state = MISSION_STATE_COMPLETE
        self._events.texts.append((SEVERITY_INFO, "Mission complete"))
        self._finish_mission()

    def _finish_mission(self) -> None:
        self._task = None
        self.activity = Activity.IDLE
        self._events.mode_request = self.params.mission_done_mode
